"""sssbathy dataset: windows whose target, placed through the geometry, lies on the terrain."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from sssbathy.cli.main import cli
from sssbathy.dataset import assign_splits, build_dataset, survey_from_folder, window_starts
from sssbathy.formats.npz import load_swath
from sssbathy.geometry import to_map
from sssbathy.raster import Raster
from sssbathy.sim.settings import resolve_settings
from sssbathy.sim.simulate import simulate_survey
from sssbathy.sparse.altimeter import AltimeterOptions, AltimeterSource
from sssbathy.stages.base import RunContext


@pytest.fixture(scope="module")
def dataset(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    root = tmp_path_factory.mktemp("ds")
    exact = {"nav_offset_m": 0.0, "nav_walk": 0.0, "nav_noise_m": 0.0, "heading_noise_deg": 0.0, "pitch_rms_deg": 0.0}
    settings, _ = resolve_settings("tiny", {"lines": 2, "crossing_lines": 1, **exact}, seed=2)
    simulate_survey(settings, root / "survey", seed=2)
    result = CliRunner().invoke(cli, ["-q", "dataset", "--survey", str(root / "survey"), "--out", str(root / "data"),
                                      "--window", "128", "--split", "1,1,1"])
    assert result.exit_code == 0, result.output
    return root / "survey", root / "data"


def test_layout_and_splits(dataset) -> None:
    _, data = dataset
    meta = json.loads((data / "meta.json").read_text())
    assert meta["format"] == "sssbathy-dataset" and meta["bins"] == 256 and meta["stride_pings"] == 32
    splits = {line["file"]: line["split"] for line in meta["lines"]}
    assert sorted(splits.values()) == ["test", "train", "val"]  # one line each: no line in two splits
    for split in ("train", "val", "test"):
        inputs = np.load(data / split / "inputs.npy", mmap_mode="r")
        target = np.load(data / split / "target.npy", mmap_mode="r")
        index = json.loads((data / split / "index.json").read_text())
        assert inputs.shape[1:] == (2, 128, 256) and target.shape[1:] == (128, 256) and len(index) == len(inputs)
        assert all(meta["lines"][w["line"]]["split"] == split for w in index)
        assert np.abs(inputs[:, 0]).max() <= 3.0  # normalised intensity
        assert (np.asarray(inputs[:, 1]) > 0).any()  # sparse depths were associated


def test_target_reprojects_onto_the_terrain(dataset) -> None:
    survey, data = dataset
    meta = json.loads((data / "meta.json").read_text())
    terrain = Raster.open(survey / "terrain.tif")
    split = "train"
    target = np.load(data / split / "target.npy").astype(np.float64)
    mask = np.load(data / split / "mask.npy").astype(bool)
    index = json.loads((data / split / "index.json").read_text())
    errors = []
    for w in range(0, len(index), 7):
        item = index[w]
        swath = load_swath(Path(meta["lines"][item["line"]]["file"]))
        pings = slice(item["ping"], item["ping"] + 128)
        sub = swath.subset(np.arange(swath.n_pings)[pings])
        r_s = (np.arange(256) + 0.5)[None, :] * (sub.slant_range_m / 256)[:, None]
        dz = target[w]
        ok = mask[w] & (r_s > dz)
        across = np.sqrt(np.where(ok, r_s**2 - dz**2, 0.0))
        side = -1.0 if item["side"] == "port" else 1.0
        x, y = to_map(sub, np.zeros_like(across), across, side)
        depth_there = terrain.sample(x[ok], y[ok])
        errors.append(np.abs(dz[ok] + sub.sensor_depth_m[:, None].repeat(256, 1)[ok] - depth_there))
    e = np.concatenate(errors)
    e = e[np.isfinite(e)]
    # Targets are 256-bin averages of the draped depths, placed back at bin centres: a few cm.
    assert e.size > 10_000
    assert np.median(e) < 0.02 and np.percentile(e, 90) < 0.08


def test_window_starts_and_split_helpers() -> None:
    assert window_starts(600, 256, 64) == [0, 64, 128, 192, 256, 320, 344]
    assert window_starts(100, 256, 64) == []
    labels = assign_splits(20, (0.7, 0.15, 0.15), seed=1)
    assert labels.count("train") == 14 and labels.count("val") == 3 and labels.count("test") == 3
    assert labels == assign_splits(20, (0.7, 0.15, 0.15), seed=1)


def test_copies_without_own_sparse_depth(dataset, tmp_path: Path) -> None:
    survey, data = dataset
    ctx = RunContext(crs=None)
    meta = build_dataset([survey_from_folder(survey)], AltimeterSource(AltimeterOptions(), ctx), tmp_path / "copies",
                         window=128, fractions=(1, 1, 1), without_own_share=1.0)
    plain = json.loads((data / "meta.json").read_text())
    originals = [line for line in meta["lines"] if line["own_sparse"]]
    copies = [line for line in meta["lines"] if not line["own_sparse"]]
    # The lines and their splits are those of the dataset without copies; every line here meets another's soundings.
    assert [(o["file"], o["split"]) for o in originals] == [(p["file"], p["split"]) for p in plain["lines"]]
    assert len(copies) == len(originals)
    for copy in copies:
        line = meta["lines"][copy["copy_of"]]
        assert copy["file"] == line["file"] and copy["split"] == line["split"]
        # Only the line's own soundings are missing: one altimeter sounding per ping.
        own = line["soundings_associated"] - copy["soundings_associated"]
        assert 0 < copy["soundings_associated"] and 0.9 * line["pings"] <= own <= line["pings"]
    assert sum(meta["splits"].values()) == 2 * sum(plain["splits"].values())
    # Same pixels and targets, other sparse input.
    index = json.loads((tmp_path / "copies" / "train" / "index.json").read_text())
    target = np.load(tmp_path / "copies" / "train" / "target.npy")
    inputs = np.load(tmp_path / "copies" / "train" / "inputs.npy")
    where = {(w["line"], w["side"], w["ping"]): k for k, w in enumerate(index)}
    copy_line = next(i for i, line in enumerate(meta["lines"]) if not line["own_sparse"] and line["split"] == "train")
    original_line = meta["lines"][copy_line]["copy_of"]
    pairs = [(k, where[(original_line, side, ping)]) for (line, side, ping), k in where.items() if line == copy_line]
    assert pairs
    for k_copy, k_orig in pairs:
        np.testing.assert_array_equal(target[k_copy], target[k_orig])
    assert any((inputs[k_orig, 1] > 0).sum() > (inputs[k_copy, 1] > 0).sum() for k_copy, k_orig in pairs)


def test_without_own_share_out_of_range_is_refused(dataset, tmp_path: Path) -> None:
    survey, _ = dataset
    result = CliRunner().invoke(cli, ["-q", "dataset", "--survey", str(survey), "--out", str(tmp_path / "d"), "--without-own-share", "1.5"])
    assert result.exit_code != 0 and "without-own share must be in [0, 1], got 1.5" in result.output
    assert not (tmp_path / "d").exists()
