"""Reproducible benchmarks of sssbathy, run from the repository root as ``python -m benchmarks.<name>``."""
