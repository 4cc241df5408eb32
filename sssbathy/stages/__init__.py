"""Stage contracts: the base classes a reader, sparse-depth source, estimator, fuser or writer implements."""

from sssbathy.stages.base import (
    ROLE_PREFIX,
    Estimator,
    Fuser,
    Reader,
    RunContext,
    SparseSource,
    Stage,
    Writer,
)

__all__ = [
    "ROLE_PREFIX",
    "Estimator",
    "Fuser",
    "Reader",
    "RunContext",
    "SparseSource",
    "Stage",
    "Writer",
]
