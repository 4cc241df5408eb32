"""sssbathy: bathymetry from sidescan sonar with a pluggable processing chain.

The chain is ``reader -> sparse-depth source -> depth estimator -> fuser -> writers``;
see :mod:`sssbathy.pipeline` for the engine and :mod:`sssbathy.stages` for the stage contracts.
"""

__version__ = "0.1.0"
