"""The shipped weights: registered with a checksum, loadable, and usable by the pipeline."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import rasterio

from sssbathy.nn.checkpoint import load_checkpoint, sha256_of
from sssbathy.pipeline import load_pipeline, run_pipeline
from sssbathy.weights import WEIGHTS_DIR, builtin_members, registry

ROOT = Path(__file__).resolve().parents[1]


def test_registry_lists_ensemble_and_sidescan_only() -> None:
    entries = registry()
    assert set(entries) >= {"builtin", "builtin-sidescan-only"}
    assert len(entries["builtin"]["members"]) >= 3
    for name in entries:
        for path, sha in builtin_members(name):
            assert path.parent == WEIGHTS_DIR and sha256_of(path) == sha
            loaded = load_checkpoint(path, expected_sha256=sha)
            assert loaded.meta["bins"] == 256 and loaded.meta["window_pings"] == 256
            assert path.stat().st_size < 5_000_000
    sidescan = load_checkpoint(*builtin_members("builtin-sidescan-only")[0])
    assert sidescan.meta["sparse_channel"] == "zeroed"


def test_fcn_example_on_the_real_recording(tmp_path: Path) -> None:
    import shutil

    work = tmp_path / "examples"
    shutil.copytree(ROOT / "examples", work, ignore=shutil.ignore_patterns("out"))
    summary = run_pipeline(load_pipeline(work / "fcn.yaml"))
    with rasterio.open(work / "out" / "fcn" / "depth.tif") as src:
        depth = src.read(1, masked=True)
    # Recorded water depth under the track is 25.3-27.2 m; the network, trained on simulated
    # sonars only, stays within a few metres of it.
    assert depth.count() > 5000
    assert 22.0 < float(np.median(depth.compressed())) < 30.0
    assert summary.lines[0]["points"] > 100_000
