"""Checkpoints: the state dict plus metadata, loaded safely and checked against what the pipeline needs.

A checkpoint is a dict of ``{"state_dict": ..., "meta": <JSON string>}``; the metadata holds the
architecture, the input definition, the window size, what the output means, the training data
provenance, the training history and the sssbathy version. It is read with
``torch.load(weights_only=True)``, which refuses anything but tensors and plain containers, so an
untrusted checkpoint cannot run code.
"""

from __future__ import annotations

import json
import pickle
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from sssbathy import __version__
from sssbathy.atomic import atomic_path
from sssbathy.digests import sha256_of  # noqa: F401 (also this module's name for it)
from sssbathy.errors import DataFileError
from sssbathy.file_checks import NOT_FOUND, input_file_problem, shown
from sssbathy.nn.inputs import IN_CHANNELS, OUTPUT_MEANING, PRIORS, recorded_prior
from sssbathy.nn.model import Architecture, DepthFCN

FORMAT = "sssbathy-fcn"
FORMAT_VERSION = 1
INPUTS = "intensity log-ratio | sparse depth below sonar / slant range | sparse-interpolation prior / slant range | slant range / max range | distance to nearest sparse depth / slant range"


class ArchitectureMeta(BaseModel):
    """The architecture a checkpoint records, within sizes a network of this design can have."""

    model_config = ConfigDict(extra="forbid")
    in_channels: int = Field(IN_CHANNELS, ge=1, le=64)
    width: int = Field(16, ge=1, le=512)
    blocks: int = Field(7, ge=0, le=64)
    output_unit: float = Field(0.01, gt=0, le=1)


class CheckpointMeta(BaseModel):
    """What inference reads from a checkpoint's metadata, checked before use (other keys are provenance)."""

    model_config = ConfigDict(extra="allow")
    architecture: ArchitectureMeta
    bins: int = Field(ge=4, le=8192)
    window_pings: int = Field(ge=4, le=8192)
    prior: str | None = None
    sparse_channel: str | None = None


@dataclass
class LoadedModel:
    """A network ready for inference and the metadata it came with."""

    model: DepthFCN
    meta: dict[str, Any]
    path: Path
    sha256: str


def save_checkpoint(model: DepthFCN, path: Path, meta: dict[str, Any]) -> str:
    """Write ``model`` with ``meta`` (atomically); return the file's sha256."""
    full = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "sssbathy_version": __version__,
        "architecture": model.arch.to_dict(),
        "inputs": INPUTS,
        "output": OUTPUT_MEANING,
        **meta,
    }
    state = {k: v.detach().cpu().contiguous() for k, v in model.state_dict().items()}
    recorded = digest_path(path)
    recorded.unlink(missing_ok=True)  # a kill before the new one is written leaves none, not a stale one
    with atomic_path(path) as tmp:
        torch.save({"state_dict": state, "meta": json.dumps(full, sort_keys=True)}, tmp)
    digest = sha256_of(path)
    with atomic_path(recorded) as tmp:
        tmp.write_text(f"{digest}  {path.name}\n")  # the layout of sha256sum, so `sha256sum -c` checks it too
    return digest


def digest_path(path: Path) -> Path:
    """Where ``save_checkpoint`` records a checkpoint's sha256: ``<name>.sha256`` beside it."""
    return path.with_name(path.name + ".sha256")


def recorded_sha256(path: Path) -> str | None:
    """The sha256 recorded beside ``path`` when it was saved, or None when there is no record."""
    recorded = digest_path(path)
    if not recorded.is_file():
        return None
    text = recorded.read_text(errors="replace").split()
    if not text or len(text[0]) != 64 or any(c not in "0123456789abcdef" for c in text[0].lower()):
        raise DataFileError(f"{recorded}: not a sha256 record (expected '<64 hex digits>  {path.name}')")
    return text[0].lower()


def _first_line(error: BaseException) -> str:
    """The first non-empty line of an error's text (pickle and zip errors run over several)."""
    return next((line.strip() for line in str(error).splitlines() if line.strip()), type(error).__name__)


def _first_problem(error: RuntimeError) -> str:
    """The first problem torch lists when a state dict does not fit ("Error(s) in loading ...:" then one per line)."""
    lines = [line.strip() for line in str(error).splitlines() if line.strip()]
    return lines[1] if len(lines) > 1 else _first_line(error)


def load_checkpoint(path: Path, expected_sha256: str | None = None, window: int | None = None,
                    bins: int | None = None) -> LoadedModel:
    """Load a checkpoint safely; DataFileError (one line, naming the file) when it does not fit.

    Its sha256 must be ``expected_sha256`` (shipped weights: the registry's) or, without one, the
    sha256 recorded beside it by :func:`save_checkpoint` when there is such a record."""
    problem = input_file_problem(path)
    if problem is not None:
        raise DataFileError(f"{shown(path)}: weights file not found" if problem == NOT_FOUND
                            else f"{shown(path)}: cannot be used as weights: {problem}")
    try:
        digest = sha256_of(path)
    except OSError as error:
        raise DataFileError(f"{path}: weights file cannot be read ({error.strerror or error})") from error
    if expected_sha256 is not None and digest != expected_sha256:
        raise DataFileError(f"{path}: weights sha256 {digest[:12]}... does not match the registered {expected_sha256[:12]}...")
    recorded = recorded_sha256(path) if expected_sha256 is None else None
    if recorded is not None and digest != recorded:
        raise DataFileError(f"{path}: weights sha256 {digest[:12]}... does not match {recorded[:12]}... recorded beside it "
                            f"({digest_path(path).name}) when it was saved: the file was changed since")
    try:
        blob = torch.load(path, map_location="cpu", weights_only=True)
        meta = json.loads(blob["meta"])
        state = blob["state_dict"]
    except pickle.UnpicklingError as error:
        # torch's own text for this suggests loading with weights_only=False: code from the file.
        raise DataFileError(f"{path}: not an sssbathy checkpoint (not a file of plain torch weights)") from error
    except Exception as error:  # zip and key errors, too, mean "not our checkpoint"
        raise DataFileError(f"{path}: not an sssbathy checkpoint ({type(error).__name__}: {_first_line(error)})") from error
    if not isinstance(meta, dict):
        raise DataFileError(f"{path}: checkpoint metadata is not a mapping")
    if not isinstance(state, dict):
        raise DataFileError(f"{path}: checkpoint state_dict is not a mapping")
    if meta.get("format") != FORMAT:
        raise DataFileError(f"{path}: not an sssbathy FCN checkpoint (format {meta.get('format')!r})")
    version = meta.get("format_version", 0)
    if type(version) is not int:  # noqa: E721 - bool is an int to isinstance, and true is no version
        raise DataFileError(f"{path}: checkpoint format_version {version!r} is not a whole number")
    if version > FORMAT_VERSION:
        raise DataFileError(f"{path}: checkpoint format {version} is newer than this sssbathy reads")
    if not isinstance(meta.get("architecture"), dict):
        raise DataFileError(f"{path}: checkpoint metadata architecture is not a mapping (got {meta.get('architecture')!r})")
    if meta.get("inputs") != INPUTS or meta["architecture"].get("in_channels") != IN_CHANNELS:
        raise DataFileError(f"{path}: checkpoint expects inputs {meta.get('inputs')!r}, this pipeline makes {INPUTS!r}")
    if meta.get("output") != OUTPUT_MEANING:
        raise DataFileError(f"{path}: checkpoint output is {meta.get('output')!r}, expected {OUTPUT_MEANING!r}")
    if recorded_prior(meta) not in PRIORS:
        raise DataFileError(f"{path}: checkpoint was trained with prior {meta['prior']!r}, this sssbathy knows {', '.join(PRIORS)}")
    if bins is not None and meta.get("bins") not in (None, bins):
        raise DataFileError(f"{path}: checkpoint was trained on {meta.get('bins')} range bins, the estimator uses {bins}")
    try:
        checked = CheckpointMeta.model_validate(meta)
    except ValidationError as error:
        first = error.errors()[0]
        where = ".".join(str(p) for p in first["loc"])
        raise DataFileError(f"{path}: checkpoint metadata {where}: {first['msg']} (got {first.get('input')!r})") from None
    meta = {**meta, **checked.model_dump(exclude_none=True)}
    arch = Architecture(**checked.architecture.model_dump())
    model = DepthFCN(arch)
    try:
        model.load_state_dict(state, strict=True)
    except RuntimeError as error:
        raise DataFileError(f"{path}: weights do not fit the architecture in their metadata ({_first_problem(error)})") from error
    model.eval()
    return LoadedModel(model, meta, path, digest)
