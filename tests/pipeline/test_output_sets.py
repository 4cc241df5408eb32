"""A run's outputs replace the previous set as a whole: after a failure, a kill or a full disk there is
the old set or the new one, never a mix, and the next run leaves no temporary file."""

from __future__ import annotations

import hashlib
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from sssbathy.atomic import JOURNAL_GLOB, atomic_path, finish_interrupted_sets, output_set
from sssbathy.errors import DataError
from tests.conftest import default_sigint
from tests.helpers import flat_xtf_pipeline

ROOT = Path(__file__).resolve().parents[2]
XTF = ROOT / "examples" / "data" / "scotsman-iver2.xtf"
# Deterministic outputs only (a GeoPackage records its write time), so that a file's hash says which run wrote it.
PIPELINE = flat_xtf_pipeline(
    XTF, "{type: writers.geotiff, options: {depth_path: out/depth.tif, uncertainty_path: out/uncertainty.tif, count_path: out/count.tif}}",
    "{type: writers.pointcloud, options: {path: out/points.ply}}")
NEW = ["--set", "grid.resolution_m=0.4", "--set", "estimator.options.slope_prior_deg=8"]


def _hashes(folder: Path) -> dict[str, str]:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(folder.iterdir()) if not p.name.startswith(".")}


def _run(pipeline: Path, *extra: str, **popen) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "sssbathy", "run", str(pipeline), *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=default_sigint, **popen)


def test_outputs_in_a_set_replace_the_previous_ones_together_or_not_at_all(tmp_path: Path) -> None:
    a, b = tmp_path / "a.txt", tmp_path / "sub" / "b.txt"
    for path in (a, b):
        path.parent.mkdir(exist_ok=True)
        path.write_text("old")
    with pytest.raises(RuntimeError):
        with output_set():
            with atomic_path(a) as tmp:
                tmp.write_text("new")
            assert a.read_text() == "old"  # written and checked, not yet in place
            raise RuntimeError("the next writer fails")
    assert a.read_text() == "old" and b.read_text() == "old"
    assert not [p for p in tmp_path.rglob(".*")]
    with output_set():
        for path in (a, b):
            with atomic_path(path) as tmp:
                tmp.write_text("new")
        assert a.read_text() == "old"
    assert a.read_text() == "new" and b.read_text() == "new"
    assert not [p for p in tmp_path.rglob(".*")]


def test_a_set_killed_while_renaming_is_finished_by_the_next_run(tmp_path: Path) -> None:
    # What a SIGKILL between two renames leaves: the journal, one output renamed, one still temporary.
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True).stdout.strip()
    (tmp_path / "a.tif").write_text("new")
    (tmp_path / "b.tif").write_text("old")
    (tmp_path / f".b.{dead}.x.part.tif").write_text("new")
    (tmp_path / f".sssbathy-outputs.{dead}.journal").write_text(f'[[".a.{dead}.y.part.tif", "a.tif"], [".b.{dead}.x.part.tif", "b.tif"]]')
    assert finish_interrupted_sets(tmp_path) == [tmp_path / "b.tif"]
    assert (tmp_path / "b.tif").read_text() == "new"
    assert not list(tmp_path.glob(JOURNAL_GLOB)) and not list(tmp_path.glob(".*part*"))


def test_a_set_killed_while_writing_its_journal_leaves_the_previous_outputs(tmp_path: Path) -> None:
    # What a SIGKILL while the journal is written leaves: its staged journal, the outputs untouched.
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True).stdout.strip()
    (tmp_path / "a.tif").write_text("old")
    (tmp_path / f".sssbathy-outputs.{dead}.journal-new").write_text('[[".a.')  # cut short
    live = tmp_path / f".sssbathy-outputs.{os.getpid()}.journal-new"  # a live run's, being written
    live.write_text("[]")
    assert finish_interrupted_sets(tmp_path) == []
    assert (tmp_path / "a.tif").read_text() == "old"
    assert sorted(p.name for p in tmp_path.glob(".*")) == [live.name]


def test_a_journal_that_cannot_be_written_keeps_the_previous_outputs(tmp_path: Path, monkeypatch) -> None:
    target = tmp_path / "depth.tif"
    target.write_text("old")

    def full(*_args, **_kwargs):
        raise OSError(28, "No space left on device", str(tmp_path / ".sssbathy-outputs.journal-new"))

    with pytest.raises(DataError, match="No space left on device.*previous outputs are kept"):
        with output_set():
            with atomic_path(target) as tmp:
                tmp.write_text("new")
            monkeypatch.setattr(Path, "write_text", full)
    monkeypatch.undo()
    assert target.read_text() == "old"
    assert not list(tmp_path.glob(".*"))


@pytest.mark.parametrize("kill", [signal.SIGKILL, signal.SIGINT])
def test_a_killed_run_leaves_the_old_set_or_the_new_one(tmp_path: Path, kill: signal.Signals) -> None:
    pipeline = tmp_path / "survey.yaml"
    pipeline.write_text(PIPELINE)
    out = tmp_path / "out"
    started = time.perf_counter()
    assert _run(pipeline, *NEW).wait(timeout=300) == 0
    duration = time.perf_counter() - started
    new = _hashes(out)
    assert _run(pipeline).wait(timeout=300) == 0
    old = _hashes(out)
    changed = [name for name in old if old[name] != new[name]]
    assert len(changed) >= 3  # depth, uncertainty and the points differ between the two runs
    current, other = (old, new), (NEW, [])
    # Kills spread over the run, most of them in its last third, where the outputs are written.
    for fraction in (0.3, 0.6, 0.75, 0.85, 0.92, 0.97):
        process = _run(pipeline, *(other[0] if current[0] is old else other[1]))
        time.sleep(fraction * duration)
        process.send_signal(kill)
        process.wait(timeout=300)
        state = _hashes(out)
        assert state in (old, new), f"a mix after a kill at {fraction:.0%} of the run: " + ", ".join(
            f"{name}: {'old' if state.get(name) == old[name] else 'new' if state.get(name) == new[name] else 'neither'}"
            for name in old)
        current = (old, new) if state == old else (new, old)
    assert _run(pipeline).wait(timeout=300) == 0
    assert not [p.name for p in out.iterdir() if p.name.startswith(".")]


def _can_mount_tmpfs() -> bool:
    if shutil.which("unshare") is None:
        return False
    probe = subprocess.run(["unshare", "-rm", "sh", "-c", "mount -t tmpfs -o size=64k tmpfs /mnt 2>/dev/null || mount -t tmpfs -o size=64k tmpfs /tmp"],
                           capture_output=True, timeout=30)
    return probe.returncode == 0


FULL_DISK_CASES = {
    # writer, the outputs' names, the option that makes the second run's outputs too big for the disk
    "GeoTIFF (GDAL)": ("{type: writers.geotiff, options: {depth_path: out/depth.tif, uncertainty_path: out/uncertainty.tif, "
                       "count_path: out/count.tif}}", ["count.tif", "depth.tif", "uncertainty.tif"], "grid.resolution_m=0.1"),
    "PLY (open3d)": ("{type: writers.pointcloud, options: {path: out/points.ply, max_points: 2000}}", ["points.ply"],
                     "writers.0.options.max_points=200000"),
    "LAS (laspy)": ("{type: writers.pointcloud, options: {path: out/points.las, max_points: 2000}}", ["points.las"],
                    "writers.0.options.max_points=200000"),
}


@pytest.mark.skipif(not sys.platform.startswith("linux") or not _can_mount_tmpfs(),
                    reason="needs a tmpfs mount in a user namespace (unshare -rm)")
@pytest.mark.parametrize("case", FULL_DISK_CASES)
def test_a_full_disk_keeps_the_previous_outputs_and_says_so_in_one_line(tmp_path: Path, case: str) -> None:
    writer, names, bigger = FULL_DISK_CASES[case]
    pipeline = tmp_path / "survey.yaml"
    pipeline.write_text(flat_xtf_pipeline(XTF, writer))
    out = tmp_path / "out"
    out.mkdir()
    # In a mount namespace of its own, a 400 kB tmpfs over the output folder: the first run's
    # outputs fit (about 100 kB), the second run's do not.
    script = textwrap.dedent(f"""\
        set -u
        mount -t tmpfs -o size=400k tmpfs {out}
        {sys.executable} -m sssbathy run {pipeline} >/dev/null 2>&1 || echo first-run-failed
        sha256sum {out}/*
        {sys.executable} -m sssbathy run {pipeline} --set {bigger} >/dev/null 2>{tmp_path}/err
        echo "rc=$?"
        sha256sum {out}/*
        ls -A {out}
        """)
    result = subprocess.run(["unshare", "-rm", "sh", "-c", script], capture_output=True, text=True, timeout=600,
                            env={**os.environ, "PYTHONPATH": str(ROOT)})
    lines = result.stdout.splitlines()
    assert "first-run-failed" not in lines, result.stdout + result.stderr
    rc = next(line for line in lines if line.startswith("rc="))
    before, after = lines[: lines.index(rc)], lines[lines.index(rc) + 1 :]
    listing = after[len(before):]
    assert rc == "rc=1"
    assert after[: len(before)] == before  # every previous output byte for byte
    assert sorted(listing) == names  # no temporary file left
    error = (tmp_path / "err").read_text().strip().splitlines()
    assert len(error) == 1, error
    assert str(out) in error[0] and ("No space left" in error[0] or "disk" in error[0]), error


def test_a_run_writing_the_outputs_of_another_running_pipeline_is_refused(tmp_path: Path) -> None:
    """Two pipelines (two work folders) with one output in common: the second run is refused at the start."""
    from sssbathy.pipeline import load_pipeline, run_pipeline

    pipeline = tmp_path / "survey.yaml"
    pipeline.write_text(PIPELINE.split("  - {type: writers.pointcloud")[0])
    other = tmp_path / "other.yaml"
    other.write_text(PIPELINE.replace("uncertainty_path: out/uncertainty.tif, ", "").split("  - {type: writers.pointcloud")[0])
    lock = tmp_path / "out" / ".depth.tif.sssbathy-lock"
    lock.parent.mkdir()
    running = subprocess.Popen(["sleep", "60"])  # stands for the run of survey.yaml
    try:
        lock.write_text(str(running.pid))
        with pytest.raises(DataError, match=f"out/depth.tif: another sssbathy run \\(process {running.pid}\\) is writing this output"):
            run_pipeline(load_pipeline(other))
    finally:
        running.kill()
        running.wait()
    assert not (tmp_path / "out" / "count.tif").exists()  # refused before anything was written
    # That run was killed: its lock is taken over, and released at the end.
    assert run_pipeline(load_pipeline(other)).grid is not None
    assert not lock.exists()
