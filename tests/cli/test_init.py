"""sssbathy init: from a folder of survey lines to a pipeline that runs as written."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
import rasterio
from click.testing import CliRunner

from sssbathy.cli.main import cli
from sssbathy.formats.xtf import XTFFileHeader
from sssbathy.init_pipeline import NAV_CRS_PLACEHOLDER
from sssbathy.sim.settings import resolve_settings
from sssbathy.sim.simulate import simulate_survey

OUTPUTS = ["coverage.gpkg", "depth.tif", "quicklook.png", "soundings.gpkg", "uncertainty.tif"]


def _init_and_run(folder: Path, work: Path, monkeypatch: pytest.MonkeyPatch) -> tuple[str, str, Path]:
    monkeypatch.chdir(work)
    runner = CliRunner()
    made = runner.invoke(cli, ["init", str(folder.relative_to(work)), "-o", "p.yaml"])
    assert made.exit_code == 0, made.output
    ran = runner.invoke(cli, ["-q", "run", "p.yaml", "--out", "out/"])
    assert ran.exit_code == 0, ran.output
    assert sorted(p.name for p in (work / "out").iterdir()) == OUTPUTS
    with rasterio.open(work / "out" / "uncertainty.tif") as src:
        assert src.units == ("m",) and src.read(1, masked=True).count() > 1000
    return made.output, ran.output, work / "p.yaml"


def test_init_on_a_folder_of_simulated_xtf_lines(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    settings, _ = resolve_settings("tiny", {"lines": 1, "crossing_lines": 1}, seed=3)
    survey = simulate_survey(settings, tmp_path / "sim", seed=3)
    folder = tmp_path / "lines"
    folder.mkdir()
    for xtf in survey.lines_xtf:
        shutil.copy(xtf, folder)
    output, _, pipeline = _init_and_run(folder, tmp_path, monkeypatch)
    text = pipeline.read_text()
    assert "type: sparse.altimeter" in text and "lines/line_000.xtf" in text and "lines/line_001.xtf" in text
    assert "wrote p.yaml for 2 line(s)" in output


def test_init_on_the_iver2_line_skips_what_it_cannot_read(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                         scotsman_xtf: Path, r2sonic_xtf: Path) -> None:
    folder = tmp_path / "lines"
    folder.mkdir()
    shutil.copy(scotsman_xtf, folder)
    shutil.copy(r2sonic_xtf, folder)
    (folder / "notes.txt").write_text("log")
    output, ran, pipeline = _init_and_run(folder, tmp_path, monkeypatch)
    assert "1 line(s), 460 pings" in ran and "(1 more ping dropped by the reader, see `sssbathy info`)" in ran
    assert f"skipped {folder / r2sonic_xtf.name}: no sidescan channels (port and starboard)" in output
    assert f"skipped {folder / 'notes.txt'}: not a survey file sssbathy reads (.xtf, .npz)" in output
    assert "scotsman-iver2.xtf" in pipeline.read_text() and r2sonic_xtf.name not in pipeline.read_text()


def test_projected_navigation_leaves_a_placeholder_that_validate_refuses(tmp_path: Path, scotsman_xtf: Path,
                                                                          monkeypatch: pytest.MonkeyPatch) -> None:
    data = bytearray(scotsman_xtf.read_bytes())
    data[XTFFileHeader.NavUnits.offset] = 0  # projected metres: the file does not say in which CRS
    (tmp_path / "projected.xtf").write_bytes(bytes(data))
    monkeypatch.chdir(tmp_path)
    runner = CliRunner()
    assert runner.invoke(cli, ["init", "projected.xtf", "-o", "p.yaml"]).exit_code == 0
    assert f"nav_crs: {NAV_CRS_PLACEHOLDER}" in (tmp_path / "p.yaml").read_text()
    result = runner.invoke(cli, ["validate", "p.yaml"])
    assert result.exit_code == 2 and "reader.options.nav_crs: not a valid CRS" in result.stderr
    assert runner.invoke(cli, ["init", "projected.xtf", "-o", "p.yaml"]).exit_code == 2  # no overwrite without --force
    nothing = runner.invoke(cli, ["init", "nothing-here", "-o", "q.yaml"])
    assert nothing.exit_code == 1 and "no survey line sssbathy can read in nothing-here" in nothing.stderr
