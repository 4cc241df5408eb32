"""``sssbathy stages [TYPE]``: list registered stages, or one stage's options table."""

from __future__ import annotations

import click

from sssbathy.registry import StageRegistry, default_registry
from sssbathy.stage_docs import option_rows, plain_text, stages_markdown


@click.command("stages")
@click.argument("stage_type", required=False, metavar="[TYPE]")
@click.option("--markdown", is_flag=True, help="Print the reference of all stages as Markdown (docs/stages.md).")
def command(stage_type: str | None, markdown: bool) -> None:
    """List all stages, or show the options of stage TYPE (e.g. estimators.flat)."""
    registry: StageRegistry = default_registry()
    if markdown:
        click.echo(stages_markdown(registry), nl=False)
        return
    if stage_type is None:
        for name in registry.names():
            click.echo(f"{name:<22} {registry.get(name).summary()}")
        return
    cls = registry.get(stage_type)
    click.echo(f"{cls.name}  ({registry.origin(cls.name)})\n")
    click.echo(plain_text(cls.description()) + "\n")
    rows = option_rows(cls)
    if not rows:
        click.echo("(no options)")
        return
    header = ("option", "type", "default", "unit", "description")
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(4)]
    for row in [header, *rows]:
        click.echo("  ".join(c.ljust(w) for c, w in zip(row[:4], widths)) + "  " + row[4])
