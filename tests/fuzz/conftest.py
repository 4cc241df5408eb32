"""Hypothesis profiles for the fuzz tests: ``ci`` (default) replays the same examples on every run
within a few seconds per test; ``explore`` (``HYPOTHESIS_PROFILE=explore``) draws new ones, many more."""

from __future__ import annotations

import os

from hypothesis import HealthCheck, settings

settings.register_profile("ci", max_examples=300, deadline=20_000, derandomize=True, database=None,
                          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
settings.register_profile("explore", max_examples=5_000, deadline=60_000,
                          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))
