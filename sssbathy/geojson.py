"""Small helpers shared by the GeoJSON writers: timestamps and the CRS member QGIS reads."""

from __future__ import annotations

import datetime as dt
from typing import Any

from pyproj import CRS


def iso_utc(seconds: float) -> str:
    """ISO 8601 UTC time, millisecond precision, of seconds since the epoch."""
    return dt.datetime.fromtimestamp(seconds, tz=dt.timezone.utc).isoformat(timespec="milliseconds")


def feature_collection(name: str, crs: CRS | None, features: list[dict[str, Any]]) -> dict[str, Any]:
    """A FeatureCollection declaring ``crs`` in the (GeoJSON 2008) ``crs`` member that GDAL and QGIS read.

    The coordinates are projected, which RFC 7946 GeoJSON (WGS84 only) cannot say otherwise.
    """
    collection: dict[str, Any] = {"type": "FeatureCollection", "name": name}
    epsg = crs.to_epsg() if crs is not None else None
    if epsg:
        collection["crs"] = {"type": "name", "properties": {"name": f"urn:ogc:def:crs:EPSG::{epsg}"}}
    collection["features"] = features
    return collection
