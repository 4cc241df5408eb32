"""Plugin discovery: built-ins via the entry point, a real third-party plugin installed with pip, broken plugins."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from sssbathy.errors import ConfigError, PluginError
from sssbathy.registry import StageRegistry

ROOT = Path(__file__).resolve().parents[1]
PLUGIN = ROOT / "plugins" / "sssbathy-xyz"


def _run(args: list[str], pythonpath: Path, cwd: Path) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, PYTHONPATH=str(pythonpath))
    return subprocess.run([sys.executable, "-m", "sssbathy", *args], capture_output=True, text=True, env=env, cwd=cwd)


def test_builtins_come_through_the_entry_point() -> None:
    registry = StageRegistry()
    registry.load_entry_points()
    builtin = [p for p in registry.plugins if p.name == "builtin"]
    assert builtin and builtin[0].distribution == "sssbathy" and not builtin[0].error
    assert "estimators.flat" in builtin[0].stages
    assert registry.names("readers") == ["readers.npz", "readers.xtf"]


@pytest.fixture(scope="module")
def installed_plugin(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """pip-install plugins/sssbathy-xyz into a private folder, as a user would into their environment."""
    target = tmp_path_factory.mktemp("site")
    build = tmp_path_factory.mktemp("build")
    subprocess.run(
        [sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--no-build-isolation",
         "--no-index", "--target", str(target), str(PLUGIN)],
        check=True, capture_output=True, cwd=build,
    )
    return target


def test_installed_plugin_is_discovered(installed_plugin: Path, tmp_path: Path) -> None:
    result = _run(["plugins"], installed_plugin, tmp_path)
    assert result.returncode == 0, result.stderr
    assert "xyz" in result.stdout and "sssbathy-xyz 0.1.0" in result.stdout and "writers.xyz" in result.stdout
    result = _run(["stages", "writers.xyz"], installed_plugin, tmp_path)
    assert result.returncode == 0 and "decimals" in result.stdout


def test_installed_plugin_runs_in_a_pipeline(installed_plugin: Path, tmp_path: Path) -> None:
    from sssbathy.formats.npz import save_swath
    from tests.helpers import flat_swath

    save_swath(flat_swath(), tmp_path / "line.npz")
    (tmp_path / "p.yaml").write_text(textwrap.dedent("""\
        version: 1
        crs: EPSG:32633
        reader: {type: readers.npz, options: {paths: [line.npz]}}
        grid: {resolution_m: 2.0}
        writers: [{type: writers.xyz, options: {path: out/depth.xyz, decimals: 3}}]
        """))
    result = _run(["-q", "run", "p.yaml"], installed_plugin, tmp_path)
    assert result.returncode == 0, result.stderr
    rows = [line.split() for line in (tmp_path / "out" / "depth.xyz").read_text().splitlines()]
    assert rows and all(r[2] == "15.000" for r in rows)


def _fake_dist(site: Path, name: str, module: str, code: str | None) -> None:
    info = site / f"{name}-1.0.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: 1.0\n")
    (info / "entry_points.txt").write_text(f"[sssbathy]\n{name} = {module}\n")
    if code is not None:
        (site / f"{module}.py").write_text(code)


def test_broken_plugin_is_reported_not_fatal(tmp_path: Path) -> None:
    site = tmp_path / "site"
    _fake_dist(site, "brokenplugin", "brokenplugin_mod", "raise ImportError('needs libfoo')\n")
    result = _run(["plugins"], site, tmp_path)
    assert result.returncode == 0
    assert "BROKEN: ImportError: needs libfoo" in result.stdout
    assert "builtin" in result.stdout
    result = _run(["stages"], site, tmp_path)
    assert result.returncode == 0 and "estimators.flat" in result.stdout


def test_broken_plugin_named_when_its_stage_is_asked_for(tmp_path: Path) -> None:
    site = tmp_path / "site"
    _fake_dist(site, "brokenplugin", "brokenplugin_mod", "raise ImportError('needs libfoo')\n")
    (tmp_path / "p.yaml").write_text(
        "version: 1\nreader: {type: readers.npz, options: {paths: [x.npz]}}\n"
        "writers: [{type: writers.fancy, options: {path: a}}]\n"
    )
    (tmp_path / "x.npz").write_bytes(b"")
    result = _run(["validate", "p.yaml"], site, tmp_path)
    assert result.returncode == 2
    assert "unknown stage type 'writers.fancy'" in result.stderr
    assert "brokenplugin (brokenplugin): ImportError: needs libfoo" in result.stderr


def test_duplicate_stage_name_is_an_error(tmp_path: Path) -> None:
    site = tmp_path / "site"
    code = textwrap.dedent("""\
        from sssbathy.hookspecs import hookimpl
        from sssbathy.estimators.flat import FlatEstimator

        class Copy(FlatEstimator):
            '''Same name as a built-in.'''

        @hookimpl
        def sssbathy_register_stages():
            return [Copy]
        """)
    _fake_dist(site, "dupplugin", "dupplugin_mod", code)
    result = _run(["stages"], site, tmp_path)
    assert result.returncode == 2
    assert "stage 'estimators.flat' is registered twice: by sssbathy (builtin) and by dupplugin (dupplugin)" in result.stderr


def test_unknown_stage_suggestion() -> None:
    registry = StageRegistry()
    registry.load_entry_points()
    with pytest.raises(ConfigError, match=r"unknown stage type 'fusers.weigted' \(did you mean 'fusers.weighted'\?\)"):
        registry.get("fusers.weigted")
    assert issubclass(PluginError, Exception)
