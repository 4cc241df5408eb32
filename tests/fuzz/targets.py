"""What each fuzzed input is put through, and what counts as a bug.

Every target takes an input file and runs the code a user's file meets first: ``read_swath``
(what ``sssbathy info`` and the survey phase call) for XTF and npz files, ``load_pipeline``
(``sssbathy validate``) for pipeline documents, ``load_checkpoint`` for weights. A target returns
``"ok"`` or ``"refused"`` (an :class:`~sssbathy.errors.SssbathyError`: the one-line error a user
sees). Anything else raised is a bug the caller reports, and so is :class:`SilentLoss`: a file read
without error that lost pings and did not count them.
"""

from __future__ import annotations

import json
import shutil
from dataclasses import dataclass
from pathlib import Path

from sssbathy.errors import SssbathyError
from tests.helpers import flat_xtf_pipeline

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE_XTF = ROOT / "examples" / "data" / "scotsman-iver2.xtf"
EXAMPLE_PIPELINE = ROOT / "examples" / "fcn.yaml"


class SilentLoss(AssertionError):
    """A file read without error whose pings were lost without a count."""


@dataclass(frozen=True)
class Outcome:
    """What one input did: ``ok`` or ``refused`` (with the first line of the error)."""

    status: str
    message: str = ""


def _guarded(call) -> Outcome:
    try:
        call()
    except SssbathyError as error:
        text = str(error)
        if "\n" in text.strip() and not getattr(error, "problems", None):
            raise AssertionError(f"an error of more than one line: {text!r}") from error
        return Outcome("refused", text.splitlines()[0] if text else type(error).__name__)
    return Outcome("ok")


def read_xtf(path: Path) -> Outcome:
    """``read_swath`` on an XTF file; every ping the format layer parsed is either kept or counted as dropped."""

    def call() -> None:
        from sssbathy.formats.xtf import read_sonar
        from sssbathy.formats import read_swath

        swath = read_swath(path)
        parsed = len(read_sonar(path).time_s)
        counted = swath.n_pings + sum(swath.dropped_pings.values())
        if counted != parsed:
            raise SilentLoss(f"{parsed} pings parsed, {swath.n_pings} kept and {counted - swath.n_pings} counted as dropped")

    return _guarded(call)


def run_xtf(path: Path) -> Outcome:
    """A whole ``sssbathy run`` (flat-seabed estimator, one GeoTIFF) of an XTF file, in a folder beside it;
    the run's pings plus those it counted as dropped are every ping the format layer parsed."""

    def call() -> None:
        from sssbathy.formats.xtf import read_sonar
        from sssbathy.pipeline import load_pipeline, run_pipeline

        pipeline = path.parent / "run.yaml"
        pipeline.write_text(flat_xtf_pipeline(path.resolve(), "{type: writers.geotiff, options: {depth_path: out/depth.tif}}"))
        summary = run_pipeline(load_pipeline(pipeline))
        parsed = len(read_sonar(path).time_s)
        counted = sum(line["pings"] + line["dropped_pings"] for line in summary.lines)
        if counted != parsed:
            raise SilentLoss(f"{parsed} pings parsed, the run used or counted {counted}")
        if not (path.parent / "out" / "depth.tif").is_file():
            raise AssertionError("the run finished without its output")

    return _guarded(call)


def read_npz(path: Path) -> Outcome:
    """``read_swath`` on an npz swath file."""

    def call() -> None:
        from sssbathy.formats import read_swath

        read_swath(path)

    return _guarded(call)


def load_pipeline_file(path: Path) -> Outcome:
    """``load_pipeline`` (validation, no data read) on a pipeline document."""

    def call() -> None:
        from sssbathy.pipeline import load_pipeline

        load_pipeline(path)

    return _guarded(call)


def load_weights(path: Path) -> Outcome:
    """``load_checkpoint`` on a weights file."""

    def call() -> None:
        from sssbathy.nn.checkpoint import load_checkpoint

        load_checkpoint(path)

    return _guarded(call)


def packet_starts(data: bytes) -> list[int]:
    """Byte offsets of an XTF file's packets (the chain of 0xFACE markers after the 1,024-byte header)."""
    offsets, at = [], 1024
    while at + 14 <= len(data) and data[at : at + 2] == b"\xce\xfa":
        offsets.append(at)
        at += max(14, int.from_bytes(data[at + 10 : at + 14], "little"))
    return offsets


def pipeline_folder(folder: Path) -> Path:
    """A copy of the example pipeline in ``folder`` with its data beside it (linked); the path of the copy."""
    (folder / "data").mkdir(parents=True, exist_ok=True)
    data = folder / "data" / EXAMPLE_XTF.name
    if not data.exists():
        try:
            data.symlink_to(EXAMPLE_XTF)
        except OSError:
            shutil.copy(EXAMPLE_XTF, data)
    return folder / "pipeline.yaml"


def example_npz(path: Path) -> Path:
    """The example XTF line as an uncompressed npz swath file at ``path`` (made once)."""
    if not path.exists():
        from sssbathy.formats.npz import save_swath
        from sssbathy.formats import read_swath

        save_swath(read_swath(EXAMPLE_XTF), path, compressed=False)
    return path


def npz_arrays(path: Path) -> dict:
    import numpy as np

    with np.load(path, allow_pickle=False) as data:
        return {key: data[key] for key in data.files}


def write_npz(arrays: dict, path: Path) -> None:
    import numpy as np

    with open(path, "wb") as handle:
        np.savez(handle, **arrays)


def example_checkpoint() -> Path:
    """The first shipped ensemble member."""
    return ROOT / "sssbathy" / "weights" / "fcn-0.pt"


def checkpoint_parts(path: Path) -> tuple[dict, dict]:
    """A checkpoint's metadata (parsed) and state dict."""
    import torch

    blob = torch.load(path, map_location="cpu", weights_only=True)
    return json.loads(blob["meta"]), blob["state_dict"]


def write_checkpoint(meta: object, state: dict, path: Path) -> None:
    """A checkpoint file as ``save_checkpoint`` lays it out, with any metadata (also non-JSON-able values as text)."""
    import torch

    torch.save({"state_dict": state, "meta": json.dumps(meta, default=str)}, path)
