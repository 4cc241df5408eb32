"""Calibrating sparse.nadir's first-echo angle on lines with a recorded altitude."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from sssbathy.cli.main import cli
from sssbathy.errors import DataFileError
from sssbathy.formats.npz import save_swath
from sssbathy.sparse.bottom_track import TrackerSettings, track_bottom
from sssbathy.sparse.calibration import calibrate_beam_edge
from sssbathy.formats import read_swath
from tests.conftest import EXAMPLE_XTF, SHARED_XTF
from tests.helpers import flat_swath


def _scotsman_path() -> Path:
    path = SHARED_XTF / "scotsman-iver2.xtf"
    return path if path.is_file() else EXAMPLE_XTF


def test_angle_of_the_real_sonar_and_what_it_buys() -> None:
    swath = read_swath(_scotsman_path())
    first_half, second_half = (swath.subset(np.arange(swath.n_pings) < swath.n_pings // 2),
                               swath.subset(np.arange(swath.n_pings) >= swath.n_pings // 2))
    result = calibrate_beam_edge([first_half])
    # docs/sparse.md: with the default (path) tracker 66.2 deg from the first half, 64.0 from the
    # second (median ratio); the per-ping tracker's picks sit later on the echo's rise: 64.1 / 63.3.
    assert result.edge_deg == pytest.approx(66.2, abs=0.5) and result.pings > 200
    per_ping = calibrate_beam_edge([first_half], TrackerSettings(method="ping"))
    assert per_ping.edge_deg == pytest.approx(64.1, abs=0.5)
    # Applied to the other half, which it never saw, the track meets the 0.20 m criterion.
    track = track_bottom(second_half, beam_edge_depression_deg=result.edge_deg)
    both = np.isfinite(track.altitude_m) & np.isfinite(second_half.altitude_m)
    assert np.median(np.abs(track.altitude_m[both] - second_half.altitude_m[both])) < 0.10


def test_cli_prints_the_setting_and_json(tmp_path: Path) -> None:
    result = CliRunner().invoke(cli, ["-q", "calibrate-nadir", str(_scotsman_path()), "--json"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    assert 64.5 < data["beam_edge_depression_deg"] < 67.0 and data["lines"][0]["pings"] == data["pings"]
    text = CliRunner().invoke(cli, ["-q", "calibrate-nadir", str(_scotsman_path())])
    assert "tracker: path, beam_edge_depression_deg: 65." in text.output
    text = CliRunner().invoke(cli, ["-q", "calibrate-nadir", str(_scotsman_path()), "--tracker", "ping"])
    assert "tracker: ping, beam_edge_depression_deg: 63." in text.output


def test_a_line_without_altimeter_is_a_one_line_error(tmp_path: Path) -> None:
    swath = flat_swath(pings=30)
    swath.altitude_m[:] = np.nan
    path = tmp_path / "no_altimeter.npz"
    save_swath(swath, path)
    with pytest.raises(DataFileError, match="no_altimeter.npz: only 0 pings have both"):
        calibrate_beam_edge([read_swath(path)])
    result = CliRunner().invoke(cli, ["calibrate-nadir", str(path)])
    assert result.exit_code == 1
    assert "no_altimeter.npz: only 0 pings" in result.output and len(result.output.strip().splitlines()) == 1
