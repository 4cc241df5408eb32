"""``sssbathy stages [TYPE]``: list registered stages, or one stage's options table."""

from __future__ import annotations

import click

from sssbathy.options import field_unit
from sssbathy.registry import default_registry


@click.command("stages")
@click.argument("stage_type", required=False, metavar="[TYPE]")
def command(stage_type: str | None) -> None:
    """List all stages, or show the options of stage TYPE (e.g. estimators.flat)."""
    registry = default_registry()
    if stage_type is None:
        for name in registry.names():
            click.echo(f"{name:<22} {registry.get(name).summary()}")
        return
    cls = registry.get(stage_type)
    click.echo(f"{cls.name}  ({registry.origin(cls.name)})\n")
    click.echo(cls.description() + "\n")
    fields = cls.Options.model_fields
    if not fields:
        click.echo("(no options)")
        return
    rows = []
    for name, info in fields.items():
        default = "required" if info.is_required() else repr(info.get_default())
        type_name = getattr(info.annotation, "__name__", None) or str(info.annotation).replace("typing.", "")
        rows.append((name, type_name, default, field_unit(info), info.description or ""))
    widths = [max(len(r[i]) for r in rows + [("option", "type", "default", "unit", "")]) for i in range(4)]
    header = ("option", "type", "default", "unit", "description")
    for row in [header, *rows]:
        click.echo("  ".join(str(c).ljust(w) for c, w in zip(row[:4], widths)) + "  " + row[4])
