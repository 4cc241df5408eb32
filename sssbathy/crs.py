"""Resolving the pipeline's output CRS (an EPSG code, any pyproj string, or ``auto``)."""

from __future__ import annotations

import numpy as np
from pyproj import CRS, Transformer
from pyproj.aoi import AreaOfInterest
from pyproj.database import query_utm_crs_info

from sssbathy.errors import ConfigError, DataError

AUTO = "auto"


def parse_crs(value: str | int) -> CRS:
    """Parse a user-given CRS (``EPSG:32619``, ``32619`` or WKT/PROJ text); raise ConfigError if invalid."""
    try:
        crs = CRS.from_user_input(value)
    except Exception as error:  # pyproj raises CRSError, but also others for odd inputs
        raise ConfigError(f"not a valid CRS: {value!r} ({error})") from error
    return crs


INSTANTANEOUS_WATER_LEVEL = {"down": "EPSG:5831 (Instantaneous Water Level depth)",
                             "up": "EPSG:5829 (Instantaneous Water Level height)"}
"""The vertical CRSs that say what sssbathy's values are: relative to the water surface at survey time."""


def vertical_direction(crs: CRS | None) -> str | None:
    """``"up"`` or ``"down"`` for a compound CRS's vertical axis; None for a horizontal-only CRS."""
    if crs is None or not crs.is_compound:
        return None
    for sub in crs.sub_crs_list:
        if sub.is_vertical and sub.axis_info:
            return sub.axis_info[0].direction.lower()
    return None


def horizontal_crs(crs: CRS | None) -> CRS | None:
    """The horizontal part of a compound CRS (the CRS itself otherwise): what positions are computed in."""
    if crs is None or not crs.is_compound:
        return crs
    return next(sub for sub in crs.sub_crs_list if not sub.is_vertical)


def utm_crs_for(lon: float, lat: float) -> CRS:
    """WGS84 / UTM zone CRS (EPSG 326xx north, 327xx south) that contains ``lon``, ``lat``."""
    infos = query_utm_crs_info(
        datum_name="WGS 84",
        area_of_interest=AreaOfInterest(lon, lat, lon, lat),
    )
    if not infos:
        raise DataError(f"no UTM zone contains lon {lon:.5f}, lat {lat:.5f}")
    # The query can return neighbouring zones on a boundary; prefer the zone whose code
    # matches the standard zone formula so the choice is reproducible.
    zone = int((lon + 180.0) // 6.0) % 60 + 1
    code = (32600 if lat >= 0 else 32700) + zone
    for info in infos:
        if int(info.code) == code:
            return CRS.from_epsg(code)
    return CRS.from_epsg(int(infos[0].code))


def auto_crs(x: np.ndarray, y: np.ndarray, crs: CRS) -> CRS:
    """The UTM CRS for the centre of positions ``x``, ``y`` given in ``crs``."""
    if crs.is_projected and crs.utm_zone:
        return crs
    lon, lat = Transformer.from_crs(crs, crs.geodetic_crs, always_xy=True).transform(
        float(np.nanmedian(x)), float(np.nanmedian(y))
    )
    return utm_crs_for(lon, lat)
