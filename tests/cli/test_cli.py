"""The command line: exit codes, one-line errors, and each command's output."""

from __future__ import annotations

import importlib
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from sssbathy.cli.main import COMMANDS, cli
from sssbathy.formats.npz import load_swath
from tests.pipeline.conftest import PIPELINE


@pytest.fixture
def runner() -> CliRunner:
    return CliRunner()


def test_validate_ok(runner: CliRunner, pipeline_file: Path) -> None:
    result = runner.invoke(cli, ["validate", str(pipeline_file)])
    assert result.exit_code == 0, result.output
    assert "valid; 2 input file(s)" in result.output


def test_validate_reports_all_problems_exit_2(runner: CliRunner, tmp_path: Path, flat_survey: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text(
        PIPELINE.replace("estimator: {type: estimators.flat}", "estimator: {type: estimators.flat, options: {slope_prior: 3}}")
        .replace("type: writers.coverage", "type: writers.coverage_map")
    )
    result = runner.invoke(cli, ["validate", str(bad)])
    assert result.exit_code == 2
    assert result.stderr.startswith(f"Error: 2 problems in {bad}:")
    assert f"{bad}:8 estimator.options.slope_prior: unknown option for 'estimators.flat' (did you mean 'slope_prior_deg'?)" in result.stderr
    assert f"{bad}:16 writers.2.type: unknown stage type 'writers.coverage_map' (did you mean 'writers.coverage'?)" in result.stderr
    assert "Traceback" not in result.stderr


def test_validate_json(runner: CliRunner, tmp_path: Path, pipeline_file: Path) -> None:
    result = runner.invoke(cli, ["validate", "--json", str(pipeline_file)])
    doc = json.loads(result.stdout)
    assert doc["valid"] and len(doc["inputs"]) == 2 and doc["stages"][2]["type"] == "estimators.flat"
    result = runner.invoke(cli, ["validate", "--json", str(pipeline_file), "--set", "fuser.type=fusers.nope"])
    assert result.exit_code == 2
    doc = json.loads(result.stdout)
    assert not doc["valid"] and "unknown stage type 'fusers.nope'" in doc["problems"][0]


def test_run_and_set(runner: CliRunner, pipeline_file: Path) -> None:
    result = runner.invoke(cli, ["-q", "run", str(pipeline_file), "--set", "grid.resolution_m=2"])
    assert result.exit_code == 0, result.output
    assert "2 line(s), 160 pings" in result.stdout
    assert "cells of 2.0 m in EPSG:32633" in result.stdout
    assert (pipeline_file.parent / "out" / "depth.tif").is_file()


def test_data_error_exit_1_and_traceback_flag(runner: CliRunner, pipeline_file: Path) -> None:
    (pipeline_file.parent / "lines" / "line_00.npz").write_bytes(b"junk")
    result = runner.invoke(cli, ["run", str(pipeline_file)])
    assert result.exit_code == 1
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("Error: ") and "line_00.npz: not a readable npz file" in lines[0]
    result = runner.invoke(cli, ["--traceback", "run", str(pipeline_file)])
    assert result.exit_code == 1 and result.exception is not None  # re-raised with its traceback


def test_missing_pipeline_file(runner: CliRunner, tmp_path: Path) -> None:
    result = runner.invoke(cli, ["run", str(tmp_path / "nope.yaml")])
    assert result.exit_code == 2
    assert "nope.yaml: cannot read pipeline" in result.stderr


@pytest.mark.parametrize("name", ["fifo", "long"])
def test_a_pipeline_that_is_a_pipe_or_an_impossible_name_is_one_line(runner: CliRunner, tmp_path: Path, name: str) -> None:
    # A FIFO would be read for ever (so would /dev/zero); a name over 255 bytes made stat raise.
    path = tmp_path / ("x" * 300 + ".yaml" if name == "long" else "pipe.yaml")
    if name == "fifo":
        os.mkfifo(path)
    result = runner.invoke(cli, ["validate", str(path)])
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "cannot read pipeline" in lines[0]
    assert ("a device, pipe or socket" if name == "fifo" else "File name too long") in lines[0]


@pytest.mark.parametrize("command", ["info", "convert"])
def test_a_survey_file_with_an_impossible_name_is_one_short_line(runner: CliRunner, tmp_path: Path, command: str) -> None:
    """A 300-character file name: one line, exit 1, the name cut in the middle (file_checks.shown)."""
    path = tmp_path / ("y" * 300 + ".xtf")
    args = [command, str(path)] + ([str(tmp_path / "out.npz")] if command == "convert" else [])
    result = runner.invoke(cli, args)
    assert result.exit_code == 1, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "File name too long" in lines[0]
    assert len(lines[0]) < 300, lines[0]


def test_stages_list_and_table(runner: CliRunner) -> None:
    result = runner.invoke(cli, ["stages"])
    assert result.exit_code == 0
    assert "readers.xtf" in result.stdout and "fusers.threshold" in result.stdout
    result = runner.invoke(cli, ["stages", "estimators.flat"])
    assert result.exit_code == 0
    assert "slope_prior_deg" in result.stdout and "deg" in result.stdout and "2.0" in result.stdout
    result = runner.invoke(cli, ["stages", "estimators.flt"])
    assert result.exit_code == 2 and "did you mean 'estimators.flat'" in result.stderr


def test_plugins(runner: CliRunner) -> None:
    result = runner.invoke(cli, ["plugins"])
    assert result.exit_code == 0 and "builtin" in result.stdout and "readers.xtf" in result.stdout


def test_info_xtf(runner: CliRunner, scotsman_xtf: Path) -> None:
    result = runner.invoke(cli, ["info", "--json", str(scotsman_xtf)])
    assert result.exit_code == 0, result.output
    doc = json.loads(result.stdout)
    assert doc["pings"] == 460 and doc["samples_per_side"] == 1024
    assert doc["dropped_pings"] == {"zero or invalid navigation or time": 1}
    assert doc["slant_range_m"] == {"min": 29.98, "max": 29.98}
    assert 48.44 < doc["latitude_deg"]["min"] < doc["latitude_deg"]["max"] < 48.45
    assert -68.83 < doc["longitude_deg"]["min"] < doc["longitude_deg"]["max"] < -68.82
    assert doc["start_utc"].startswith("2013-09-10T21:13:08.130") and doc["duration_s"] > 0
    assert doc["sidescan_pairs"] == [{"frequency_khz": 600.0, "port_channel": 0, "starboard_channel": 1}]
    assert doc["time_delay_ms"] == {"min": 0.0, "max": 0.0} and doc["recorded_layback_m"] == {"min": 0.0, "max": 0.0}
    assert 25.0 < doc["water_depth_m"]["min"] < doc["water_depth_m"]["max"] < 27.5
    text = runner.invoke(cli, ["info", str(scotsman_xtf)]).stdout
    assert "slant range" in text and "29.98 - 29.98 m" in text and "600 kHz (channels 0/1)" in text
    assert "pings dropped by the reader" in text and "1 with zero or invalid navigation or time" in text


def test_every_command_that_reads_a_file_takes_the_reader_options(runner: CliRunner, tmp_path: Path,
                                                                   scotsman_xtf: Path) -> None:
    as_read = json.loads(runner.invoke(cli, ["info", "--json", str(scotsman_xtf)]).stdout)
    flipped = json.loads(runner.invoke(cli, ["info", "--json", str(scotsman_xtf), "-r", "port_order=nadir-first",
                                             "-r", "layback=10"]).stdout)
    assert flipped["pings"] == as_read["pings"] and flipped["longitude_deg"] != as_read["longitude_deg"]  # 10 m behind
    out = tmp_path / "line.npz"
    assert runner.invoke(cli, ["convert", str(scotsman_xtf), str(out), "-r", "layback=10"]).exit_code == 0
    plain = tmp_path / "plain.npz"
    assert runner.invoke(cli, ["convert", str(scotsman_xtf), str(plain)]).exit_code == 0
    assert np.median(np.abs(load_swath(out).y - load_swath(plain).y)) * 111_000 > 5.0  # metres of latitude: 10 m behind
    for command in (["info"], ["convert"], ["calibrate-nadir"]):
        args = [*command, str(scotsman_xtf), *([str(tmp_path / "x.npz")] if command == ["convert"] else []), "-r", "frequncy=high"]
        result = runner.invoke(cli, args)
        assert result.exit_code == 2 and "readers.xtf options: frequncy: Extra inputs are not permitted" in result.stderr, command
    for command in ("dataset", "drape"):
        assert "--reader-option" in runner.invoke(cli, [command, "--help"]).stdout


def test_info_errors(runner: CliRunner, tmp_path: Path, r2sonic_xtf: Path) -> None:
    result = runner.invoke(cli, ["info", str(r2sonic_xtf)])
    assert result.exit_code == 1 and "no port/starboard sidescan channels" in result.stderr
    other = tmp_path / "a.txt"
    other.write_text("x")
    result = runner.invoke(cli, ["info", str(other)])
    assert result.exit_code == 1 and "unknown survey file type '.txt'" in result.stderr


def test_convert_round_trip(runner: CliRunner, tmp_path: Path, scotsman_xtf: Path) -> None:
    out = tmp_path / "line.npz"
    result = runner.invoke(cli, ["convert", str(scotsman_xtf), str(out)])
    assert result.exit_code == 0, result.output
    swath = load_swath(out)
    assert swath.n_pings == 460 and swath.port.dtype == np.uint16
    result = runner.invoke(cli, ["convert", str(scotsman_xtf), str(tmp_path / "line.tif")])
    assert result.exit_code == 2


def test_lazy_command_table_matches_the_commands() -> None:
    for name, (module, help_line) in COMMANDS.items():
        command = importlib.import_module(module).command
        assert command.name == name
        assert command.get_short_help_str(200) == help_line


def test_help_and_version_import_no_heavy_library() -> None:
    code = ("import sys; from click.testing import CliRunner; from sssbathy.cli.main import cli; "
            "r = CliRunner().invoke(cli, sys.argv[1:]); assert r.exit_code == 0, r.output; "
            "heavy = [m for m in ('torch', 'scipy', 'matplotlib', 'open3d', 'rasterio') if m in sys.modules]; "
            "assert not heavy, heavy")
    for args in (["--help"], ["--version"]):
        subprocess.run([sys.executable, "-c", code, *args], check=True)


@pytest.mark.parametrize("command", ["run", "validate"])
def test_a_data_file_instead_of_a_pipeline_says_what_to_do(runner: CliRunner, tmp_path: Path, scotsman_xtf: Path,
                                                           command: str) -> None:
    result = runner.invoke(cli, [command, str(scotsman_xtf)])
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "an XTF survey line, not a pipeline (YAML)" in lines[0]
    assert f"sssbathy info {scotsman_xtf}" in lines[0]
    binary = tmp_path / "p.yaml"
    binary.write_bytes(scotsman_xtf.read_bytes()[:4096])
    result = runner.invoke(cli, [command, str(binary)])
    assert result.exit_code == 2 and "a binary file, not a pipeline" in result.stderr


def test_run_reads_the_pipeline_from_stdin_and_out_moves_every_output(runner: CliRunner, pipeline_file: Path,
                                                                       monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(pipeline_file.parent)  # relative paths of a pipeline on stdin resolve against the working folder
    out = pipeline_file.parent / "elsewhere"
    result = runner.invoke(cli, ["-q", "run", "-", "--out", str(out)], input=pipeline_file.read_text())
    assert result.exit_code == 0, result.output
    assert sorted(p.name for p in out.iterdir()) == ["confidence.tif", "count.tif", "coverage.gpkg", "depth.tif", "points.ply"]
    assert not (pipeline_file.parent / "out").exists()


def test_an_output_over_an_input_is_refused(runner: CliRunner, pipeline_file: Path) -> None:
    text = pipeline_file.read_text().replace("path: out/points.ply", "path: pipeline.yaml")
    text = text.replace("depth_path: out/depth.tif", "depth_path: lines/line_01.npz")
    pipeline_file.write_text(text)
    result = runner.invoke(cli, ["validate", str(pipeline_file)])
    assert result.exit_code == 2
    assert "lines/line_01.npz is an input of this pipeline; it would be overwritten" in result.stderr
    assert "pipeline.yaml is an input of this pipeline; it would be overwritten" in result.stderr


def test_run_verbose_shows_every_step_of_every_line(runner: CliRunner, pipeline_file: Path) -> None:
    result = runner.invoke(cli, ["-v", "run", str(pipeline_file)])
    assert result.exit_code == 0, result.output
    for line in ("line_01.npz", "line_02.npz"):
        for step in ("soundings (sparse.altimeter): 80 soundings", "association: ", "estimate (estimators.flat): ",
                     "placement: ", "fusion (fusers.weighted): "):
            assert f"{line}: {step}" in result.stderr, (line, step)
    # Then the survey's: the grid, and each writer with the files it wrote.
    assert re.search(r"survey: grid \(fusers.weighted\): \d+ x \d+ cells of 1 m \(\d+\.\d\d s\)", result.stderr)
    for writer in ("writers.geotiff", "writers.pointcloud"):
        assert f"survey: output ({writer}): " in result.stderr, writer
    assert "survey: output (writers.pointcloud): points.ply (" in result.stderr
