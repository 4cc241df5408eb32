"""``sssbathy simulate --out DIR``: write a simulated survey with known truth."""

from __future__ import annotations

from pathlib import Path

import click
import yaml

from sssbathy.errors import ConfigError
from sssbathy.sim.settings import PRESETS, SimSettings, resolve_settings
from sssbathy.sim.simulate import simulate_survey


def _parse_settings(pairs: tuple[str, ...]) -> dict:
    values = {}
    for pair in pairs:
        key, sep, raw = pair.partition("=")
        if not sep:
            raise ConfigError(f"--set {pair!r}: expected NAME=VALUE, e.g. --set range_m=75")
        values[key.strip()] = yaml.safe_load(raw)
    return values


@click.command("simulate")
@click.option("--out", "out_dir", default=None, type=click.Path(path_type=Path, file_okay=False), help="Folder to write the survey to.")
@click.option("--seed", default=0, show_default=True, help="Random seed: the same seed and settings give the same survey.")
@click.option("--preset", type=click.Choice(sorted(PRESETS)), default=None, help="Named set of settings to start from.")
@click.option("--randomize/--no-randomize", default=None, help="Draw sonar and seabed parameters per survey (domain randomisation).")
@click.option("--set", "pairs", multiple=True, metavar="NAME=VALUE", help="Any simulation setting (see --list-settings), repeatable.")
@click.option("--list-settings", is_flag=True, help="List every setting with its default and unit, and exit.")
def command(out_dir: Path | None, seed: int, preset: str | None, randomize: bool | None, pairs: tuple[str, ...], list_settings: bool) -> None:
    """Simulate a sidescan survey: XTF and npz lines, per-pixel truth, terrain GeoTIFF, manifest."""
    if list_settings:
        for name, info in SimSettings.model_fields.items():
            unit = (info.json_schema_extra or {}).get("unit", "-")  # type: ignore[union-attr]
            click.echo(f"{name:<22} {info.get_default()!r:<12} {unit:<8} {info.description}")
        return
    if out_dir is None:
        raise click.UsageError("Missing option '--out'.")
    overrides = _parse_settings(pairs)
    if randomize is not None:
        overrides["randomize"] = randomize
    settings, drawn = resolve_settings(preset, overrides, seed)
    survey = simulate_survey(settings, out_dir, seed, {"preset": preset, "randomized": drawn})
    click.echo(f"simulated {len(survey.lines_xtf)} line(s) in {survey.seconds:.1f} s -> {out_dir} ({survey.crs.to_string()})")
    if drawn:
        click.echo("randomised: " + ", ".join(f"{k}={v:.3g}" for k, v in drawn.items()))
