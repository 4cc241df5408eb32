"""The network's forward pass compiled by ``torch.compile`` (inductor), with eager as the fall-back.

Compiling fuses each convolution's padding, instance norm and ReLU into generated C++ loops, which
on a CPU runs the forward pass about twice as fast (docs/lab.md, "The network compiled"); the
outputs agree with eager to float32 rounding. It costs a compilation per process and input shape:
minutes the first time on a machine, seconds once inductor's on-disk cache holds it. Inductor
needs a C++ compiler (``g++``); without one, or if compiling fails for any other reason, the
process logs one warning and runs the network eagerly, so a run never fails for it.

The callers keep the input shape fixed (:func:`sssbathy.nn.infer.predict_side` pads its last batch
of windows), so each process compiles once per network.
"""

from __future__ import annotations

import logging
import shutil
import time
from collections.abc import Callable

import torch

from sssbathy.nn.model import DepthFCN

log = logging.getLogger(__name__)

Forward = Callable[[torch.Tensor], tuple[torch.Tensor, torch.Tensor]]

_compiled: dict[int, Forward] = {}
_failed: list[str] = []  # why compiling failed in this process (then every network runs eagerly)


def compiler_missing() -> str | None:
    """Why inductor cannot compile here (no C++ compiler on the PATH), or None."""
    if shutil.which("g++") is None and shutil.which("c++") is None and shutil.which("clang++") is None:
        return "no C++ compiler (g++) on the PATH"
    return None


def forward_of(model: DepthFCN, compiled: bool) -> Forward:
    """``model.depth``, compiled when ``compiled`` and compiling works in this process (once per model)."""
    if not compiled or _failed:
        return model.depth
    key = id(model)
    if key not in _compiled:
        missing = compiler_missing()
        if missing:
            _give_up(missing)
            return model.depth
        _compiled[key] = _first_call_checked(model, torch.compile(model.depth, dynamic=False, fullgraph=True))
    return _compiled[key]


def _first_call_checked(model: DepthFCN, compiled: Forward) -> Forward:
    """``compiled``, whose first call (where inductor compiles) falls back to eager on failure."""
    state = {"ready": False}

    def forward(x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        if state["ready"]:
            return compiled(x)
        started = time.perf_counter()
        try:
            out = compiled(x)
        except Exception as error:  # noqa: BLE001 (any compiler failure: the eager network is always there)
            _give_up(f"{type(error).__name__}: {str(error).splitlines()[0] if str(error) else ''}")
            _compiled[id(model)] = model.depth
            return model.depth(x)
        state["ready"] = True
        log.info("network compiled for input %s in %.1f s", tuple(x.shape), time.perf_counter() - started)
        return out

    return forward


def _give_up(reason: str) -> None:
    if not _failed:
        log.warning("estimators.fcn: compile: the network runs eagerly (%s)", reason)
    _failed.append(reason)
