"""The CLI tests use the synthetic survey fixtures of the pipeline tests."""

from tests.pipeline.conftest import flat_survey, pipeline_file  # noqa: F401
