"""Writing sidescan lines as XTF (sonar packets with port and starboard channels), using pyxtf's structures.

The files follow the conventions :mod:`sssbathy.formats.xtf` reads: lon/lat navigation
(NavUnits 3), SoundVelocity as half the sound speed, the port channel far range first, uint16
samples.
"""

from __future__ import annotations

import ctypes
import datetime as dt
from pathlib import Path

import numpy as np
from pyproj import Transformer
from pyxtf import XTFFileHeader, XTFPingChanHeader, XTFPingHeader
from pyxtf.enumerations import XTFChannelType, XTFHeaderType

from sssbathy.atomic import atomic_path
from sssbathy.swath import Swath


def write_xtf(swath: Swath, path: Path, sonar_name: str = "sssbathy-sim") -> None:
    """Write ``swath`` (uint16 samples) as an XTF file at ``path`` (atomically)."""
    header = XTFFileHeader()
    header.SonarName = sonar_name.encode()[:15]
    header.NavUnits = 3
    header.NumberOfSonarChannels = 2
    for i, kind in enumerate((XTFChannelType.port.value, XTFChannelType.stbd.value)):
        info = header.ChanInfo[i]
        info.TypeOfChannel = kind
        info.SubChannelNumber = i
        info.BytesPerSample = 2
        info.SampleFormat = 3  # uint16
        info.Reserved = swath.n_samples
    lon, lat = Transformer.from_crs(swath.crs, 4326, always_xy=True).transform(swath.x, swath.y)
    heading = swath.to_crs("EPSG:4326").heading_deg  # XTF headings are true headings
    port = np.ascontiguousarray(swath.port[:, ::-1].astype("<u2"))
    starboard = np.ascontiguousarray(swath.starboard.astype("<u2"))
    n = swath.n_samples
    packet_bytes = ctypes.sizeof(XTFPingHeader) + 2 * (ctypes.sizeof(XTFPingChanHeader) + 2 * n)
    with atomic_path(path) as tmp, open(tmp, "wb") as out:
        out.write(bytes(header))
        for k in range(swath.n_pings):
            stamp = dt.datetime.fromtimestamp(swath.time_s[k], tz=dt.timezone.utc)
            ping = XTFPingHeader()
            ping.HeaderType = XTFHeaderType.sonar.value
            ping.NumChansToFollow = 2
            ping.NumBytesThisRecord = packet_bytes
            ping.Year, ping.Month, ping.Day = stamp.year, stamp.month, stamp.day
            ping.Hour, ping.Minute, ping.Second = stamp.hour, stamp.minute, stamp.second
            ping.HSeconds = stamp.microsecond // 10_000
            ping.JulianDay = stamp.timetuple().tm_yday
            ping.PingNumber = k
            ping.SoundVelocity = swath.sound_speed_mps[k] / 2.0
            ping.SensorXcoordinate = lon[k]
            ping.SensorYcoordinate = lat[k]
            ping.SensorDepth = swath.sensor_depth_m[k]
            altitude = swath.altitude_m[k]
            ping.SensorPrimaryAltitude = altitude if np.isfinite(altitude) else 0.0
            ping.SensorHeading = heading[k]
            ping.SensorPitch = swath.pitch_deg[k]
            ping.SensorRoll = swath.roll_deg[k]
            out.write(bytes(ping))
            for channel, samples in ((0, port[k]), (1, starboard[k])):
                chan = XTFPingChanHeader()
                chan.ChannelNumber = channel
                chan.SlantRange = swath.slant_range_m[k]
                chan.TimeDuration = swath.slant_range_m[k] / (swath.sound_speed_mps[k] / 2.0)
                chan.SecondsPerPing = 2 * swath.slant_range_m[k] / swath.sound_speed_mps[k]
                chan.Frequency = int(round(swath.frequency_hz / 1000.0))
                chan.NumSamples = n
                out.write(bytes(chan))
                out.write(samples.tobytes())
