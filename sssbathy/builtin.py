"""The built-in stages, registered through the ``sssbathy`` entry-point group like any plugin."""

from __future__ import annotations

from sssbathy.estimators.fcn import FcnEstimator
from sssbathy.estimators.flat import FlatEstimator
from sssbathy.estimators.shading import ShadingEstimator
from sssbathy.estimators.sparse_interp import SparseInterpEstimator
from sssbathy.fusers.cellwise import MeanFuser, ThresholdFuser, WeightedFuser
from sssbathy.hookspecs import hookimpl
from sssbathy.readers.npz import NpzReader
from sssbathy.readers.xtf import XtfReader
from sssbathy.sparse.altimeter import AltimeterSource
from sssbathy.sparse.degraded import DegradedSource
from sssbathy.sparse.dvl import DvlSource
from sssbathy.sparse.nadir import NadirSource
from sssbathy.sparse.none import NoSparseSource
from sssbathy.writers.bag import BagWriter
from sssbathy.writers.coverage import CoverageWriter
from sssbathy.writers.geotiff import GeoTiffWriter
from sssbathy.writers.pointcloud import PointCloudWriter
from sssbathy.writers.quicklook import QuicklookWriter
from sssbathy.writers.soundings import SoundingsWriter


@hookimpl
def sssbathy_register_stages() -> list[type]:
    """All stages that ship with sssbathy."""
    return [
        XtfReader,
        NpzReader,
        AltimeterSource,
        NadirSource,
        DvlSource,
        NoSparseSource,
        DegradedSource,
        FlatEstimator,
        FcnEstimator,
        SparseInterpEstimator,
        ShadingEstimator,
        WeightedFuser,
        MeanFuser,
        ThresholdFuser,
        GeoTiffWriter,
        BagWriter,
        PointCloudWriter,
        CoverageWriter,
        SoundingsWriter,
        QuicklookWriter,
    ]
