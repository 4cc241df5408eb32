"""Pipeline validation: every problem reported together, with file and line, before data is read."""

from __future__ import annotations

import os
import re
from pathlib import Path

import pytest

from sssbathy.errors import ConfigError
from sssbathy.pipeline import load_pipeline
from tests.pipeline.conftest import PIPELINE


def _problems(tmp_path: Path, text: str, overrides: list[str] | None = None) -> list[str]:
    path = tmp_path / "p.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError) as info:
        load_pipeline(path, overrides)
    return info.value.problems


def test_valid_pipeline(pipeline_file: Path, flat_survey: Path) -> None:
    spec = load_pipeline(pipeline_file)
    assert [s.cls.name for s in spec.stages()] == [
        "readers.npz", "sparse.altimeter", "estimators.flat", "fusers.weighted",
        "writers.geotiff", "writers.pointcloud", "writers.coverage",
    ]
    assert len(spec.inputs) == 2
    # Relative paths resolve against the pipeline file's folder.
    assert spec.writers[0].options.depth_path == pipeline_file.parent / "out" / "depth.tif"
    assert spec.resolution_m == 1.0 and spec.crs.to_epsg() == 32633


def test_misspelt_option_and_unknown_stage_both_reported_with_lines(tmp_path: Path, flat_survey: Path) -> None:
    text = PIPELINE.replace("estimator: {type: estimators.flat}", "estimator:\n  type: estimators.flat\n  options: {slope_prior_degs: 3}")
    text = text.replace("type: writers.coverage", "type: writers.coverge")
    problems = _problems(tmp_path, text)
    assert len(problems) == 2
    p = str(tmp_path / "p.yaml")
    assert problems[0] == (
        f"{p}:10 estimator.options.slope_prior_degs: unknown option for 'estimators.flat' (did you mean 'slope_prior_deg'?)"
    )
    assert problems[1] == f"{p}:18 writers.2.type: unknown stage type 'writers.coverge' (did you mean 'writers.coverage'?)"


def test_wrong_role_in_slot(tmp_path: Path, flat_survey: Path) -> None:
    problems = _problems(tmp_path, PIPELINE.replace("fuser: {type: fusers.weighted}", "fuser: {type: estimators.flat}"))
    assert len(problems) == 1
    assert "p.yaml:9 fuser.type: 'estimators.flat' cannot be used as fuser: this slot takes fusers.* stages" in problems[0]


def test_bad_values_missing_inputs_unknown_keys(tmp_path: Path) -> None:
    text = PIPELINE.replace("resolution_m: 1.0", "resolution_m: -1").replace("crs: EPSG:32633", "crs: EPSG:999999")
    text = text.replace("sparse_depth: {type: sparse.altimeter}", "sparse_depth: {type: sparse.altimeter, options: {sigma_m: -0.1}}")
    text += "writer: []\n"
    problems = _problems(tmp_path, text)  # no lines/ folder was written: the glob matches nothing
    joined = "\n".join(problems)
    assert "p.yaml:2 crs: not a valid CRS: 'EPSG:999999'" in joined
    assert f"p.yaml:6 reader.options.paths: no .npz file matches {tmp_path}/lines/*.npz" in joined
    assert "p.yaml:7 sparse_depth.options.sigma_m: Input should be greater than 0 (got -0.1)" in joined
    assert "p.yaml:10 grid.resolution_m: must be a positive number of metres, got -1" in joined
    assert "p.yaml:18 writer: unknown key (did you mean 'writers'?)" in joined
    assert len(problems) == 5


@pytest.mark.skipif(os.geteuid() == 0, reason="root can write anywhere")
def test_unwritable_output(tmp_path: Path, flat_survey: Path) -> None:
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        problems = _problems(tmp_path, PIPELINE.replace("out/depth.tif", "locked/depth.tif"))
    finally:
        locked.chmod(0o700)
    assert any("cannot write into" in p and "locked" in p for p in problems)


def test_output_that_is_a_folder(tmp_path: Path, flat_survey: Path) -> None:
    (tmp_path / "out" / "points.ply").mkdir(parents=True)
    problems = _problems(tmp_path, PIPELINE)
    assert problems == [f"{tmp_path / 'p.yaml'}:15 writers.1.options.path: {tmp_path / 'out' / 'points.ply'} is a folder, expected a file name"]


def test_same_output_twice(tmp_path: Path, flat_survey: Path) -> None:
    problems = _problems(tmp_path, PIPELINE.replace("out/points.ply", "out/depth.tif"))
    assert any("writers.1.options.path" in p and "also written by writers.0" in p for p in problems)


def test_yaml_syntax_error_has_line(tmp_path: Path) -> None:
    path = tmp_path / "p.yaml"
    path.write_text("version: 1\nreader: {type: readers.npz\nwriters: []\n")
    with pytest.raises(ConfigError, match=r"p\.yaml:\d+: invalid YAML"):
        load_pipeline(path)


def test_missing_version_and_reader(tmp_path: Path) -> None:
    problems = _problems(tmp_path, "writers: [{type: writers.coverage, options: {path: c.geojson}}]\n")
    assert any("missing 'version'" in p for p in problems)
    assert any("missing 'reader' stage" in p for p in problems)


def test_set_overrides_and_reports_as_set(pipeline_file: Path, flat_survey: Path) -> None:
    spec = load_pipeline(pipeline_file, ["estimator.options.slope_prior_deg=5", "fuser.type=fusers.mean", "grid.resolution_m=0.25"])
    assert spec.estimator.options.slope_prior_deg == 5.0
    assert spec.fuser.cls.name == "fusers.mean"
    assert spec.resolution_m == 0.25
    with pytest.raises(ConfigError) as info:
        load_pipeline(pipeline_file, ["estimator.options.slope_prior_deg=90"])
    assert info.value.problems == ["--set estimator.options.slope_prior_deg: Input should be less than 45 (got 90)"]
    with pytest.raises(ConfigError, match="expected KEY=VALUE"):
        load_pipeline(pipeline_file, ["estimator.options.slope_prior_deg"])


def test_set_type_swaps_the_stage_and_drops_the_old_types_options(tmp_path: Path, flat_survey: Path,
                                                                   caplog: pytest.LogCaptureFixture) -> None:
    # The ablation use: one --set estimator.type=... on a file whose options are for another estimator.
    path = tmp_path / "p.yaml"
    path.write_text(PIPELINE.replace("estimator: {type: estimators.flat}",
                                     "estimator:\n  type: estimators.flat\n  options: {slope_prior_deg: 3}"))
    with caplog.at_level("WARNING"):
        spec = load_pipeline(path, ["estimator.type=estimators.sparse_interp"])
    assert spec.estimator.cls.name == "estimators.sparse_interp"
    assert "slope_prior_deg" in caplog.text and "estimators.flat" in caplog.text
    # Options given on the command line are never dropped: a wrong one is still an error.
    assert _problems(tmp_path, path.read_text(), ["estimator.type=estimators.sparse_interp",
                                                   "estimator.options.slope_prior_deg=3"]) == [
        "--set estimator.options.slope_prior_deg: unknown option for 'estimators.sparse_interp'"]
    # Without a type change the file's unknown option is reported as before.
    assert _problems(tmp_path, path.read_text(), ["estimator.type=estimators.flat", "estimator.options.slope_prior_degs=1"]) == [
        "--set estimator.options.slope_prior_degs: unknown option for 'estimators.flat' (did you mean 'slope_prior_deg'?)"]


def test_set_into_writer_list(pipeline_file: Path, flat_survey: Path) -> None:
    spec = load_pipeline(pipeline_file, ["writers.1.options.max_points=1000"])
    assert spec.writers[1].options.max_points == 1000


def test_defaults_fill_unnamed_slots(tmp_path: Path, flat_survey: Path) -> None:
    path = tmp_path / "p.yaml"
    path.write_text(
        "version: 1\nreader: {type: readers.npz, options: {paths: [lines/*.npz]}}\n"
        "writers: [{type: writers.coverage, options: {path: c.geojson}}]\n"
    )
    spec = load_pipeline(path)
    assert spec.crs is None  # auto
    assert (spec.sparse_depth.cls.name, spec.estimator.cls.name, spec.fuser.cls.name) == (
        "sparse.altimeter", "estimators.flat", "fusers.weighted",
    )


def test_aoi_wkt_and_geojson(tmp_path: Path, flat_survey: Path) -> None:
    path = tmp_path / "p.yaml"
    path.write_text(PIPELINE.replace("grid: {resolution_m: 1.0}", "grid: {resolution_m: 1.0, aoi: 'POLYGON ((0 0, 1 0, 1 1, 0 0))'}"))
    assert load_pipeline(path).aoi.area == pytest.approx(0.5)
    problems = _problems(tmp_path, PIPELINE.replace("grid: {resolution_m: 1.0}", "grid: {resolution_m: 1.0, aoi: missing.geojson}"))
    assert problems == [f"{tmp_path / 'p.yaml'}:10 grid.aoi: area-of-interest file not found: {tmp_path / 'missing.geojson'}"]


def test_output_below_a_file(tmp_path: Path, flat_survey: Path) -> None:
    (tmp_path / "blocker").write_text("a file, not a folder")
    problems = _problems(tmp_path, PIPELINE.replace("out/depth.tif", "blocker/sub/depth.tif"))
    assert problems == [
        f"{tmp_path / 'p.yaml'}:13 writers.0.options.depth_path: cannot create {tmp_path / 'blocker' / 'sub'}: "
        f"{tmp_path / 'blocker'} is not a folder"
    ]


def test_a_value_fitting_no_member_of_a_union_option_is_one_problem(tmp_path: Path, flat_survey: Path) -> None:
    # The estimators' own options have no union; readers.xtf's layback is 'none', 'recorded' or metres >= 0.
    text = PIPELINE.replace("type: readers.npz", "type: readers.xtf")
    assert _problems(tmp_path, text, ["reader.options.layback=-3"]) == [
        "--set reader.options.layback: Input should be 'none' or 'recorded', or greater than or equal to 0 (got -3)"]


def test_survey_check_modes(tmp_path: Path, flat_survey: Path) -> None:
    path = tmp_path / "p.yaml"
    path.write_text(PIPELINE)
    assert load_pipeline(path).survey_check == "blend"
    path.write_text(PIPELINE + "survey_check: off\n")  # YAML reads a bare off as false
    assert load_pipeline(path).survey_check == "off"
    assert load_pipeline(path, ["survey_check=report"]).survey_check == "report"
    problems = _problems(tmp_path, PIPELINE + "survey_check: always\n")
    assert len(problems) == 1 and "survey_check: must be one of blend, report, off, got 'always'" in problems[0]


def test_weights_and_output_suffixes_checked_before_any_data_is_read(tmp_path: Path, flat_survey: Path) -> None:
    (tmp_path / "corrupt.pt").write_bytes(b"not a checkpoint" * 64)
    text = PIPELINE.replace("estimator: {type: estimators.flat}",
                            "estimator: {type: estimators.fcn, options: {weights: missing.pt, no_sparse_weights: corrupt.pt}}")
    text = text.replace("path: out/points.ply", "path: out/points.e57").replace("depth_path: out/depth.tif", "depth_path: out/depth.png")
    problems = _problems(tmp_path, text)
    assert len(problems) == 4, problems
    joined = "\n".join(problems)
    # Relative weights resolve against the pipeline file's folder, like every other path.
    assert f"estimator.options.weights: {tmp_path / 'missing.pt'}: weights file not found" in joined
    assert f"estimator.options.no_sparse_weights: {tmp_path / 'corrupt.pt'}: not an sssbathy checkpoint" in joined
    assert "writers.1.options.path: points.e57: this writer cannot write .e57 (use .ply or .pcd" in joined
    assert "writers.0.options.depth_path: depth.png: this writer cannot write .png (use .tif or .tiff)" in joined
    ok = PIPELINE.replace("estimator: {type: estimators.flat}", "estimator: {type: estimators.fcn, options: {weights: builtin}}")
    (tmp_path / "ok.yaml").write_text(ok)
    assert load_pipeline(tmp_path / "ok.yaml").estimator.cls.name == "estimators.fcn"


def test_a_folder_or_glob_keeps_the_reader_s_files_and_names_each_skipped(tmp_path: Path, flat_survey: Path,
                                                                          caplog: pytest.LogCaptureFixture) -> None:
    (flat_survey / "notes.txt").write_text("survey log")
    (flat_survey / "line_01.tif").write_bytes(b"II*\x00")
    (flat_survey / ".hidden.npz").write_bytes(b"")
    for paths in ("[lines]", "[lines/*]", "[lines/]"):
        path = tmp_path / "p.yaml"
        path.write_text(PIPELINE.replace("paths: [lines/*.npz]", f"paths: {paths}"))
        caplog.clear()
        with caplog.at_level("WARNING", logger="sssbathy.pipeline.config"):
            spec = load_pipeline(path)
        assert [p.name for p in spec.inputs] == ["line_01.npz", "line_02.npz"], paths
        assert sorted(r.getMessage() for r in caplog.records) == [
            f"{flat_survey / 'line_01.tif'}: skipped: not a .npz file", f"{flat_survey / 'notes.txt'}: skipped: not a .npz file"]
    (flat_survey / "line_01.npz").unlink()
    (flat_survey / "line_02.npz").unlink()
    problems = _problems(tmp_path, PIPELINE.replace("paths: [lines/*.npz]", "paths: [lines]"))
    assert problems == [f"{tmp_path / 'p.yaml'}:6 reader.options.paths: no .npz file matches {flat_survey}"]


@pytest.mark.parametrize("text, message", [
    ("a: &x [1, 2]\nb: *x\n", "p.yaml:2: YAML aliases (*x) are not supported in a pipeline"),
    ("a: &a [*a]\n", "YAML aliases (*a) are not supported"),
    ("l0: &l0 [x, x, x, x, x, x, x, x, x]\nl1: &l1 [*l0, *l0, *l0, *l0, *l0, *l0, *l0, *l0, *l0]\n"
     "l2: [*l1, *l1, *l1, *l1, *l1, *l1, *l1, *l1, *l1]\n", "YAML aliases (*l0) are not supported"),
    ("a: " + "[" * 5000 + "]" * 5000 + "\n", "nested too deeply"),
])
def test_hostile_yaml_is_refused_quickly(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "p.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=re.escape(message)):
        load_pipeline(path)


@pytest.mark.parametrize("value", ["1e-6", "5e-324", ".inf", "1e300", "0.001"])
def test_resolution_outside_what_a_sidescan_resolves_is_refused(tmp_path: Path, flat_survey: Path, value: str) -> None:
    problems = _problems(tmp_path, PIPELINE.replace("grid: {resolution_m: 1.0}", f"grid: {{resolution_m: {value}}}"))
    assert len(problems) == 1 and "grid.resolution_m" in problems[0]


def test_output_where_nothing_can_be_written(tmp_path: Path, flat_survey: Path) -> None:
    problems = _problems(tmp_path, PIPELINE.replace("depth_path: out/depth.tif", "depth_path: /proc/sssbathy/depth.tif"))
    assert len(problems) == 1 and "writers.0.options.depth_path: cannot write into /proc" in problems[0]


def test_problems_come_in_line_order_and_a_bad_last_line_is_named(tmp_path: Path, flat_survey: Path) -> None:
    text = PIPELINE.replace("type: writers.coverage", "type: writers.coverge").replace("crs: EPSG:32633", "crs: EPSG:4326")
    text = text.replace("sparse_depth: {type: sparse.altimeter}", "sparse_depth: {type: sparse.altimeterr}")
    problems = _problems(tmp_path, text)
    lines = [int(p.split(":", 2)[1].split()[0]) for p in problems]
    assert len(problems) == 3 and lines == sorted(lines)
    path = tmp_path / "two.yaml"
    path.write_text("version: 1\nreader: [\n")
    with pytest.raises(ConfigError, match=r"two\.yaml:2: invalid YAML"):
        load_pipeline(path)


@pytest.mark.parametrize("value", ["0", "-5", "2.5", "true", "1e12", "lots"])
def test_max_cells_must_be_a_whole_number_within_bounds(tmp_path: Path, flat_survey: Path, value: str) -> None:
    problems = _problems(tmp_path, PIPELINE.replace("grid: {resolution_m: 1.0}", f"grid: {{resolution_m: 1.0, max_cells: {value}}}"))
    assert len(problems) == 1 and "grid.max_cells: must be a whole number of cells from 1 to 1e+11" in problems[0]


def test_max_cells_raises_the_bound(tmp_path: Path, flat_survey: Path) -> None:
    path = tmp_path / "p.yaml"
    path.write_text(PIPELINE.replace("grid: {resolution_m: 1.0}", "grid: {resolution_m: 1.0, max_cells: 4e9}"))
    assert load_pipeline(path).max_grid_cells == 4_000_000_000


def test_fraction_on_a_source_points_to_the_degraded_wrapper(tmp_path: Path, flat_survey: Path) -> None:
    problems = _problems(tmp_path, PIPELINE.replace("sparse_depth: {type: sparse.altimeter}",
                                                    "sparse_depth: {type: sparse.altimeter, options: {fraction: 0.3}}"))
    assert len(problems) == 1 and ("sparse_depth.options.fraction: unknown option for 'sparse.altimeter'; fraction is an "
                                   "option of sparse.degraded, which wraps sparse.altimeter") in problems[0]


def test_paths_longer_than_the_filesystem_allows_are_one_problem_each(tmp_path: Path, flat_survey: Path) -> None:
    long = "x" * 5000
    text = PIPELINE.replace("paths: [lines/*.npz]", f"paths: [{long}.npz]").replace("path: out/points.ply", f"path: out/{long}.ply")
    problems = _problems(tmp_path, text)
    assert len(problems) == 2, problems
    assert "reader.options.paths: no .npz file matches" in problems[0] and f"({len(str(tmp_path / long)) + 4} characters)" in problems[0]
    assert "writers.1.options.path: cannot write" in problems[1] and "File name too long" in problems[1]
    assert all(len(problem) < 400 for problem in problems)
