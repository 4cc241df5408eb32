"""``sparse.dvl``: soundings from the four beams of a Janus Doppler velocity log."""

from __future__ import annotations

import numpy as np

from sssbathy.errors import DataError
from sssbathy.options import option
from sssbathy.products import Soundings
from sssbathy.sparse.base import SparseOptions, SparseSourceBase
from sssbathy.swath import Swath

DVL_KEY = "dvl_range_m"
"""Per-ping beam ranges, ``(pings, 4)`` metres along each beam (NaN: no bottom lock), in ``Swath.extra``."""


class DvlOptions(SparseOptions):
    beam_angle_deg: float = option(30.0, description="angle of each beam from the vehicle's vertical axis", unit="deg", gt=0, lt=90)
    mounting_yaw_deg: float = option(
        45.0, description="azimuth of beam 1 from the vehicle's forward axis; beams follow at 90 deg steps", unit="deg"
    )
    sigma_m: float = option(0.05, description="one-sigma uncertainty of a beam range", unit="m", gt=0)


def beam_directions(heading_deg: np.ndarray, pitch_deg: np.ndarray, roll_deg: np.ndarray, beam_angle_deg: float,
                    mounting_yaw_deg: float) -> np.ndarray:
    """Unit vectors (east, north, down) of the four beams per ping, ``(pings, 4, 3)``.

    Body frame x forward, y starboard, z down; rotated by roll (starboard down positive), pitch
    (nose up positive) and heading (clockwise from north).
    """
    b = np.radians(beam_angle_deg)
    az = np.radians(mounting_yaw_deg + 90.0 * np.arange(4))
    body = np.stack([np.sin(b) * np.cos(az), np.sin(b) * np.sin(az), np.full(4, np.cos(b))], axis=-1)  # (4, 3)
    phi, theta, psi = (np.radians(a)[:, None] for a in (roll_deg, pitch_deg, heading_deg))
    x, y, z = body[None, :, 0], body[None, :, 1], body[None, :, 2]
    # roll about x
    y1, z1 = y * np.cos(phi) - z * np.sin(phi), y * np.sin(phi) + z * np.cos(phi)
    # pitch about y (nose up lifts the forward axis: negative down component)
    x2, z2 = x * np.cos(theta) + z1 * np.sin(theta), -x * np.sin(theta) + z1 * np.cos(theta)
    # heading about the down axis: north = x cos(psi) - y sin(psi), east = x sin(psi) + y cos(psi)
    north = x2 * np.cos(psi) - y1 * np.sin(psi)
    east = x2 * np.sin(psi) + y1 * np.cos(psi)
    return np.stack([east, north, z2], axis=-1)


class DvlSource(SparseSourceBase):
    """Four soundings per ping around the vehicle, one per DVL beam, placed with the attitude.

    Needs per-ping beam ranges in the line (``extra["dvl_range_m"]``, shape pings x 4), as the
    simulator writes with ``--set dvl=true`` and the npz format carries.
    """

    name = "sparse.dvl"
    Options = DvlOptions
    options: DvlOptions

    def measure(self, swath: Swath) -> Soundings:
        ranges = swath.extra.get(DVL_KEY)
        if ranges is None:
            raise DataError(f"sparse.dvl: {swath.source}: the line carries no DVL beam ranges ({DVL_KEY})")
        ranges = np.asarray(ranges, dtype=np.float64).reshape(swath.n_pings, 4)
        d = beam_directions(swath.heading_deg, swath.pitch_deg, swath.roll_deg, self.options.beam_angle_deg,
                            self.options.mounting_yaw_deg)
        x = swath.x[:, None] + ranges * d[..., 0]
        y = swath.y[:, None] + ranges * d[..., 1]
        depth = swath.sensor_depth_m[:, None] + ranges * d[..., 2]
        ping = np.repeat(np.arange(swath.n_pings)[:, None], 4, axis=1)
        good = np.isfinite(depth)
        nadir = np.nanmean(np.where(good, depth, np.nan), axis=1) if good.any() else np.full(swath.n_pings, np.nan)
        return Soundings(x[good], y[good], depth[good], np.full(int(good.sum()), self.options.sigma_m), ping[good],
                         self.name, nadir)
