"""Reading a pipeline YAML file while remembering the line of every key, and ``--set`` overrides."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import yaml

from sssbathy.errors import ConfigError
from sssbathy.file_checks import NOT_FOUND, input_file_problem, shown

Location = tuple[str | int, ...]


# Files a user may pass where a pipeline is expected, and what they are.
DATA_SUFFIXES = {
    ".xtf": "an XTF survey line", ".npz": "an npz survey line", ".tif": "a raster", ".tiff": "a raster",
    ".ply": "a point cloud", ".pcd": "a point cloud", ".geojson": "a GeoJSON layer", ".csv": "a table",
    ".png": "an image", ".pt": "a network checkpoint",
}


def _not_a_pipeline(path: Path, kind: str) -> str:
    what = "a binary file" if kind == "binary" else kind
    hint = (f"`sssbathy info {path}` describes it; a pipeline names it under reader.options.paths"
            if kind in ("an XTF survey line", "an npz survey line", "binary") else "it is not a pipeline")
    return (f"{path}: {what}, not a pipeline (YAML); {hint} (see examples/quickstart.yaml, or "
            "`sssbathy run -` to read a pipeline from standard input)")


class PipelineSource:
    """The parsed pipeline data plus a map from key paths to the line they were written on."""

    def __init__(self, path: Path, data: Any, lines: dict[Location, int]) -> None:
        self.path = path
        self.data = data
        self.lines = lines
        self.overridden: set[Location] = set()
        # Stage location -> the type the file gave it, for stages whose type ``--set`` changed.
        self.replaced_types: dict[Location, str] = {}

    @classmethod
    def from_file(cls, path: Path) -> PipelineSource:
        """Parse ``path`` (``-``: standard input); ConfigError with the line of any YAML syntax error,
        and one that says what to do when ``path`` is a survey or output file instead of a pipeline."""
        if str(path) == "-":
            return cls.from_text(sys.stdin.read(), path)
        kind = DATA_SUFFIXES.get(path.suffix.lower())
        problem = input_file_problem(path)
        if problem is not None and problem != NOT_FOUND:
            # A FIFO or /dev/zero would be read for ever; a name too long would raise from stat.
            raise ConfigError(f"{shown(path)}: cannot read pipeline: {problem}")
        if kind is not None and problem is None:
            raise ConfigError(_not_a_pipeline(path, kind))
        try:
            raw = path.read_bytes()
        except OSError as error:
            raise ConfigError(f"{path}: cannot read pipeline: {error.strerror or error}") from error
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError:
            raise ConfigError(_not_a_pipeline(path, "binary")) from None
        if "\x00" in text:
            raise ConfigError(_not_a_pipeline(path, "binary"))
        return cls.from_text(text, path)

    @classmethod
    def from_text(cls, text: str, path: Path) -> PipelineSource:
        """Parse pipeline text that came from ``path``."""
        try:
            # Anchors and aliases are refused: a pipeline has no use for them, and they are how a
            # small file becomes an exponential one ("billion laughs") or a structure that refers
            # to itself.
            for event in yaml.parse(text, Loader=yaml.SafeLoader):
                if isinstance(event, yaml.AliasEvent):
                    raise ConfigError(f"{path}:{event.start_mark.line + 1}: YAML aliases (*{event.anchor}) are not "
                                      "supported in a pipeline; write the value out")
            node = yaml.compose(text, Loader=yaml.SafeLoader)
            data = yaml.safe_load(text)
        except RecursionError:
            raise ConfigError(f"{path}: the YAML is nested too deeply to be a pipeline") from None
        except yaml.YAMLError as error:
            mark = getattr(error, "problem_mark", None)
            # A problem found at the end of the file is marked on the line after its last newline.
            where = f"{path}:{min(mark.line + 1, max(1, len(text.splitlines())))}" if mark is not None else str(path)
            problem = getattr(error, "problem", None) or str(error)
            raise ConfigError(f"{where}: invalid YAML: {problem}") from error
        lines: dict[Location, int] = {}
        if node is not None:
            _index(node, (), lines)
        return cls(path, data if data is not None else {}, lines)

    def line_of(self, location: Location) -> str:
        """``FILE:LINE`` for the nearest enclosing key of ``location`` (or ``--set``)."""
        for n in range(len(location), -1, -1):
            prefix = location[:n]
            if prefix in self.overridden:
                return "--set"
            if prefix in self.lines:
                return f"{self.path}:{self.lines[prefix]}"
        return str(self.path)

    def apply_override(self, assignment: str) -> None:
        """Apply ``a.b.c=value`` (value parsed as YAML; list items by index: ``writers.0.type=...``)."""
        key, sep, raw = assignment.partition("=")
        if not sep or not key.strip():
            raise ConfigError(f"--set {assignment!r}: expected KEY=VALUE, e.g. estimator.options.slope_prior_deg=3")
        try:
            value = yaml.safe_load(raw) if raw.strip() else None
        except yaml.YAMLError as error:
            raise ConfigError(f"--set {assignment!r}: value is not valid YAML ({error})") from error
        parts: list[str | int] = [int(p) if p.isdigit() else p for p in key.strip().split(".")]
        if not isinstance(self.data, dict):
            self.data = {}
        target: Any = self.data
        for i, part in enumerate(parts[:-1]):
            nxt = parts[i + 1]
            if isinstance(target, list):
                if not isinstance(part, int) or part > len(target):
                    raise ConfigError(f"--set {assignment!r}: no list item {part} at {'.'.join(map(str, parts[:i]))}")
                if part == len(target):  # one past the end appends, e.g. a new writer
                    target.append({})
                if not isinstance(target[part], (dict, list)):
                    target[part] = [] if isinstance(nxt, int) else {}
                target = target[part]
            else:
                if not isinstance(target.get(part), (dict, list)):
                    target[part] = [] if isinstance(nxt, int) else {}
                target = target[part]
        last = parts[-1]
        if isinstance(target, list):
            if not isinstance(last, int) or last > len(target):
                raise ConfigError(f"--set {assignment!r}: no list item {last}")
            if last == len(target):
                target.append(value)
            else:
                target[last] = value
        else:
            if last == "type" and isinstance(target.get("type"), str) and target["type"] != value:
                self.replaced_types.setdefault(tuple(parts[:-1]), target["type"])
            target[last] = value
        self.overridden.add(tuple(parts))


def _index(node: yaml.Node, location: Location, lines: dict[Location, int]) -> None:
    if isinstance(node, yaml.MappingNode):
        for key_node, value_node in node.value:
            key = key_node.value
            child = (*location, key)
            lines[child] = key_node.start_mark.line + 1
            _index(value_node, child, lines)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            child = (*location, i)
            lines[child] = item.start_mark.line + 1
            _index(item, child, lines)
