"""The ``sssbathy`` command group: logging, error reporting and the subcommands."""

from __future__ import annotations

import importlib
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


# Subcommand -> (module, one-line help). Commands are imported only when run (or asked for their
# own --help), so that `sssbathy --help` and `--version` do not import torch, scipy or matplotlib;
# tests/cli/test_cli.py checks these lines against each command's docstring.
COMMANDS: dict[str, tuple[str, str]] = {
    "run": ("sssbathy.cli.run", "Run PIPELINE (a YAML file) and write its outputs."),
    "init": ("sssbathy.cli.init", "Write a pipeline for PATHS (survey files, folders or glob patterns), from what the files record."),
    "validate": ("sssbathy.cli.validate",
                 "Check PIPELINE: stage types, options, files and CRS; exit 2 listing all problems."),
    "stages": ("sssbathy.cli.stages", "List all stages, or show the options of stage TYPE (e.g. estimators.flat)."),
    "plugins": ("sssbathy.cli.plugins",
                "List plugins of the 'sssbathy' entry-point group and the stages each registers."),
    "info": ("sssbathy.cli.info",
             "Summarise FILE (.xtf or .npz): pings, channels, samples, range, time span, navigation extent."),
    "convert": ("sssbathy.cli.convert",
                "Convert SOURCE (.xtf) to TARGET (.npz), losslessly for every canonical field."),
    "calibrate-nadir": ("sssbathy.cli.calibrate",
                        "Estimate sparse.nadir's beam_edge_depression_deg on FILES (.xtf or .npz with a recorded altitude)."),
    "simulate": ("sssbathy.cli.simulate",
                 "Simulate a sidescan survey: XTF and npz lines, per-pixel truth, terrain GeoTIFF, manifest."),
    "drape": ("sssbathy.cli.drape",
              "Drape LINES (.xtf/.npz) on a terrain: per pixel depth, position and a validity code (npz per line)."),
    "dataset": ("sssbathy.cli.dataset",
                "Drape lines on a terrain and cut training windows (see docs/simulator.md, \"Training set\")."),
    "train": ("sssbathy.cli.train",
              "Train on DATASETS (folders from `sssbathy dataset`, used together), keeping the best validation NLL per member."),
    "evaluate": ("sssbathy.cli.evaluate",
                 "Compare DEPTH with --truth: MAE, RMSE, percentiles, bias, coverage, error vs uncertainty."),
}


class LazyCommands(SssbathyGroup):
    """The subcommands of :data:`COMMANDS`, each imported when it is used."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        return list(COMMANDS)

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        if cmd_name not in COMMANDS:
            return None
        return importlib.import_module(COMMANDS[cmd_name][0]).command

    def format_commands(self, ctx: click.Context, formatter: click.HelpFormatter) -> None:
        with formatter.section("Commands"):
            formatter.write_dl([(name, help_line) for name, (_, help_line) in COMMANDS.items()])


cli.__class__ = LazyCommands

main = cli
