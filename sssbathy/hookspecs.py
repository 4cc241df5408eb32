"""The pluggy hook contracts sssbathy plugins implement.

A plugin is any module, reachable through an entry point in the ``sssbathy`` group, that
implements one or more of these hooks with ``@sssbathy.hookspecs.hookimpl``. The built-in stages
are provided through exactly the same hook and entry-point group.
"""

from __future__ import annotations

import pluggy

PROJECT = "sssbathy"
ENTRY_POINT_GROUP = "sssbathy"

hookspec = pluggy.HookspecMarker(PROJECT)
hookimpl = pluggy.HookimplMarker(PROJECT)


class StageSpecs:
    """Hook specifications for registering stages."""

    @hookspec
    def sssbathy_register_stages(self) -> list[type]:  # type: ignore[empty-body]
        """Return the stage classes this plugin provides.

        Each class derives from one of the role bases in :mod:`sssbathy.stages.base` and has a
        unique ``name`` such as ``writers.xyz``. Called once per plugin at start-up; all results
        are collected (not first-result). A name registered twice is an error naming both plugins.
        """
