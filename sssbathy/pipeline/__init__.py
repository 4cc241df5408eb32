"""The pipeline engine: load and validate a pipeline file, then run it line by line."""

from sssbathy.pipeline.config import Pipeline, load_pipeline
from sssbathy.pipeline.runner import run_pipeline

__all__ = ["Pipeline", "load_pipeline", "run_pipeline"]
