"""The stage registry: a small typed facade over pluggy so core code never calls hooks directly.

Plugins are loaded one entry point at a time: a plugin that fails to import or to register is
recorded in :attr:`StageRegistry.broken` and reported, and only becomes an error when a pipeline
asks for a stage that could have come from it.
"""

from __future__ import annotations

import difflib
import importlib
import logging
from dataclasses import dataclass
from importlib.metadata import EntryPoint, entry_points

import pluggy

from sssbathy.errors import ConfigError, PluginError
from sssbathy.hookspecs import ENTRY_POINT_GROUP, PROJECT, StageSpecs
from sssbathy.stages.base import ROLE_PREFIX, Stage

log = logging.getLogger(__name__)

BUILTIN_MODULE = "sssbathy.builtin"


@dataclass(frozen=True)
class PluginInfo:
    """One loaded (or broken) plugin: its entry-point name, module, distribution and stages."""

    name: str
    module: str
    distribution: str
    version: str
    stages: tuple[str, ...] = ()
    error: str | None = None


class StageRegistry:
    """Name-keyed registry of stage classes, built from the ``sssbathy`` entry-point group."""

    def __init__(self) -> None:
        self._manager = pluggy.PluginManager(PROJECT)
        self._manager.add_hookspecs(StageSpecs)
        self._stages: dict[str, type[Stage]] = {}
        self._origin: dict[str, str] = {}
        self.plugins: list[PluginInfo] = []

    @property
    def broken(self) -> list[PluginInfo]:
        """Plugins that failed to load."""
        return [p for p in self.plugins if p.error]

    def load_entry_points(self) -> None:
        """Load every plugin of the ``sssbathy`` entry-point group, one at a time."""
        found = sorted(entry_points(group=ENTRY_POINT_GROUP), key=lambda ep: (ep.value != BUILTIN_MODULE, ep.name))
        if not any(ep.value == BUILTIN_MODULE for ep in found):
            # Running from a source tree without installed metadata: register the built-ins
            # through the same path an entry point would take.
            log.debug("no entry point for %s; registering built-in stages directly", BUILTIN_MODULE)
            self._load("builtin", BUILTIN_MODULE, "sssbathy", "")
        for ep in found:
            self._load_entry_point(ep)

    def _load_entry_point(self, ep: EntryPoint) -> None:
        dist = ep.dist.name if ep.dist is not None else "?"
        version = ep.dist.version if ep.dist is not None else ""
        self._load(ep.name, ep.value, dist, version)

    def _load(self, name: str, module_name: str, dist: str, version: str) -> None:
        module = None
        try:
            module = importlib.import_module(module_name.split(":")[0])
            self._manager.register(module, name=name)
            stages: list[type[Stage]] = []
            for impl in self._manager.hook.sssbathy_register_stages.get_hookimpls():
                if impl.plugin is module:
                    stages.extend(impl.function())
            names = tuple(self._add_stages(stages, f"{dist} ({name})"))
        except PluginError:
            raise
        except Exception as error:  # a third party's import error must not take the host down
            message = f"{type(error).__name__}: {error}"
            log.warning("plugin %r (%s) failed to load: %s", name, module_name, message)
            if module is not None and self._manager.is_registered(module):
                self._manager.unregister(module)
            self.plugins.append(PluginInfo(name, module_name, dist, version, error=message))
            return
        self.plugins.append(PluginInfo(name, module_name, dist, version, stages=names))

    def _add_stages(self, stages: list[type[Stage]], origin: str) -> list[str]:
        # Check every class before adding any, so a rejected plugin leaves no stage behind.
        for cls in stages:
            if not (isinstance(cls, type) and issubclass(cls, Stage)) or not cls.name:
                raise TypeError(f"{cls!r} is not a named sssbathy stage class")
            prefix = cls.name.split(".")[0]
            if ROLE_PREFIX.get(cls.role) != prefix:
                raise TypeError(
                    f"stage {cls.name!r} has role {cls.role!r}, which needs prefix {ROLE_PREFIX.get(cls.role)!r}"
                )
            if cls.name in self._stages:
                raise PluginError(
                    f"stage {cls.name!r} is registered twice: by {self._origin[cls.name]} and by {origin}"
                )
        for cls in stages:
            self._stages[cls.name] = cls
            self._origin[cls.name] = origin
        return [cls.name for cls in stages]

    def names(self, prefix: str | None = None) -> list[str]:
        """Registered stage names, sorted, optionally only those with ``prefix``."""
        return sorted(n for n in self._stages if prefix is None or n.startswith(prefix + "."))

    def origin(self, name: str) -> str:
        """Distribution and plugin that registered ``name``."""
        return self._origin[name]

    def get(self, name: str) -> type[Stage]:
        """The class registered as ``name``; ConfigError with suggestions if unknown."""
        try:
            return self._stages[name]
        except KeyError:
            raise ConfigError(self.unknown_message(name)) from None

    def unknown_message(self, name: str) -> str:
        """'unknown stage type' message with did-you-mean and broken-plugin hints."""
        message = f"unknown stage type {name!r}"
        close = difflib.get_close_matches(name, self._stages, n=1, cutoff=0.6)
        if close:
            message += f" (did you mean {close[0]!r}?)"
        if self.broken:
            failed = ", ".join(f"{p.distribution} ({p.name}): {p.error}" for p in self.broken)
            message += f"; plugins that failed to load and may provide it: {failed}"
        return message


_default: StageRegistry | None = None


def default_registry() -> StageRegistry:
    """The process-wide registry, loaded from entry points on first use."""
    global _default
    if _default is None:
        registry = StageRegistry()
        registry.load_entry_points()
        _default = registry
    return _default
