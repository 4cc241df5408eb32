"""Timestamps as the vector writers store them (ISO 8601, UTC)."""

from __future__ import annotations

import datetime as dt


def iso_utc(seconds: float) -> str:
    """ISO 8601 UTC time, millisecond precision, of seconds since the epoch."""
    return dt.datetime.fromtimestamp(seconds, tz=dt.timezone.utc).isoformat(timespec="milliseconds")
