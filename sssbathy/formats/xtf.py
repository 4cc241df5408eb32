"""Low-level XTF parsing with pyxtf's ctypes structures.

pyxtf's own ``xtf_read_gen`` unpickles a ``.pyxtf_idx`` file if one lies beside the data file,
which makes opening an untrusted recording code execution; it also reports truncation as a
bare ``RuntimeError``. This module walks the packets itself, using only pyxtf's structure
definitions, and checks every length against the bytes that are really there, so a damaged file
gives a :class:`~sssbathy.errors.DataFileError` naming the file and the byte offset.
"""

from __future__ import annotations

import ctypes
import datetime as dt
import hashlib
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pyxtf import XTFFileHeader, XTFPacketStart, XTFPingChanHeader, XTFPingHeader
from pyxtf.enumerations import XTFChannelType, XTFHeaderType

from sssbathy.errors import DataFileError
from sssbathy.swath import check_line_size

FILE_HEADER_BYTES = 1024
XTF_FILE_FORMAT = 0x7B
PACKET_MAGIC = 0xFACE
PORT = XTFChannelType.port.value
STARBOARD = XTFChannelType.stbd.value

_SAMPLE_DTYPES = {1: np.uint8, 2: np.uint16, 4: np.uint32}
_SAMPLE_FORMAT_DTYPES = {2: np.uint32, 3: np.uint16, 5: np.float32, 8: np.uint8}

PING_FIELDS = (
    "SensorXcoordinate",
    "SensorYcoordinate",
    "SensorHeading",
    "SensorPitch",
    "SensorRoll",
    "SensorDepth",
    "SensorPrimaryAltitude",
    "SoundVelocity",
    "Layback",
)


@dataclass
class XtfChannel:
    """One sonar channel's samples (as stored), and per-ping range settings."""

    index: int
    kind: int
    samples: list[np.ndarray] = field(default_factory=list)
    slant_range: list[float] = field(default_factory=list)
    time_delay: list[float] = field(default_factory=list)
    time_duration: list[float] = field(default_factory=list)
    frequency: list[float] = field(default_factory=list)


@dataclass
class XtfSonar:
    """The sonar pings of an XTF file, as parsed: header, per-ping fields, per-channel data."""

    path: Path
    header: XTFFileHeader
    time_s: np.ndarray
    fields: dict[str, np.ndarray]
    channels: dict[int, XtfChannel]
    packet_counts: Counter[str]
    sha256: str = ""
    """Hex sha256 of the file's bytes as they were parsed."""


def _channel_type_name(kind: int) -> str:
    try:
        return XTFChannelType(kind).name
    except ValueError:
        return f"type {kind}"


def _packet_type_name(kind: int) -> str:
    try:
        return XTFHeaderType(kind).name
    except ValueError:
        return f"type {kind}"


def _ping_time(ping: XTFPingHeader) -> float:
    """Seconds since the epoch (UTC) of a ping header; NaN if the date fields are invalid."""
    try:
        stamp = dt.datetime(
            ping.Year, ping.Month, ping.Day, ping.Hour, ping.Minute, ping.Second,
            ping.HSeconds * 10_000, tzinfo=dt.timezone.utc,
        )
    except ValueError:
        return float("nan")
    return stamp.timestamp()


def read_file_header(path: Path, data: bytes) -> XTFFileHeader:
    """Parse and check the 1024-byte XTF file header."""
    if len(data) < FILE_HEADER_BYTES:
        raise DataFileError(
            f"{path}: not an XTF file: {len(data)} bytes, shorter than the {FILE_HEADER_BYTES}-byte file header"
        )
    header = XTFFileHeader.from_buffer_copy(data[: ctypes.sizeof(XTFFileHeader)])
    if header.FileFormat != XTF_FILE_FORMAT:
        raise DataFileError(
            f"{path}: not an XTF file: format byte is {header.FileFormat}, expected {XTF_FILE_FORMAT}"
        )
    return header


def _first_packet_offset(path: Path, data: bytes, header: XTFFileHeader) -> int:
    # Files with more than 6 channels carry further 1024-byte blocks of channel info.
    for offset in (FILE_HEADER_BYTES, 2 * FILE_HEADER_BYTES, 3 * FILE_HEADER_BYTES):
        if len(data) == offset:
            return offset
        if len(data) >= offset + 2 and int.from_bytes(data[offset : offset + 2], "little") == PACKET_MAGIC:
            return offset
    raise DataFileError(f"{path}: corrupt XTF: no packet marker after the file header at byte offset {FILE_HEADER_BYTES}")


def read_sonar(path: Path, max_line_gb: float | None = None) -> XtfSonar:
    """Parse every sonar (sidescan) ping packet of an XTF file.

    The file is read into memory whole; ``max_line_gb`` refuses a larger file before it is read.

    Raises:
        DataFileError: file too short, not XTF, a packet without its 0xFACE marker, a packet or
            channel that runs past the end of the file or of its packet (all with byte offsets),
            a file over ``max_line_gb``.
    """
    try:
        size = path.stat().st_size
    except OSError as error:
        raise DataFileError(f"{path}: cannot read: {error.strerror or error}") from error
    check_line_size(path, size, max_line_gb, "the file")
    try:
        data = path.read_bytes()
    except OSError as error:
        raise DataFileError(f"{path}: cannot read: {error.strerror or error}") from error
    header = read_file_header(path, data)
    sonar_info = [
        info for info in header.ChanInfo if info.TypeOfChannel in (PORT, STARBOARD)
    ][: header.NumberOfSonarChannels]

    start_size = ctypes.sizeof(XTFPacketStart)
    ping_size = ctypes.sizeof(XTFPingHeader)
    chan_size = ctypes.sizeof(XTFPingChanHeader)
    counts: Counter[str] = Counter()
    times: list[float] = []
    values: dict[str, list[float]] = {name: [] for name in PING_FIELDS}
    channels: dict[int, XtfChannel] = {}

    offset = _first_packet_offset(path, data, header)
    end = len(data)
    while offset < end:
        if end - offset < start_size:
            raise DataFileError(f"{path}: truncated XTF: {end - offset} stray bytes at byte offset {offset}")
        start = XTFPacketStart.from_buffer_copy(data, offset)
        if start.MagicNumber != PACKET_MAGIC:
            raise DataFileError(f"{path}: corrupt XTF: no packet marker (0xFACE) at byte offset {offset}")
        size = int(start.NumBytesThisRecord)
        if size < start_size:
            raise DataFileError(f"{path}: corrupt XTF: packet at byte offset {offset} declares {size} bytes")
        if offset + size > end:
            raise DataFileError(
                f"{path}: truncated XTF: packet at byte offset {offset} declares {size} bytes, "
                f"only {end - offset} remain"
            )
        counts[_packet_type_name(start.HeaderType)] += 1
        if start.HeaderType == XTFHeaderType.sonar.value:
            if size < ping_size + start.NumChansToFollow * chan_size:
                raise DataFileError(f"{path}: corrupt XTF: sonar packet at byte offset {offset} too short for its headers")
            ping = XTFPingHeader.from_buffer_copy(data, offset)
            _read_channels(path, data, offset, size, ping, sonar_info, channels)
            times.append(_ping_time(ping))
            for name in PING_FIELDS:
                values[name].append(float(getattr(ping, name)))
        offset += size

    return XtfSonar(
        path=path,
        header=header,
        time_s=np.asarray(times, dtype=np.float64),
        fields={name: np.asarray(v, dtype=np.float64) for name, v in values.items()},
        channels=channels,
        packet_counts=counts,
        sha256=hashlib.sha256(data).hexdigest(),
    )


def _read_channels(
    path: Path,
    data: bytes,
    offset: int,
    size: int,
    ping: XTFPingHeader,
    sonar_info: list,
    channels: dict[int, XtfChannel],
) -> None:
    position = offset + ctypes.sizeof(XTFPingHeader)
    packet_end = offset + size
    for i in range(ping.NumChansToFollow):
        if position + ctypes.sizeof(XTFPingChanHeader) > packet_end:
            raise DataFileError(f"{path}: corrupt XTF: channel header {i} of the sonar packet at byte offset {offset} "
                                f"would start at byte offset {position}, past the packet end at {packet_end}")
        chan = XTFPingChanHeader.from_buffer_copy(data, position)
        position += ctypes.sizeof(XTFPingChanHeader)
        number = chan.ChannelNumber if chan.ChannelNumber < len(sonar_info) else i
        if number >= len(sonar_info):
            raise DataFileError(
                f"{path}: corrupt XTF: sonar packet at byte offset {offset} has channel {number}, "
                f"but the file header declares {len(sonar_info)} sonar channels"
            )
        info = sonar_info[number]
        n_samples = chan.NumSamples if chan.NumSamples > 0 else info.Reserved
        dtype = _SAMPLE_FORMAT_DTYPES.get(info.SampleFormat) or _SAMPLE_DTYPES.get(info.BytesPerSample)
        if dtype is None:
            raise DataFileError(f"{path}: channel {number} has an unsupported sample size of {info.BytesPerSample} bytes")
        n_bytes = n_samples * np.dtype(dtype).itemsize
        if position + n_bytes > packet_end:
            raise DataFileError(
                f"{path}: corrupt XTF: channel {number} of the sonar packet at byte offset {offset} "
                f"needs {n_bytes} bytes at byte offset {position}, past the packet end at {packet_end}"
            )
        record = channels.setdefault(number, XtfChannel(index=number, kind=int(info.TypeOfChannel)))
        record.samples.append(np.frombuffer(data, dtype=dtype, count=n_samples, offset=position).copy())
        record.slant_range.append(float(chan.SlantRange))
        record.time_delay.append(float(chan.TimeDelay))
        record.time_duration.append(float(chan.TimeDuration))
        record.frequency.append(float(chan.Frequency))
        position += n_bytes


def describe_channels(header: XTFFileHeader, counts: Counter[str]) -> str:
    """Human summary of what a file holds, for 'no sidescan channel' errors."""
    kinds = Counter(
        _channel_type_name(info.TypeOfChannel)
        for info in header.ChanInfo[: min(6, header.channel_count())]
    )
    chans = ", ".join(f"{n} {name}" for name, n in sorted(kinds.items())) or "none"
    packets = ", ".join(f"{n} {name}" for name, n in counts.most_common()) or "none"
    return f"channels in file header: {chans}; packets: {packets}"
