"""The sssbathy npz survey format: one line per file, lossless for every canonical swath field.

Arrays (all per-ping arrays have length ``pings``):

============================  ==============  ====================================================
key                           unit            meaning
============================  ==============  ====================================================
``format``                    -               the string ``"sssbathy-swath"``
``format_version``            -               integer, currently 1
``port``, ``starboard``       counts          ``(pings, samples)`` intensities, nadir first, stored dtype
``time_s``                    s               ping time, seconds since 1970-01-01 UTC
``x``, ``y``                  deg or m        sensor position in ``crs`` (lon/lat for geographic)
``crs``                       -               WKT2 of the navigation CRS
``heading_deg``               deg             heading clockwise from (true or grid) north
``pitch_deg``, ``roll_deg``   deg             pitch nose up positive, roll starboard down positive
``sensor_depth_m``            m               sensor depth below the water surface
``altitude_m``                m               altitude above the seabed, NaN where missing
``sound_speed_mps``           m/s             sound speed (real, not half)
``slant_range_m``             m               recorded slant range of the ping
``frequency_hz``              Hz              centre frequency, 0 if unknown
``source``                    -               file the line was first read from (provenance; a
                                              loaded swath's ``source`` is the npz file itself)
``extra__<name>``             as documented   reader-specific per-ping arrays
============================  ==============  ====================================================
"""

from __future__ import annotations

import logging
import zipfile
from pathlib import Path
from typing import Annotated, BinaryIO

import numpy as np
from pydantic import Field
from pyproj import CRS

from sssbathy.atomic import atomic_path
from sssbathy.digests import sha256_of_stream
from sssbathy.errors import DataFileError
from sssbathy.options import StageOptions, option
from sssbathy.swath import DEFAULT_MAX_LINE_GB, PER_PING_FIELDS, Swath, check_line_size, drop_unusable_pings

log = logging.getLogger(__name__)


class NpzReadOptions(StageOptions):
    """How an npz swath file is read (the ``readers.npz`` stage's options but ``paths``)."""

    max_line_gb: Annotated[float, Field(gt=0)] = option(
        DEFAULT_MAX_LINE_GB, description="refuse a file whose arrays would take more memory than this, before "
        "loading it (a compressed file can hold far more than its size)", unit="GB")

FORMAT_NAME = "sssbathy-swath"
FORMAT_VERSION = 1
EXTRA_PREFIX = "extra__"


def save_swath(swath: Swath, path: Path, compressed: bool = True) -> None:
    """Write ``swath`` to ``path`` (written to a temporary file, then renamed into place);
    ``compressed=False`` trades disk for speed (a run's own working copies)."""
    arrays: dict[str, np.ndarray] = {
        "format": np.array(FORMAT_NAME),
        "format_version": np.array(FORMAT_VERSION),
        "port": swath.port,
        "starboard": swath.starboard,
        "crs": np.array(swath.crs.to_wkt()),
        "frequency_hz": np.array(swath.frequency_hz),
        "source": np.array(str(swath.source)),
    }
    for name in PER_PING_FIELDS:
        arrays[name] = getattr(swath, name)
    for name, value in swath.extra.items():
        arrays[EXTRA_PREFIX + name] = value
    with atomic_path(path) as tmp, open(tmp, "wb") as handle:
        (np.savez_compressed if compressed else np.savez)(handle, **arrays)


def declared_bytes(path: Path | BinaryIO) -> int:
    """Bytes the arrays of an npz file (a path or an open file) declare in their headers, read
    without loading them (a compressed file can declare far more than its size). ValueError or
    BadZipFile if unreadable."""
    total = 0
    with zipfile.ZipFile(path) as archive:
        for member in archive.infolist():
            if not member.filename.endswith(".npy"):
                continue
            with archive.open(member) as stream:
                version = np.lib.format.read_magic(stream)
                if version == (1, 0):
                    shape, _, dtype = np.lib.format.read_array_header_1_0(stream)
                elif version == (2, 0):
                    shape, _, dtype = np.lib.format.read_array_header_2_0(stream)
                else:
                    raise ValueError(f"{member.filename}: .npy format version {version} is not one numpy writes for plain arrays")
                total += int(np.prod(shape, dtype=object)) * dtype.itemsize
    return total


def load_swath(path: Path, max_line_gb: float | None = None, checksum: bool = True) -> Swath:
    """Read a swath written by :func:`save_swath`; DataFileError naming the file if it is not one.

    ``max_line_gb`` refuses, before loading, a file whose arrays would take more memory than that.
    The file is opened once: its headers checked, checksummed (:attr:`Swath.source_sha256`; not
    with ``checksum`` False, for a file sssbathy wrote itself) and its arrays loaded through the
    same handle.
    """
    try:
        with open(path, "rb") as handle:
            declared = declared_bytes(handle) if max_line_gb is not None else 0
            check_line_size(path, declared, max_line_gb, "the arrays")
            handle.seek(0)
            digest = sha256_of_stream(handle) if checksum else ""
            handle.seek(0)
            with np.load(handle, allow_pickle=False) as data:
                arrays = {key: data[key] for key in data.files}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as error:
        raise DataFileError(f"{path}: not a readable npz file ({error})") from error
    if str(arrays.get("format", "")) != FORMAT_NAME:
        raise DataFileError(f"{path}: not an sssbathy swath file (no format key {FORMAT_NAME!r})")
    try:
        version = int(arrays["format_version"])
    except (KeyError, TypeError, ValueError, OverflowError):
        raise DataFileError(f"{path}: swath file without a readable format_version") from None
    if version > FORMAT_VERSION:
        raise DataFileError(f"{path}: swath format version {version} is newer than this sssbathy reads ({FORMAT_VERSION})")
    required = ("port", "starboard", "crs", *PER_PING_FIELDS)
    missing = [key for key in required if key not in arrays]
    if missing:
        raise DataFileError(f"{path}: swath file lacks {', '.join(missing)}")
    try:
        crs = CRS.from_wkt(str(arrays["crs"]))
    except Exception as error:  # pyproj's CRSError and others for garbage text
        raise DataFileError(f"{path}: swath file with an unreadable crs ({type(error).__name__})") from None
    try:
        swath = Swath(
            # The file actually read, so that every later message names what the user gave;
            # the stored ``source`` (what the line was converted from) is provenance only.
            source=Path(path),
            port=arrays["port"],
            starboard=arrays["starboard"],
            crs=crs,
            frequency_hz=float(arrays.get("frequency_hz", 0.0)),
            extra={k[len(EXTRA_PREFIX):]: v for k, v in arrays.items() if k.startswith(EXTRA_PREFIX)},
            source_sha256=digest,
            **{name: arrays[name] for name in PER_PING_FIELDS},
        )
    except (ValueError, TypeError) as error:
        raise DataFileError(f"{path}: inconsistent swath file: {error}") from error
    return drop_unusable_pings(swath, path)
