"""Writing sidescan lines as XTF (sonar packets with port and starboard channels), using pyxtf's structures.

The files follow the conventions :mod:`sssbathy.formats.xtf` reads: lon/lat navigation
(NavUnits 3), SoundVelocity as half the sound speed, the port channel far range first, uint16
samples.
"""

from __future__ import annotations

import ctypes
import datetime as dt
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from pyproj import Transformer
from pyxtf import XTFFileHeader, XTFPingChanHeader, XTFPingHeader
from pyxtf.enumerations import XTFChannelType, XTFHeaderType

from sssbathy.atomic import atomic_path
from sssbathy.swath import Swath


def write_xtf(swath: Swath, path: Path, sonar_name: str = "sssbathy-sim",
              more_pairs: Sequence[tuple[np.ndarray, np.ndarray, float]] = (), time_delay_s: float = 0.0) -> None:
    """Write ``swath`` (uint16 samples) as an XTF file at ``path`` (atomically).

    ``time_delay_s``: record every ping as starting this long after the transmit (XTF TimeDelay):
    the swath's samples then span from the range of that delay to its slant range.

    ``more_pairs``: further (port, starboard, frequency_hz) channel pairs of a multi-frequency
    sidescan, nadir-first images of the swath's shape, written after its own pair as channels 2
    and 3, 4 and 5, ...
    """
    pairs = [(swath.port, swath.starboard, swath.frequency_hz), *more_pairs]
    if len(pairs) > 3:
        raise ValueError("write_xtf writes at most three channel pairs (the six channel slots of the file header)")
    for port_image, starboard_image, _ in pairs:
        if port_image.shape != swath.port.shape or starboard_image.shape != swath.port.shape:
            raise ValueError("every channel pair must have the swath's (pings, samples) shape")
    header = XTFFileHeader()
    header.SonarName = sonar_name.encode()[:15]
    header.NavUnits = 3
    header.NumberOfSonarChannels = 2 * len(pairs)
    for i in range(2 * len(pairs)):
        info = header.ChanInfo[i]
        info.TypeOfChannel = XTFChannelType.port.value if i % 2 == 0 else XTFChannelType.stbd.value
        info.SubChannelNumber = i
        info.BytesPerSample = 2
        info.SampleFormat = 3  # uint16
        info.Reserved = swath.n_samples
    lon, lat = Transformer.from_crs(swath.crs, 4326, always_xy=True).transform(swath.x, swath.y)
    heading = swath.to_crs("EPSG:4326").heading_deg  # XTF headings are true headings
    # Port is stored far range first (the XTF convention).
    channels = []
    for port_image, starboard_image, frequency_hz in pairs:
        channels.append((np.ascontiguousarray(port_image[:, ::-1].astype("<u2")), frequency_hz))
        channels.append((np.ascontiguousarray(starboard_image.astype("<u2")), frequency_hz))
    n = swath.n_samples
    packet_bytes = ctypes.sizeof(XTFPingHeader) + len(channels) * (ctypes.sizeof(XTFPingChanHeader) + 2 * n)
    with atomic_path(path) as tmp, open(tmp, "wb") as out:
        out.write(bytes(header))
        for k in range(swath.n_pings):
            stamp = dt.datetime.fromtimestamp(swath.time_s[k], tz=dt.timezone.utc)
            ping = XTFPingHeader()
            ping.HeaderType = XTFHeaderType.sonar.value
            ping.NumChansToFollow = len(channels)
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
            for channel, (image, frequency_hz) in enumerate(channels):
                samples = image[k]
                chan = XTFPingChanHeader()
                chan.ChannelNumber = channel
                chan.SlantRange = swath.slant_range_m[k]
                chan.TimeDelay = time_delay_s
                chan.TimeDuration = swath.slant_range_m[k] / (swath.sound_speed_mps[k] / 2.0) - time_delay_s
                chan.SecondsPerPing = 2 * swath.slant_range_m[k] / swath.sound_speed_mps[k]
                chan.Frequency = int(round(frequency_hz / 1000.0))
                chan.NumSamples = n
                out.write(bytes(chan))
                out.write(samples.tobytes())
