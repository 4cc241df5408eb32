"""``sssbathy plugins``: installed plugins, their stages, and any that failed to load."""

from __future__ import annotations

import click

from sssbathy.registry import default_registry


@click.command("plugins")
def command() -> None:
    """List plugins of the 'sssbathy' entry-point group and the stages each registers."""
    registry = default_registry()
    for plugin in registry.plugins:
        origin = f"{plugin.distribution} {plugin.version}".strip()
        if plugin.error:
            click.echo(f"{plugin.name:<12} {origin:<24} BROKEN: {plugin.error}")
        else:
            click.echo(f"{plugin.name:<12} {origin:<24} {', '.join(plugin.stages)}")
