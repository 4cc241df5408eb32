"""readers.xtf on the real Iver2 recording, checked against values read independently with pyxtf."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest
import pyxtf
from pyproj import CRS, Transformer

from sssbathy.errors import DataFileError
from sssbathy.formats.xtf_swath import sidescan_pairs
from sssbathy.readers.xtf import XtfOptions, XtfReader
from sssbathy.stages.base import RunContext


def _reader(**options) -> XtfReader:
    return XtfReader(XtfOptions(paths=["unused"], **options), RunContext(crs=None))


@pytest.fixture
def pyxtf_pings(scotsman_xtf: Path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        _, packets = pyxtf.xtf_read(str(scotsman_xtf))
    return packets[pyxtf.XTFHeaderType.sonar]


def test_counts_range_and_samples(scotsman_xtf: Path) -> None:
    swath = _reader().read(scotsman_xtf)
    assert swath.n_pings == 460  # 461 pings, the first with all-zero navigation dropped
    assert swath.n_samples == 1024
    np.testing.assert_allclose(swath.slant_range_m, 29.98, atol=0.01)
    np.testing.assert_allclose(swath.sound_speed_mps, 1500.0)
    np.testing.assert_allclose(swath.sample_spacing_m, 29.9835 / 1024, rtol=1e-6)
    assert swath.crs == CRS.from_epsg(4326)
    assert swath.frequency_hz == 600_000.0


def test_a_ping_before_the_first_fix_is_counted_at_info_level(scotsman_xtf: Path, caplog: pytest.LogCaptureFixture) -> None:
    """The Iver2 line's first ping has no navigation: routine, so it is counted on the swath and
    logged at info level, not warned about on every command."""
    import logging

    with caplog.at_level(logging.INFO):  # a CLI test earlier may have raised the root level
        swath = _reader().read(scotsman_xtf)
    assert swath.dropped_pings == {"zero or invalid navigation or time": 1}
    records = [r for r in caplog.records if "dropped 1 of 461 pings" in r.getMessage()]
    assert [r.levelno for r in records] == [logging.INFO]


def test_many_pings_without_a_fix_are_a_warning(scotsman_xtf: Path, caplog: pytest.LogCaptureFixture) -> None:
    from sssbathy.formats.xtf import read_sonar

    sonar = read_sonar(scotsman_xtf)
    sonar.fields["SensorXcoordinate"][1:11] = 0
    sonar.fields["SensorYcoordinate"][1:11] = 0
    with caplog.at_level("WARNING"):
        swath = _reader().to_swath(sonar)
    assert swath.n_pings == 450
    assert "dropped 11 of 461 pings: 11 with zero or invalid navigation or time" in caplog.text


def test_channels_nadir_first_match_pyxtf(scotsman_xtf: Path, pyxtf_pings) -> None:
    swath = _reader().read(scotsman_xtf)
    ping = pyxtf_pings[1]  # first ping with navigation
    np.testing.assert_array_equal(swath.port[0], ping.data[0][::-1])  # stored far range first
    np.testing.assert_array_equal(swath.starboard[0], ping.data[1])
    # Near nadir both channels saturate (32767), at far range they do not.
    assert swath.port[0, 0] == 32767 and swath.starboard[0, 0] == 32767


def test_navigation_and_attitude_match_pyxtf(scotsman_xtf: Path, pyxtf_pings) -> None:
    swath = _reader(interpolate_held_nav=False).read(scotsman_xtf)
    good = pyxtf_pings[1:]
    np.testing.assert_allclose(swath.x, [p.SensorXcoordinate for p in good], rtol=0, atol=1e-12)
    np.testing.assert_allclose(swath.y, [p.SensorYcoordinate for p in good], rtol=0, atol=1e-12)
    np.testing.assert_allclose(swath.heading_deg, [p.SensorHeading for p in good], atol=1e-4)
    np.testing.assert_allclose(swath.altitude_m, [p.SensorPrimaryAltitude for p in good], atol=1e-5)
    water = swath.sensor_depth_m + swath.altitude_m
    assert 25.2 <= water.min() and water.max() <= 27.3
    assert swath.time_s[0] == pytest.approx(1378847588.13, abs=0.01)  # 2013-09-10T21:13:08.13Z
    assert swath.duration_s == pytest.approx(52.1, abs=0.2)


def test_lonlat_converted_to_utm(scotsman_xtf: Path) -> None:
    swath = _reader().read(scotsman_xtf)
    utm = swath.to_crs(CRS.from_epsg(32619))
    expected = Transformer.from_crs(4326, 32619, always_xy=True).transform(swath.x, swath.y)
    np.testing.assert_allclose(utm.x, expected[0], atol=1e-6)
    np.testing.assert_allclose(utm.y, expected[1], atol=1e-6)
    assert 512_000 < utm.x.mean() < 513_000 and 5_365_000 < utm.y.mean() < 5_366_000
    # At -68.83 deg, 0.172 deg east of the zone's central meridian (-69), true north points
    # west of grid north by the convergence 0.172 * sin(48.445 deg) = 0.129 deg, so a grid
    # heading is the true heading minus that.
    shift = (utm.heading_deg - swath.heading_deg + 180) % 360 - 180
    np.testing.assert_allclose(shift, -0.172 * np.sin(np.radians(48.445)), atol=0.002)


def test_no_sidescan_channels(r2sonic_xtf: Path) -> None:
    with pytest.raises(DataFileError, match=r"r2sonic-multibeam-no-sidescan\.xtf: no port/starboard sidescan channels \(channels in file header: 1 bathy"):
        _reader().read(r2sonic_xtf)


def test_projected_navigation_requires_crs(scotsman_xtf: Path, tmp_path: Path) -> None:
    data = bytearray(scotsman_xtf.read_bytes())
    nav_units_offset = 1 + 1 + 8 + 8 + 16 + 2 + 64 + 64
    data[nav_units_offset : nav_units_offset + 2] = (0).to_bytes(2, "little")
    path = tmp_path / "projected.xtf"
    path.write_bytes(bytes(data))
    with pytest.raises(DataFileError, match="projected.xtf: navigation is projected .*set the readers.xtf option nav_crs"):
        _reader().read(path)
    swath = _reader(nav_crs="EPSG:32619").read(path)
    assert swath.crs == CRS.from_epsg(32619)


def test_full_sound_velocity_convention(scotsman_xtf: Path) -> None:
    # This file records half the sound speed (750 m/s): taken as the full speed it is no sound speed
    # in water, and every ping is refused rather than ranged at half its distance.
    with pytest.raises(DataFileError, match="no usable ping .*460 with sound_speed_mps outside 1,300-1,800 m/s"):
        _reader(sound_velocity="full").read(scotsman_xtf)


def test_held_navigation_is_interpolated(scotsman_xtf: Path, pyxtf_pings) -> None:
    raw = _reader(interpolate_held_nav=False).read(scotsman_xtf)
    smooth = _reader().read(scotsman_xtf)
    # The navigation updates slower than the sonar pings: about half the pings repeat a fix.
    assert len(np.unique(raw.x)) < 0.6 * raw.n_pings
    assert len(np.unique(smooth.x)) > 0.95 * smooth.n_pings
    fixes = np.r_[True, (np.diff(raw.x) != 0) | (np.diff(raw.y) != 0)]
    np.testing.assert_array_equal(smooth.x[fixes], raw.x[fixes])  # fixes themselves untouched
    inside = (smooth.x >= np.minimum.accumulate(raw.x) - 1) & (smooth.x <= raw.x.max())
    assert inside.all()


def _dual_frequency_file(scotsman_xtf: Path, tmp_path: Path) -> tuple[Path, np.ndarray, np.ndarray]:
    """The Iver2 line rewritten with a second, different channel pair: 850 kHz (channels 0/1, the
    recorded samples) then 410 kHz (channels 2/3, made-up samples), high frequency first so that
    choosing by frequency and choosing by channel number differ."""
    from sssbathy.formats.xtf_write import write_xtf

    swath = _reader().read(scotsman_xtf)
    swath.frequency_hz = 850e3
    low_port = (swath.port // 2 + 7).astype(np.uint16)
    low_starboard = (swath.starboard // 3 + 5).astype(np.uint16)
    path = tmp_path / "dual.xtf"
    write_xtf(swath, path, more_pairs=[(low_port, low_starboard, 410e3)])
    return path, low_port, low_starboard


def test_multi_frequency_pair_chosen_by_option(scotsman_xtf: Path, tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    path, low_port, low_starboard = _dual_frequency_file(scotsman_xtf, tmp_path)
    original = _reader().read(scotsman_xtf)
    with caplog.at_level("INFO", logger="sssbathy.formats.xtf_swath"):
        first = _reader().read(path)
    assert "850 kHz (channels 0/1), 410 kHz (channels 2/3)" in caplog.text
    np.testing.assert_array_equal(first.port, original.port)
    assert first.frequency_hz == 850e3
    for choice in ("low", 400, 410.0):
        low = _reader(frequency=choice).read(path)
        np.testing.assert_array_equal(low.port, low_port)
        np.testing.assert_array_equal(low.starboard, low_starboard)
        assert low.frequency_hz == 410e3
    high = _reader(frequency="high").read(path)
    np.testing.assert_array_equal(high.starboard, original.starboard)
    # Navigation and range do not depend on the pair.
    np.testing.assert_allclose(high.x, low.x)
    np.testing.assert_allclose(high.slant_range_m, low.slant_range_m)


def _delayed_copy(scotsman_xtf: Path, tmp_path: Path, skip: int):
    """The Iver2 line with its first ``skip`` samples not recorded, written with the matching
    TimeDelay: the line as read, the delay (s) and the written file."""
    import dataclasses

    from sssbathy.formats.xtf_write import write_xtf

    full = _reader().read(scotsman_xtf)
    delay = skip * full.sample_spacing_m[0] / (full.sound_speed_mps[0] / 2.0)
    late = dataclasses.replace(full, port=full.port[:, skip:].copy(), starboard=full.starboard[:, skip:].copy())
    path = tmp_path / "delayed.xtf"
    write_xtf(late, path, time_delay_s=delay)
    return full, delay, path


def test_time_delay_pads_the_unrecorded_near_range(scotsman_xtf: Path, tmp_path: Path) -> None:
    """A recording that starts 60 samples (1.8 m) after the transmit (XTF TimeDelay) reads back as
    the full-range recording with those samples zero, at the same slant range and sample spacing,
    and the bottom trackers find the same first return in it (the first echo is at 3-13 m)."""
    skip = 60
    full, _, path = _delayed_copy(scotsman_xtf, tmp_path, skip)
    back = _reader().read(path)
    assert back.port.shape == full.port.shape
    assert not back.port[:, :skip].any() and not back.starboard[:, :skip].any()
    np.testing.assert_array_equal(back.port[:, skip:], full.port[:, skip:])
    np.testing.assert_array_equal(back.starboard[:, skip:], full.starboard[:, skip:])
    np.testing.assert_allclose(back.slant_range_m, full.slant_range_m, rtol=1e-5)
    np.testing.assert_allclose(back.sample_spacing_m, full.sample_spacing_m, rtol=1e-5)
    from sssbathy.sparse.bottom_track import TrackerSettings, track_bottom

    for method, p95 in (("ping", 0.01), ("path", 0.2)):
        difference = np.abs(track_bottom(back, TrackerSettings(method=method)).first_return_m
                            - track_bottom(full, TrackerSettings(method=method)).first_return_m)
        # The step from the zeros to the first recorded sample is no seabed edge.
        assert np.nanmedian(difference) < 0.02 and np.nanpercentile(difference, 95) < p95, method


def test_time_delay_without_time_duration_is_refused(scotsman_xtf: Path, tmp_path: Path) -> None:
    from sssbathy.formats.xtf_write import write_xtf

    full = _reader().read(scotsman_xtf)
    path = tmp_path / "no_duration.xtf"
    # A delay as long as the whole range leaves a TimeDuration of 0: the samples' range is unknown.
    write_xtf(full, path, time_delay_s=float(full.slant_range_m[0] / (full.sound_speed_mps[0] / 2.0)))
    with pytest.raises(DataFileError, match=r"no_duration.xtf: channel \d has a TimeDelay but no TimeDuration"):
        _reader().read(path)


def test_layback_places_the_sonar_behind_along_the_track(scotsman_xtf: Path) -> None:
    """With a 10 m layback each ping sits where the recorded track was 10 m earlier: on the path
    itself (also where the Iver2 line curves) and 10 m back along it."""
    from sssbathy.formats.xtf import read_sonar

    recorded = _reader().read(scotsman_xtf).to_crs(CRS.from_epsg(32619))
    towed = _reader(layback=10.0).read(scotsman_xtf).to_crs(CRS.from_epsg(32619))
    along = np.r_[0.0, np.cumsum(np.hypot(np.diff(recorded.x), np.diff(recorded.y)))]
    later = along >= 10.0
    # Where the recorded track passed 10 m before each ping (linear between recorded positions).
    expected_x = np.interp(along[later] - 10.0, along, recorded.x)
    expected_y = np.interp(along[later] - 10.0, along, recorded.y)
    offset = np.hypot(towed.x[later] - expected_x, towed.y[later] - expected_y)
    assert offset.max() < 0.05  # geodesic against UTM distances: millimetres apart
    # Before the track had run 10 m the sonar is behind the first recorded position, by what is left of the 10 m.
    early = ~later
    behind_first = np.hypot(towed.x[early] - recorded.x[0], towed.y[early] - recorded.y[0])
    np.testing.assert_allclose(behind_first, 10.0 - along[early], atol=0.05)
    # "recorded" takes each ping's Layback field (0 in this file: nothing moves; set to 10 m here).
    sonar = read_sonar(scotsman_xtf)
    np.testing.assert_array_equal(_reader(layback="recorded").to_swath(sonar).x, _reader().to_swath(sonar).x)
    sonar.fields["Layback"][:] = 10.0
    np.testing.assert_allclose(_reader(layback="recorded").to_swath(sonar).x, _reader(layback=10.0).read(scotsman_xtf).x)


@pytest.mark.parametrize("bad", [1e30, float("inf"), -0.5])
def test_a_corrupt_time_delay_is_refused_before_padding(scotsman_xtf: Path, tmp_path: Path, bad: float) -> None:
    """A TimeDelay that is not a delay (huge, infinite, negative: a bit-flipped field) would make the
    reader pad every ping without bound; it is refused naming the channel and ping."""
    import struct

    full, delay, path = _delayed_copy(scotsman_xtf, tmp_path, 60)
    data = path.read_bytes()
    written = struct.pack("<f", np.float32(delay))
    assert data.count(written) >= 2 * full.n_pings  # the field of every channel of every ping
    path.write_bytes(data.replace(written, struct.pack("<f", np.float32(bad))))
    with pytest.raises(DataFileError, match=r"delayed.xtf: channel \d, ping \d+: TimeDelay .* is not a delay"):
        _reader().read(path)


def test_a_corrupt_sample_count_drops_that_ping_only(scotsman_xtf: Path, caplog: pytest.LogCaptureFixture) -> None:
    """NumSamples = 2 on one starboard ping (or 60,000 on a port ping) would stretch that ping's slant
    range 512 times, or make the image that wide for every ping; those pings are dropped and logged."""
    from sssbathy.formats.xtf import read_sonar

    sonar = read_sonar(scotsman_xtf)
    before = _reader().to_swath(sonar)
    port, starboard = sidescan_pairs(sonar)[0]
    starboard.samples[100] = starboard.samples[100][:2]
    port.samples[200] = np.zeros(60_000, dtype=port.samples[200].dtype)
    with caplog.at_level("WARNING"):
        after = _reader().to_swath(sonar)
    assert after.n_pings == before.n_pings - 2
    assert after.port.shape[1] == before.port.shape[1]
    assert after.slant_range_m.max() == pytest.approx(before.slant_range_m.max())
    assert "dropped 3 of" in caplog.text and "2 with a sample count" in caplog.text and "corrupt NumSamples" in caplog.text


def test_a_file_over_max_line_gb_is_refused_before_it_is_read(scotsman_xtf: Path) -> None:
    """The example file is 2,066,304 bytes."""
    with pytest.raises(DataFileError, match=r"scotsman-iver2.xtf: the file would take 0.00207 GB of memory, "
                                            r"more than the reader's max_line_gb \(0.002 GB\)"):
        _reader(max_line_gb=0.002).read(scotsman_xtf)
    assert _reader(max_line_gb=0.0021).read(scotsman_xtf).n_pings == 460


def test_a_waterfall_over_max_line_gb_is_refused_before_it_is_padded(scotsman_xtf: Path, tmp_path: Path) -> None:
    """Only the last 100 of 1,024 samples recorded, after a TimeDelay of the other 924: a small
    file whose waterfall, padded back to 1,024 samples, is 460 pings x 2 x 1,024 x 2 bytes = 1.88 MB."""
    _, _, path = _delayed_copy(scotsman_xtf, tmp_path, 924)
    assert path.stat().st_size < 1_000_000
    with pytest.raises(DataFileError, match=r"delayed.xtf: the waterfall \(460 pings x 2 channels x 1024 samples\) "
                                            r"would take 0.00188 GB of memory"):
        _reader(max_line_gb=0.001).read(path)
    assert _reader(max_line_gb=0.002).read(path).port.shape == (460, 1024)
