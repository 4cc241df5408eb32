"""Lines as tasks: every executor gives the same grid to the last bit, and each input file is read once."""

from __future__ import annotations

import builtins
import logging
import io
import os
import shutil
import subprocess
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import rasterio
import yaml

from sssbathy.errors import ConfigError, DataError
from sssbathy.pipeline import load_pipeline
from sssbathy.pipeline.config import StageSpec
from sssbathy.pipeline.executors import Execution, ProcessExecutor, resolve_auto
from sssbathy.pipeline.runner import run_pipeline
from sssbathy.readers.xtf import XtfReader
from sssbathy.sim.settings import resolve_settings
from sssbathy.sim.simulate import simulate_survey
from sssbathy.survey_check import SurveyCheck
from tests.pipeline.dying import DyingEstimator, FailingEstimator, StoppingEstimator

RASTERS = ("depth", "uncertainty", "confidence", "count")


@pytest.fixture(scope="module")
def six_lines(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A six-line simulated survey (four parallel lines, two crossing) and a pipeline for the network."""
    root = tmp_path_factory.mktemp("six_lines")
    settings, _ = resolve_settings("tiny", {"lines": 4, "crossing_lines": 2, "line_spacing_m": 12.0, "speed_mps": 3.0,
                                            "ping_rate_fraction": 0.3}, seed=11)  # about 220 pings a line
    simulate_survey(settings, root / "sim", seed=11)
    pipeline = {
        "version": 1, "crs": "EPSG:32633",
        "reader": {"type": "readers.xtf", "options": {"paths": ["sim/lines/*.xtf"]}},
        "sparse_depth": {"type": "sparse.altimeter"},
        "estimator": {"type": "estimators.fcn", "options": {"weights": "builtin"}},
        "fuser": {"type": "fusers.weighted"},
        "grid": {"resolution_m": 0.5},
        "writers": [
            {"type": "writers.geotiff", "options": {f"{name}_path": f"out/{name}.tif" for name in RASTERS}},
            {"type": "writers.coverage", "options": {"path": "out/coverage.geojson"}},
            {"type": "writers.pointcloud", "options": {"path": "out/points.las", "max_points": 5000}},
        ],
    }
    (root / "p.yaml").write_text(yaml.safe_dump(pipeline))
    return root / "p.yaml"


def _run(pipeline: Path, out: Path, execution: Execution) -> dict[str, np.ndarray]:
    summary = run_pipeline(load_pipeline(pipeline, out_dir=out), execution)
    assert len(summary.lines) == 6 and summary.grid is not None
    rasters = {}
    for name in RASTERS:
        with rasterio.open(out / f"{name}.tif") as src:
            rasters[name] = src.read(1)
            rasters[name + " tags"] = src.tags()
            rasters[name + " transform"] = src.transform
    rasters["points"] = np.frombuffer((out / "points.las").read_bytes()[400:], dtype=np.uint8)  # past the header's date
    rasters["coverage"] = (out / "coverage.geojson").read_text()
    rasters["check"] = summary.survey_check.describe()
    return rasters


def _assert_same(a: dict, b: dict) -> None:
    assert a.keys() == b.keys()
    for key in a:
        if isinstance(a[key], np.ndarray):
            np.testing.assert_array_equal(a[key], b[key], err_msg=key)  # to the last bit (NaN where NaN)
        else:
            assert a[key] == b[key], key


@pytest.fixture(scope="module")
def local_run(six_lines: Path, tmp_path_factory: pytest.TempPathFactory) -> dict:
    return _run(six_lines, tmp_path_factory.mktemp("local"), Execution(executor="local"))


def test_processes_give_the_local_grid_bit_for_bit(six_lines: Path, local_run: dict, tmp_path: Path) -> None:
    _assert_same(local_run, _run(six_lines, tmp_path, Execution(executor="processes", workers=2)))


def test_a_dask_local_cluster_gives_the_local_grid_bit_for_bit(six_lines: Path, local_run: dict, tmp_path: Path) -> None:
    pytest.importorskip("dask.distributed")
    _assert_same(local_run, _run(six_lines, tmp_path, Execution(executor="dask", workers=2)))


def test_each_input_file_is_read_once(six_lines: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The survey check estimates lines again and, when it blends, makes a second map: from the
    run's working copies, never from the inputs."""
    reads: list[Path] = []
    original = XtfReader.read

    def counted(self: XtfReader, path: Path):  # type: ignore[no-untyped-def]
        reads.append(Path(path))
        return original(self, path)

    monkeypatch.setattr(XtfReader, "read", counted)
    made_reference = []
    monkeypatch.setattr(SurveyCheck, "needs_reference_map", lambda self: made_reference.append(1) or True)  # blend always
    summary = run_pipeline(load_pipeline(six_lines, out_dir=tmp_path), Execution(executor="local"))
    assert len(reads) == 6 and len(set(reads)) == 6
    assert summary.survey_check is not None and summary.survey_check.checked and made_reference


def _count_opens(monkeypatch: pytest.MonkeyPatch, inputs: set[Path]) -> list[Path]:
    """Every open of one of ``inputs`` from now on (builtins.open and io.open, which pathlib uses)."""
    opens: list[Path] = []
    original = io.open

    def counting(file, *args, **kwargs):  # type: ignore[no-untyped-def]
        if isinstance(file, (str, Path)) and Path(file).resolve() in inputs:
            opens.append(Path(file).resolve())
        return original(file, *args, **kwargs)

    monkeypatch.setattr(builtins, "open", counting)
    monkeypatch.setattr(io, "open", counting)
    return opens


def test_each_input_file_is_opened_once(six_lines: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Parsed once and checksummed from the same read (the work folder's names): one open per file,
    and a resumed run that holds every line opens each once, to checksum it, and parses none."""
    inputs = {path.resolve() for path in (six_lines.parent / "sim" / "lines").glob("*.xtf")}
    assert len(inputs) == 6
    work = tmp_path / "work"
    pipeline = load_pipeline(six_lines, out_dir=tmp_path / "out", overrides=["estimator.type=estimators.flat"])
    opens = _count_opens(monkeypatch, inputs)
    run_pipeline(pipeline, Execution(executor="local", work_dir=work))
    assert sorted(opens) == sorted(inputs)
    opens.clear()
    monkeypatch.setattr(XtfReader, "read", lambda self, path: pytest.fail(f"{path} parsed again on resume"))
    run_pipeline(pipeline, Execution(executor="local", work_dir=work, resume=True))
    assert sorted(opens) == sorted(inputs)


def test_the_survey_phase_reads_the_files_in_the_workers(six_lines: Path, tmp_path: Path,
                                                        monkeypatch: pytest.MonkeyPatch) -> None:
    """With worker processes, the files are read and their soundings measured there (spawned
    workers do not see this process's patch): none read here when the pipeline names its CRS, only
    the first (for its CRS) with ``crs: auto``; the same survey, and the same grid, as in one process."""
    reads: list[str] = []
    original = XtfReader.read

    def counted(self: XtfReader, path: Path):  # type: ignore[no-untyped-def]
        reads.append(Path(path).name)
        return original(self, path)

    monkeypatch.setattr(XtfReader, "read", counted)
    flat = ["estimator.type=estimators.flat"]
    for crs, read_here in (([], []), (["crs=auto"], ["line_000.xtf"])):
        local = run_pipeline(load_pipeline(six_lines, out_dir=tmp_path / "local", overrides=flat + crs),
                             Execution(executor="local"))
        assert len(reads) == 6
        reads.clear()
        workers = run_pipeline(load_pipeline(six_lines, out_dir=tmp_path / "workers", overrides=flat + crs),
                               Execution(executor="processes", workers=2))
        assert reads == read_here
        reads.clear()
        assert workers.grid.crs == local.grid.crs
        assert [line["file"] for line in workers.lines] == [line["file"] for line in local.lines]
        assert [line["soundings"] for line in workers.lines] == [line["soundings"] for line in local.lines]
        np.testing.assert_array_equal(workers.grid.depth_m, local.grid.depth_m)
        np.testing.assert_array_equal(workers.grid.confidence, local.grid.confidence)


@pytest.mark.parametrize("executor", ["processes", "dask"])
def test_a_worker_killed_mid_run_gives_the_same_grid(six_lines: Path, tmp_path: Path, executor: str) -> None:
    """A worker killed while it runs a line (SIGKILL): its lines run again elsewhere, the map is the same."""
    if executor == "dask":
        pytest.importorskip("dask.distributed")
    pipeline = load_pipeline(six_lines, out_dir=tmp_path / "plain", overrides=["estimator.type=estimators.flat"])
    plain = run_pipeline(pipeline, Execution(executor="local")).grid
    marker = tmp_path / "died"
    options = DyingEstimator.Options(marker=marker, line_name="line_002.xtf")
    dying = replace(pipeline, estimator=StageSpec("estimator", DyingEstimator, options))
    grid = run_pipeline(dying, Execution(executor=executor, workers=2)).grid
    assert marker.is_file()  # a worker did die
    np.testing.assert_array_equal(grid.depth_m, plain.depth_m)
    np.testing.assert_array_equal(grid.confidence, plain.confidence)


def test_a_stopped_run_resumes_without_recomputing_its_finished_lines(six_lines: Path, tmp_path: Path) -> None:
    pipeline = load_pipeline(six_lines, out_dir=tmp_path / "out", overrides=["estimator.type=estimators.flat"])
    plain = run_pipeline(pipeline, Execution(executor="local")).grid
    assert not (six_lines.parent / ".sssbathy-work").exists()  # the default work folder goes after a run that succeeds
    estimated = tmp_path / "estimated.txt"
    options = StoppingEstimator.Options(estimated=estimated, stop_at="line_003.xtf", marker=tmp_path / "stopped")
    stopping = replace(pipeline, estimator=StageSpec("estimator", StoppingEstimator, options))
    with pytest.raises(KeyboardInterrupt):
        run_pipeline(stopping, Execution(executor="local"))
    first = estimated.read_text().split()
    assert first == ["line_000.xtf", "line_001.xtf", "line_002.xtf"]
    assert (six_lines.parent / ".sssbathy-work" / "p").is_dir()  # kept for --resume
    resumed = run_pipeline(stopping, Execution(executor="processes", workers=2, resume=True))
    assert sorted(estimated.read_text().split()[len(first):]) == ["line_003.xtf", "line_004.xtf", "line_005.xtf"]
    np.testing.assert_array_equal(resumed.grid.depth_m, plain.depth_m)
    np.testing.assert_array_equal(resumed.grid.confidence, plain.confidence)
    assert [line["file"] for line in resumed.lines] == [line["file"] for line in run_pipeline(pipeline).lines]
    assert not (six_lines.parent / ".sssbathy-work").exists()


def test_a_bad_line_stops_the_run_by_default_and_is_skipped_with_on_error_skip(six_lines: Path, tmp_path: Path) -> None:
    folder = tmp_path / "lines"
    shutil.copytree(six_lines.parent / "sim" / "lines", folder)
    bad = folder / "line_002.xtf"
    bad.write_bytes(bad.read_bytes()[:1000])  # cut short: the header and part of a ping
    text = six_lines.read_text().replace("sim/lines/*.xtf", str(folder / "*.xtf"))
    (tmp_path / "p.yaml").write_text(text)
    pipeline = load_pipeline(tmp_path / "p.yaml", overrides=["estimator.type=estimators.flat"])
    with pytest.raises(DataError, match="line_002.xtf"):
        run_pipeline(pipeline, Execution(executor="local"))
    with pytest.raises(DataError, match="line_002.xtf"):  # read by a worker: the same error
        run_pipeline(pipeline, Execution(executor="processes", workers=2))
    summary = run_pipeline(pipeline, Execution(executor="processes", workers=2, on_error="skip"))
    assert [path.name for path, _ in summary.failed_lines] == ["line_002.xtf"]
    assert len(summary.lines) == 5 and summary.grid is not None


def _worker_and_shared(shared: dict, item: int) -> tuple[int, str, int]:
    time.sleep(0.2)  # long enough that both workers take tasks of each map
    return os.getpid(), shared["phase"], item


def test_one_pool_of_workers_runs_every_map_with_its_own_shared_value() -> None:
    """The survey phase, the line phase and the check's second pass run on the same workers (no second start)."""
    with ProcessExecutor(2) as executor:
        survey = list(executor.map(_worker_and_shared, {"phase": "survey"}, range(6)))
        lines = list(executor.map(_worker_and_shared, {"phase": "lines"}, range(6)))
        again = list(executor.map(_worker_and_shared, {"phase": "check"}, range(3)))
        scratch = Path(executor._scratch.name)  # type: ignore[union-attr]
        assert [path.name for path in scratch.iterdir()] == ["shared-3.pickle"]  # only the last map's value is kept
    assert [(phase, item) for _, phase, item in survey] == [("survey", i) for i in range(6)]
    assert [(phase, item) for _, phase, item in lines] == [("lines", i) for i in range(6)]
    assert [(phase, item) for _, phase, item in again] == [("check", i) for i in range(3)]
    workers = {pid for pid, _, _ in survey}
    assert len(workers) == 2 and {pid for pid, _, _ in lines + again} <= workers
    assert not scratch.exists()  # removed when the executor closes


def test_auto_takes_worker_processes_only_for_surveys_worth_starting_them() -> None:
    assert resolve_auto("auto", 2, lines=5) == "processes"
    assert resolve_auto("auto", 2, lines=4) == "local"  # two lines per core or fewer
    assert resolve_auto("auto", 1, lines=100) == "local"  # one core
    assert resolve_auto("dask", 2, lines=1) == "dask"


def test_the_execution_block_is_validated_with_the_pipeline(six_lines: Path, tmp_path: Path) -> None:
    doc = yaml.safe_load(six_lines.read_text())
    doc["reader"]["options"]["paths"] = [str(six_lines.parent / "sim" / "lines" / "*.xtf")]
    doc["execution"] = {"executor": "cluster", "workers": 0, "schedular": "tcp://x:1"}
    (tmp_path / "p.yaml").write_text(yaml.safe_dump(doc))
    with pytest.raises(ConfigError) as raised:
        load_pipeline(tmp_path / "p.yaml")
    text = str(raised.value)
    assert "execution.executor" in text and "execution.workers" in text
    assert "execution.schedular: unknown key (did you mean 'scheduler'?)" in text
    doc["execution"] = {"executor": "processes", "workers": 2, "work_dir": "work"}
    (tmp_path / "p.yaml").write_text(yaml.safe_dump(doc))
    execution = load_pipeline(tmp_path / "p.yaml").execution
    assert execution.executor == "processes" and execution.workers == 2 and execution.work_dir == tmp_path / "work"


def test_a_line_whose_data_fails_in_the_line_phase_is_skipped_with_on_error_skip(six_lines: Path, tmp_path: Path) -> None:
    pipeline = load_pipeline(six_lines, out_dir=tmp_path, overrides=["estimator.type=estimators.flat"])
    failing = replace(pipeline, estimator=StageSpec("estimator", FailingEstimator, FailingEstimator.Options(line_name="line_004.xtf")))
    with pytest.raises(DataError, match="line_004.xtf: bad data in ping 7"):
        run_pipeline(failing, Execution(executor="local"))
    summary = run_pipeline(failing, Execution(executor="local", on_error="skip"))
    assert [(path.name, message.endswith("bad data in ping 7")) for path, message in summary.failed_lines] == [("line_004.xtf", True)]
    assert [Path(line["file"]).name for line in summary.lines] == [f"line_00{i}.xtf" for i in (0, 1, 2, 3, 5)]


def test_a_second_run_of_the_same_pipeline_is_refused_while_the_first_runs(six_lines: Path, tmp_path: Path) -> None:
    """Both would share the work folder (the first would remove it under the second) and the outputs."""
    pipeline = load_pipeline(six_lines, out_dir=tmp_path, overrides=["estimator.type=estimators.flat"])
    work = tmp_path / "work"
    work.mkdir()
    running = subprocess.Popen(["sleep", "60"])  # stands for the first run
    try:
        (work / "run.lock").write_text(str(running.pid))
        with pytest.raises(DataError, match=f"another sssbathy run \\(process {running.pid}\\) is using this work folder"):
            run_pipeline(pipeline, Execution(executor="local", work_dir=work))
    finally:
        running.kill()
        running.wait()
    # The first run was killed: its lock is taken over, and released at the end.
    assert run_pipeline(pipeline, Execution(executor="local", work_dir=work)).grid is not None
    assert not (work / "run.lock").exists()


def test_dask_workers_run_without_the_trim_threshold_and_others_are_named(caplog: pytest.LogCaptureFixture) -> None:
    """The LocalCluster's workers lack MALLOC_TRIM_THRESHOLD_ (the network runs twice as slow with
    it); a scheduler whose workers have it, as dask starts them by default, gets one warning."""
    distributed = pytest.importorskip("dask.distributed")
    from sssbathy.pipeline.executors import TRIM_THRESHOLD, UNSET_TRIM_THRESHOLD, DaskExecutor, worker_trim_threshold

    with DaskExecutor(None, 1) as ours:
        assert set(ours._client.run(worker_trim_threshold).values()) == {None}
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as theirs:
        with caplog.at_level(logging.WARNING, logger="sssbathy"), DaskExecutor(theirs.scheduler_address, 1):
            pass
    assert f"1 dask worker(s) run with {TRIM_THRESHOLD} set" in caplog.text and UNSET_TRIM_THRESHOLD in caplog.text
