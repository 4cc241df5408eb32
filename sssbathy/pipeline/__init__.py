"""The pipeline engine: load and validate a pipeline file, then run it line by line."""

from __future__ import annotations

from typing import Any

from sssbathy.pipeline.config import Pipeline, load_pipeline

__all__ = ["Pipeline", "load_pipeline", "run_pipeline"]


def __getattr__(name: str) -> Any:
    # The runner (and the association's scipy) is imported when a pipeline runs, not when one is
    # only validated: `sssbathy validate` stays quick.
    if name == "run_pipeline":
        from sssbathy.pipeline.runner import run_pipeline

        return run_pipeline
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
