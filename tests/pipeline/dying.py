"""An estimator whose process dies the first time it meets a chosen line: for the executors' tests.

It lives in a module of its own so that worker processes can import it by name.
"""

from __future__ import annotations

import os
import signal
from pathlib import Path

from sssbathy.errors import DataError
from sssbathy.estimators.flat import FlatEstimator, FlatOptions
from sssbathy.options import option
from sssbathy.products import DepthEstimate, SparseDepth
from sssbathy.swath import Swath


class DyingOptions(FlatOptions):
    marker: Path = option(..., description="file made just before the process kills itself; it dies only once")
    line_name: str = option(..., description="file name of the line that kills its process")


class DyingEstimator(FlatEstimator):
    """``estimators.flat``, except that the process running it is killed (SIGKILL, as the kernel's
    out-of-memory killer or a lost node would) the first time it estimates ``line_name``."""

    name = "estimators.dying"
    Options = DyingOptions
    options: DyingOptions

    def estimate(self, swath: Swath, sparse: SparseDepth) -> DepthEstimate:
        if Path(swath.source).name == self.options.line_name and not self.options.marker.exists():
            self.options.marker.write_text(str(os.getpid()))
            os.kill(os.getpid(), signal.SIGKILL)
        return super().estimate(swath, sparse)


class StoppingOptions(FlatOptions):
    estimated: Path = option(..., description="file each estimated line's name is appended to")
    stop_at: str = option(..., description="file name of the line at which the first run stops")
    marker: Path = option(..., description="file made when the run stops; it stops only once")


class StoppingEstimator(FlatEstimator):
    """``estimators.flat`` that records every line it estimates and stops the run (as Ctrl-C would)
    the first time it reaches ``stop_at``."""

    name = "estimators.stopping"
    Options = StoppingOptions
    options: StoppingOptions

    def estimate(self, swath: Swath, sparse: SparseDepth) -> DepthEstimate:
        name = Path(swath.source).name
        if name == self.options.stop_at and not self.options.marker.exists():
            self.options.marker.write_text("stopped")
            raise KeyboardInterrupt
        with open(self.options.estimated, "a") as log:
            log.write(name + "\n")
        return super().estimate(swath, sparse)


class FailingOptions(FlatOptions):
    line_name: str = option(..., description="file name of the line whose data is bad")


class FailingEstimator(FlatEstimator):
    """``estimators.flat`` that finds the data of ``line_name`` bad (a DataError, as a corrupt line gives)."""

    name = "estimators.failing"
    Options = FailingOptions
    options: FailingOptions

    def estimate(self, swath: Swath, sparse: SparseDepth) -> DepthEstimate:
        if Path(swath.source).name == self.options.line_name:
            raise DataError(f"{swath.source}: bad data in ping 7")
        return super().estimate(swath, sparse)
