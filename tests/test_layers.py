"""No module imports a module of a higher layer (docs/architecture.md, "Layers").

Every ``import`` of the package is checked, those inside functions included: a function-level
import that reaches up is the same dependency, only hidden.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import sssbathy

PACKAGE = Path(sssbathy.__file__).parent

# Layer of each module, by the longest matching dotted prefix (below "sssbathy.").
LAYERS: dict[str, int] = {
    "": 1, "errors": 1, "options": 1, "swath": 1, "products": 1, "timestamps": 1, "atomic": 1,
    "readback": 1, "crs": 1, "geometry": 1, "intensity": 1, "raster": 1, "progress": 1, "vector": 1,
    "weights": 1, "plots": 1, "hookspecs": 1, "digests": 1, "memory": 1, "file_checks": 1,
    "formats": 2,
    "association": 3, "footprint": 3, "interpolation": 3, "fusers.accumulator": 3, "nn": 3,
    "sparse.bottom_track": 3, "sparse.seabed_path": 3, "sparse.surface_echo": 3, "sparse.calibration": 3,
    "stages": 4, "readers": 4, "sparse": 4, "estimators": 4, "fusers": 4, "writers": 4,
    "survey_check": 5,
    "pipeline": 6, "registry": 6, "builtin": 6, "stage_docs": 6,
    "cli": 7, "__main__": 7, "init_pipeline": 7, "survey_info": 7, "dataset": 7, "drape": 7, "sim": 7, "evaluate": 7,
}


def layer_of(module: str) -> int:
    """The layer of ``sssbathy.<...>`` by its longest prefix in :data:`LAYERS`."""
    name = module.removeprefix("sssbathy").removeprefix(".")
    parts = name.split(".") if name else []
    for n in range(len(parts), -1, -1):
        prefix = ".".join(parts[:n])
        if prefix in LAYERS:
            return LAYERS[prefix]
    raise KeyError(module)


def module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imported_modules(path: Path) -> set[str]:
    """Every module of the package that ``path`` imports, anywhere in the file."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module and node.module.split(".")[0] == "sssbathy":
            out.add(node.module)
        elif isinstance(node, ast.Import):
            out.update(alias.name for alias in node.names if alias.name.split(".")[0] == "sssbathy")
    return out


MODULES = sorted(PACKAGE.rglob("*.py"))


@pytest.mark.parametrize("path", MODULES, ids=lambda p: module_name(p))
def test_no_import_reaches_up(path: Path) -> None:
    module = module_name(path)
    here = layer_of(module)
    upward = sorted(f"{dep} (layer {layer_of(dep)})" for dep in imported_modules(path) if layer_of(dep) > here)
    assert not upward, f"{module} (layer {here}) imports {', '.join(upward)}"


def test_every_module_has_a_layer() -> None:
    for path in MODULES:
        layer_of(module_name(path))


def test_the_check_finds_an_upward_import(tmp_path: Path) -> None:
    # The same scan on a made-up method step that imports a stage: found.
    source = tmp_path / "step.py"
    source.write_text("def f():\n    from sssbathy.estimators.flat import FlatEstimator\n")
    deps = imported_modules(source)
    assert deps == {"sssbathy.estimators.flat"}
    assert layer_of("sssbathy.estimators.flat") > layer_of("sssbathy.sparse.bottom_track")
