"""Mutations of valid inputs, as fuzzers make them: bytes of a file, arrays of an npz, values of a document.

Each mutation is a small frozen record (what to do, where, with which value) so that an input
that breaks the code can be kept as a recipe (``corpus.json``) and replayed against the shipped
example, instead of as a copy of a 2 MB file. ``random_mutations`` draws them for the long run
(``benchmarks/fuzz.py``); the hypothesis tests draw them from strategies over the same fields.
"""

from __future__ import annotations

import random
import struct
from dataclasses import dataclass

# Values that break code which trusts a field: zero, one off a boundary, the type's extremes,
# and for floats the non-finite ones and magnitudes that overflow whatever they are multiplied by.
SPECIAL_INTS = (0, 1, -1, 2, 255, 256, 0x7FFF, 0xFFFF, 0x7FFFFFFF, -0x80000000, 0xFFFFFFFF)
SPECIAL_FLOATS = (0.0, -0.0, 1e-300, -1.0, 1e30, -1e30, 1e300, float("inf"), float("-inf"), float("nan"), 179.9, 89.9)

BYTE_KINDS = ("flip", "byte", "int16", "int32", "float32", "float64", "truncate", "duplicate", "delete")


@dataclass(frozen=True)
class ByteMutation:
    """One change to a file's bytes.

    ``kind``: ``flip`` (bit ``value % 8`` of the byte at ``offset``), ``byte`` (set it to ``value % 256``),
    ``int16`` / ``int32`` (a special integer, ``SPECIAL_INTS[value]``, little-endian at ``offset``),
    ``float32`` / ``float64`` (``SPECIAL_FLOATS[value]``), ``truncate`` (cut the file at ``offset``),
    ``duplicate`` / ``delete`` (``value + 1`` bytes from ``offset`` repeated or removed).
    ``offset`` is a fraction of the file's length in [0, 1), so a recipe applies to any length.
    """

    kind: str
    offset: float
    value: int

    def apply(self, data: bytes) -> bytes:
        if not data:
            return data
        at = min(int(self.offset * len(data)), len(data) - 1)
        if self.kind == "flip":
            return data[:at] + bytes([data[at] ^ (1 << (self.value % 8))]) + data[at + 1 :]
        if self.kind == "byte":
            return data[:at] + bytes([self.value % 256]) + data[at + 1 :]
        if self.kind in ("int16", "int32", "float32", "float64"):
            packed = _packed(self.kind, self.value)
            return data[:at] + packed + data[at + len(packed) :]
        if self.kind == "truncate":
            return data[:at]
        width = self.value + 1
        if self.kind == "duplicate":
            return data[: at + width] + data[at : at + width] + data[at + width :]
        if self.kind == "delete":
            return data[:at] + data[at + width :]
        raise ValueError(f"unknown byte mutation {self.kind!r}")


def _packed(kind: str, value: int) -> bytes:
    if kind in ("int16", "int32"):
        number = SPECIAL_INTS[value % len(SPECIAL_INTS)]
        width = 2 if kind == "int16" else 4
        return (number % (1 << (8 * width))).to_bytes(width, "little")
    number = SPECIAL_FLOATS[value % len(SPECIAL_FLOATS)]
    if kind == "float32":
        import numpy as np

        with np.errstate(over="ignore"):
            return np.float32(number).tobytes()  # what a float32 field holds for a magnitude it cannot: inf
    return struct.pack("<d", number)


def apply_all(data: bytes, mutations: list[ByteMutation] | tuple[ByteMutation, ...]) -> bytes:
    """``data`` with each mutation applied in turn."""
    for mutation in mutations:
        data = mutation.apply(data)
    return data


def random_mutations(rng: random.Random, at_most: int = 4, in_region: tuple[float, float] = (0.0, 1.0)) -> list[ByteMutation]:
    """One to ``at_most`` byte mutations; offsets drawn in ``in_region`` (fractions of the file).

    Truncation and deletion are rarer than in-place changes: most of a fuzzer's value is in
    fields that still parse but hold nonsense.
    """
    kinds = ("flip", "byte", "int16", "int32", "float32", "float64") * 3 + ("truncate", "duplicate", "delete")
    lo, hi = in_region
    return [ByteMutation(rng.choice(kinds), rng.uniform(lo, hi), rng.randrange(4096)) for _ in range(rng.randint(1, at_most))]


MUTATION_TYPES: dict[str, type] = {}


def from_record(record: dict) -> object:
    """A mutation from its JSON record (its fields and ``type``, as ``benchmarks/fuzz.py --found`` writes them)."""
    fields = {k: v for k, v in record.items() if k != "type"}
    return MUTATION_TYPES[record["type"]](**fields)


# --- npz arrays ---------------------------------------------------------------------------------

ARRAY_KINDS = ("value", "slice", "dtype", "shape", "drop", "empty", "extra")
SPECIAL_ARRAY_VALUES = (float("nan"), float("inf"), float("-inf"), 1e300, -1e300, 0.0, -1.0, 1e9)


@dataclass(frozen=True)
class ArrayMutation:
    """One change to an npz's arrays: ``key`` names an array, or indexes the sorted keys (modulo).

    ``kind``: ``value`` (element ``where`` set to ``SPECIAL_ARRAY_VALUES[value]``), ``slice`` (the
    same for every element from ``where`` on), ``dtype`` (cast to int8 / str / bool / complex),
    ``shape`` (one element fewer, or flattened), ``drop`` (the array removed), ``empty`` (zero
    elements), ``extra`` (an unknown array added).
    """

    kind: str
    key: int | str
    where: float
    value: int

    def apply(self, arrays: dict) -> dict:
        import numpy as np

        out = dict(arrays)
        keys = sorted(out)
        name = self.key if isinstance(self.key, str) else keys[self.key % len(keys)]
        array = np.asarray(out[name])
        special = SPECIAL_ARRAY_VALUES[self.value % len(SPECIAL_ARRAY_VALUES)]
        if self.kind in ("value", "slice") and array.size and array.dtype.kind in "fiu":
            changed = array.astype(np.float64).ravel().copy()
            at = min(int(self.where * changed.size), changed.size - 1)
            if self.kind == "value":
                changed[at] = special
            else:
                changed[at:] = special
            out[name] = changed.reshape(array.shape)
        elif self.kind == "dtype":
            target = ("int8", "U3", "bool", "complex128")[self.value % 4]
            with np.errstate(all="ignore"):
                try:
                    out[name] = array.astype(target)
                except (ValueError, TypeError):  # text that is no number: the array stays as it was
                    pass
        elif self.kind == "shape" and array.size:
            out[name] = array.ravel()[:-1] if self.value % 2 else array.ravel()
        elif self.kind == "drop":
            del out[name]
        elif self.kind == "empty":
            out[name] = array.reshape(-1)[:0]
        elif self.kind == "extra":
            out[f"unknown_{self.value}"] = np.full(3, special)
        return out


def random_array_mutations(rng: random.Random, at_most: int = 3) -> list[ArrayMutation]:
    """One to ``at_most`` array mutations."""
    kinds = ("value", "value", "slice", "slice", "dtype", "shape", "drop", "empty", "extra")
    return [ArrayMutation(rng.choice(kinds), rng.randrange(64), rng.random(), rng.randrange(64))
            for _ in range(rng.randint(1, at_most))]


# --- documents (pipeline YAML, checkpoint metadata) ---------------------------------------------

NASTY_SCALARS = ("", "~", "-1", "0", "1e-300", "5e-324", "1e309", "-1e309", ".nan", ".inf", "-.inf", "[]", "{}",
                 "[1, 2]", "{a: 1}", "true", "null", "'\\x00'", "x" * 5000, "/proc/self/mem", "/dev/null",
                 "data/scotsman-iver2.xtf", "../../../../etc/passwd", "out", ".", "auto", "EPSG:0", "EPSG:4326",
                 "readers.xtf", "!!python/object:os.system", "&a [*a]", "*undefined", "2026-12-20", "0x10", "1_000")


@dataclass(frozen=True)
class TextMutation:
    """One change to a text document's lines: ``line`` and ``value`` are taken modulo what exists.

    ``kind``: ``scalar`` (the value after the ``column``-th ``: `` or ``, `` of the line replaced by
    ``NASTY_SCALARS[value]``), ``drop`` / ``repeat`` (the line), ``indent`` (two spaces more or
    less), ``bytes`` (``value``'s low byte inserted at the line's start: non-UTF-8 at 0x80-0xFF).
    """

    kind: str
    line: int
    column: int
    value: int

    def apply(self, text: str) -> str:
        lines = text.splitlines()
        if not lines:
            return text
        k = self.line % len(lines)
        line = lines[k]
        if self.kind == "scalar":
            cuts = [i + 2 for i in range(len(line) - 1) if line[i : i + 2] in (": ", ", ")]
            if cuts:
                start = cuts[self.column % len(cuts)]
                end = min([j for j in (line.find(",", start), line.find("}", start)) if j >= 0] or [len(line)])
                lines[k] = line[:start] + NASTY_SCALARS[self.value % len(NASTY_SCALARS)] + line[end:]
        elif self.kind == "drop":
            del lines[k]
        elif self.kind == "repeat":
            lines.insert(k, line)
        elif self.kind == "indent":
            lines[k] = ("  " + line) if self.value % 2 else line[2:]
        elif self.kind == "bytes":
            lines[k] = chr(0xDC00 + (self.value % 256)) + line if self.value % 256 >= 0x80 else chr(self.value % 128) + line
        return "\n".join(lines) + "\n"


def encode_text(text: str) -> bytes:
    """The document as a file's bytes; ``TextMutation`` marks raw bytes as surrogates, which become those bytes."""
    return text.encode("utf-8", errors="surrogateescape")


def random_text_mutations(rng: random.Random, at_most: int = 3) -> list[TextMutation]:
    """One to ``at_most`` text mutations, mostly of values."""
    kinds = ("scalar",) * 6 + ("drop", "repeat", "indent", "bytes")
    return [TextMutation(rng.choice(kinds), rng.randrange(64), rng.randrange(8), rng.randrange(256))
            for _ in range(rng.randint(1, at_most))]


# --- checkpoint metadata and state --------------------------------------------------------------

NASTY_JSON = (None, -1, 0, 1, 3, 1e12, -1e12, 1.5, "x", "", [], {}, True, [16], {"width": 16}, "16", float("nan"))
META_KINDS = ("value", "drop", "extra", "tensor")


@dataclass(frozen=True)
class MetaMutation:
    """One change to a checkpoint: ``key`` is a dotted metadata key, or indexes their sorted list (modulo).

    ``kind``: ``value`` (that key set to ``NASTY_JSON[value]``), ``drop`` (removed), ``extra`` (an
    unknown key added beside it), ``tensor`` (state-dict tensor ``key`` cut to half its first axis).
    """

    kind: str
    key: int | str
    value: int

    def apply(self, meta: dict, state: dict) -> tuple[object, dict]:
        import copy

        meta, state = copy.deepcopy(meta), dict(state)
        if self.kind == "tensor":
            names = sorted(state)
            name = self.key if isinstance(self.key, str) else names[self.key % len(names)]
            tensor = state[name]
            state[name] = tensor[: max(0, tensor.shape[0] // 2)] if tensor.dim() else tensor * float("nan")
            return meta, state
        paths = sorted(_dotted(meta))
        parts = (self.key if isinstance(self.key, str) else paths[self.key % len(paths)]).split(".")
        parent = meta
        for part in parts[:-1]:
            parent = parent[part]
        if self.kind == "value":
            parent[parts[-1]] = NASTY_JSON[self.value % len(NASTY_JSON)]
        elif self.kind == "drop":
            del parent[parts[-1]]
        elif self.kind == "extra":
            parent[f"unknown_{self.value}"] = NASTY_JSON[self.value % len(NASTY_JSON)]
        return meta, state


def _dotted(meta: dict, prefix: str = "") -> list[str]:
    out = []
    for key, value in meta.items():
        out.append(prefix + key)
        if isinstance(value, dict) and value:
            out.extend(_dotted(value, prefix + key + "."))
    return out


def random_meta_mutations(rng: random.Random, at_most: int = 3) -> list[MetaMutation]:
    """One to ``at_most`` checkpoint mutations, mostly of metadata values."""
    kinds = ("value",) * 5 + ("drop", "drop", "extra", "tensor")
    return [MetaMutation(rng.choice(kinds), rng.randrange(256), rng.randrange(64)) for _ in range(rng.randint(1, at_most))]


MUTATION_TYPES.update({cls.__name__: cls for cls in (ByteMutation, ArrayMutation, TextMutation, MetaMutation)})
