"""The reader options every command that reads a survey file takes (``-r KEY=VALUE``, ``--nav-crs``)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import click
import yaml

from sssbathy.errors import ConfigError


def reader_options(command: Callable[..., Any]) -> Callable[..., Any]:
    """Add ``-r/--reader-option KEY=VALUE`` (repeatable) and ``--nav-crs`` to a command.

    The command receives ``reader_options``: a dict for :func:`sssbathy.formats.read_swath`, the
    same options a pipeline's ``reader.options`` take (``frequency``, ``layback``, ``port_order``, ...).
    """
    command = click.option("-r", "--reader-option", "raw_reader_options", multiple=True, metavar="KEY=VALUE",
                           help="A readers.xtf / readers.npz option, as in a pipeline, e.g. -r frequency=high "
                                "-r layback=recorded (repeatable).")(command)
    command = click.option("--nav-crs", default=None, help="CRS of projected XTF navigation (NavUnits 0); "
                                                             "the same as -r nav_crs=...")(command)
    return command


def parse_reader_options(raw: tuple[str, ...], nav_crs: str | None) -> dict[str, Any]:
    """``KEY=VALUE`` strings (values read as YAML) as a dict of reader options."""
    options: dict[str, Any] = {}
    for item in raw:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ConfigError(f"-r {item!r}: expected KEY=VALUE, e.g. -r frequency=high")
        options[key.strip()] = yaml.safe_load(value) if value.strip() else None
    if nav_crs is not None:
        options["nav_crs"] = nav_crs
    return options
