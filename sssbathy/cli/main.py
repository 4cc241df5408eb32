"""The ``sssbathy`` command group: logging, error reporting and the subcommands."""

from __future__ import annotations

import logging
import sys
from typing import Any

import click

from sssbathy import __version__, progress
from sssbathy.errors import SssbathyError


class SssbathyGroup(click.Group):
    """Click group that turns expected errors into one line on stderr and their exit code."""

    def invoke(self, ctx: click.Context) -> Any:
        try:
            return super().invoke(ctx)
        except SssbathyError as error:
            if ctx.obj and ctx.obj.get("traceback"):
                raise
            lines = str(error).splitlines() or [type(error).__name__]
            for line in lines:
                click.echo(f"Error: {line}" if line is lines[0] else f"  {line}", err=True)
            ctx.exit(error.exit_code)


@click.group(cls=SssbathyGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="sssbathy")
@click.option("-v", "--verbose", count=True, help="More log output (-v info, -vv debug).")
@click.option("-q", "--quiet", is_flag=True, help="Only errors; no progress bars.")
@click.option("--traceback", is_flag=True, help="Show the full traceback of expected errors too.")
@click.pass_context
def cli(ctx: click.Context, verbose: int, quiet: bool, traceback: bool) -> None:
    """Bathymetry from sidescan sonar: run, validate and inspect sssbathy pipelines."""
    ctx.ensure_object(dict)
    ctx.obj["traceback"] = traceback
    level = logging.ERROR if quiet else (logging.WARNING, logging.INFO, logging.DEBUG)[min(verbose, 2)]
    logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s", stream=sys.stderr, force=True)
    logging.captureWarnings(True)
    progress.enabled = not quiet


def _register() -> None:
    from sssbathy.cli import calibrate, convert, dataset, drape, evaluate, info, plugins, run, simulate, stages, train, validate

    for module in (run, validate, stages, plugins, info, convert, calibrate, simulate, drape, dataset, train, evaluate):
        cli.add_command(module.command)


_register()

main = cli
