"""Vector layers through pyogrio (GDAL): a GeoPackage holding several layers, or RFC 7946 GeoJSON.

A GeoPackage (``.gpkg``, the default vector format) keeps the output CRS and one layer per kind
of feature, each of one geometry type, as QGIS expects. GeoJSON (``.geojson``) is written as RFC
7946 asks: WGS 84 longitude / latitude (GDAL reprojects), one geometry type per file, so the
first layer goes to the file named and each further layer to a sibling ``<stem>.<layer>.geojson``.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import shapely
from pyproj import CRS
from shapely.geometry.base import BaseGeometry

from sssbathy.atomic import atomic_path

VECTOR_SUFFIXES = (".gpkg", ".geojson")
DRIVERS = {".gpkg": "GPKG", ".geojson": "GeoJSON"}


@dataclass
class Layer:
    """One layer: its name, geometry type (``MultiPolygon``, ``LineString``, ``Point``), features and attributes."""

    name: str
    geometry_type: str
    geometries: list[BaseGeometry] = field(default_factory=list)
    properties: dict[str, list[Any]] = field(default_factory=dict)

    def add(self, geometry: BaseGeometry, **values: Any) -> None:
        """Append one feature (every feature of a layer gives the same attribute names)."""
        self.geometries.append(geometry)
        for key, value in values.items():
            self.properties.setdefault(key, []).append(value)


def layer_paths(path: Path, names: list[str]) -> list[Path]:
    """The files that :func:`write_layers` writes for layers ``names`` at ``path``."""
    if path.suffix.lower() == ".gpkg":
        return [path]
    return [path] + [path.with_name(f"{path.stem}.{name}{path.suffix}") for name in names[1:]]


def write_layers(path: Path, layers: list[Layer], crs: CRS | None) -> list[Path]:
    """Write ``layers`` (coordinates in ``crs``) to ``path`` atomically; the files written.

    Every file is written to a temporary name and renamed only when all are complete.
    """
    driver = DRIVERS[path.suffix.lower()]
    targets = layer_paths(path, [layer.name for layer in layers])
    if driver == "GPKG":
        with atomic_path(path) as tmp:
            tmp.unlink()  # GDAL creates the GeoPackage itself
            for i, layer in enumerate(layers):
                # GeoPackage 1.2: what GDAL 3.6 / QGIS 3.22 read without a warning (GDAL 3.10+ writes 1.4).
                _write(tmp, layer, driver, crs, append=i > 0, dataset_options=None if i else {"VERSION": "1.2"})
        return targets
    with contextlib.ExitStack() as stack:  # every file renamed only when all are written
        temporaries = [stack.enter_context(atomic_path(target)) for target in targets]
        for tmp, layer in zip(temporaries, layers):
            tmp.unlink()
            _write(tmp, layer, driver, crs, append=False, layer_options={"RFC7946": "YES"})
    return targets


def _write(path: Path, layer: Layer, driver: str, crs: CRS | None, append: bool,
           layer_options: dict[str, str] | None = None, dataset_options: dict[str, str] | None = None) -> None:
    from pyogrio.raw import write  # noqa: PLC0415 (GDAL's vector side: only the vector writers need it)

    geometry = np.array(shapely.to_wkb(layer.geometries), dtype=object) if layer.geometries else np.array([], dtype=object)
    names = list(layer.properties)
    columns = [np.asarray(layer.properties[name], dtype=object if isinstance(layer.properties[name][0], str) else None)
               for name in names] if layer.geometries else [np.array([]) for _ in names]
    write(str(path), geometry, columns, names, layer=layer.name, driver=driver, geometry_type=layer.geometry_type,
          crs=crs.to_wkt() if crs is not None else None, append=append, layer_options=layer_options,
          dataset_options=dataset_options)
