"""Training windows from draped survey lines: ``sssbathy dataset``.

For every line of every survey: drape it on the survey's terrain (the ground truth), associate
the sparse soundings of all lines of that survey into it, then for each side downsample across
track to ``bins`` range bins, normalise the intensity (:mod:`sssbathy.intensity`) and cut
``window`` x ``bins`` windows (pings x bins) with ``overlap`` along track.

Layout of a dataset folder (all arrays are ``.npy``, memory-mappable with ``np.load(mmap_mode="r")``):

- ``meta.json``: format name and version, window geometry, channel and target meaning,
  normalisation, the surveys and lines it came from, the split of each line, window counts;
- ``<split>/inputs.npy``: float16 ``(N, 2, window, bins)``; channel 0 the normalised intensity,
  channel 1 the sparse depth below the sonar in metres (0 where none);
- ``<split>/target.npy``: float16 ``(N, window, bins)``, seabed depth below the sonar (metres);
- ``<split>/mask.npy``: uint8 ``(N, window, bins)``, 1 where the target is valid seabed (not the
  nadir gap, shadow, outside the terrain or the range);
- ``<split>/prior.npy``: float16 ``(N, window, bins)``, the sparse depths interpolated over the
  window (m below the sonar), 0 where nothing is known (see :mod:`sssbathy.nn.inputs`; which
  interpolation is ``meta.json``'s ``prior``, ``slant-range`` when it names none);
- ``<split>/distance.npy``: float16 ``(N, window, bins)``, distance (m) from each pixel to the
  nearest known sparse depth, infinite where nothing is known;
- ``<split>/index.json``: per window its line (index into ``meta.json`` lines), side, first ping
  and the line's slant range (m).

Splits are by line, drawn reproducibly from the seed, so no line is in two splits. Along-track
flips are applied when training (``sssbathy train`` flips each window at random), not stored.
With ``without_own_share`` some lines are cut twice, the second time without their own soundings
(``own_sparse: false`` and ``copy_of`` in ``meta.json``; same split as the line).
"""

from __future__ import annotations

import json
import logging
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sssbathy.association import associate, concat_soundings
from sssbathy.drape import SEABED, DrapedLine, drape_line
from sssbathy.errors import ConfigError
from sssbathy.intensity import downsample_mean_valid
from sssbathy.progress import progress
from sssbathy.raster import Raster
from sssbathy.nn.inputs import DEFAULT_PRIOR, check_prior, side_inputs
from sssbathy.products import SparseDepth
from sssbathy.sparse.base import empty_soundings
from sssbathy.stages.base import SparseSource
from sssbathy.formats import read_swath
from sssbathy.swath import Swath

log = logging.getLogger(__name__)

FORMAT = "sssbathy-dataset"
VERSION = 2
SPLITS = ("train", "val", "test")


@dataclass
class SurveyInput:
    """One survey: its line files and the terrain raster to drape them on."""

    lines: list[Path]
    terrain: Path
    name: str


@dataclass
class LineArrays:
    """One side of a line, downsampled: inputs, target and mask, ``(pings, bins)``."""

    intensity: np.ndarray
    sparse: np.ndarray
    target: np.ndarray
    mask: np.ndarray
    prior: np.ndarray
    distance: np.ndarray


def line_arrays(swath: Swath, draped: DrapedLine, sparse: SparseDepth, bins: int,
                prior: str = DEFAULT_PRIOR) -> dict[str, LineArrays]:
    """Target (from ``draped``, the line draped on its terrain) and network inputs of both sides of ``swath`` at
    ``bins`` range bins (``prior``: see :data:`sssbathy.nn.inputs.PRIORS`)."""
    out = {}
    for side in ("port", "starboard"):
        x = side_inputs(swath, sparse, side, bins, prior)
        valid = draped.code[side] == SEABED
        target, mask = downsample_mean_valid(draped.altitude_m(swath, side), valid, bins)
        out[side] = LineArrays(x.intensity, x.sparse_m, target, mask, x.prior_m, x.distance_m)
    return out


def window_starts(pings: int, window: int, stride: int) -> list[int]:
    """First pings of the windows of a line (the last window is aligned with the line end)."""
    if pings < window:
        return []
    starts = list(range(0, pings - window + 1, stride))
    if starts[-1] != pings - window:
        starts.append(pings - window)
    return starts


def assign_splits(n_lines: int, fractions: tuple[float, float, float], seed: int) -> list[str]:
    """Split label per line, reproducible from ``seed``; every split gets a line when there are enough."""
    rng = np.random.default_rng(seed)
    order = rng.permutation(n_lines)
    counts = np.floor(np.array(fractions) / sum(fractions) * n_lines).astype(int)
    for i in range(3):
        if counts[i] == 0 and fractions[i] > 0 and n_lines - counts.sum() > 0:
            counts[i] = 1
    counts[0] += n_lines - counts.sum()
    labels = np.empty(n_lines, dtype=object)
    edges = np.cumsum(counts)
    for i, idx in enumerate(order):
        labels[idx] = SPLITS[int(np.searchsorted(edges, i, side="right"))]
    return list(labels)


def build_dataset(surveys: list[SurveyInput], sparse: SparseSource, out_dir: Path, *, bins: int = 256,
                  window: int = 256, overlap: float = 0.75, fractions: tuple[float, float, float] = (0.7, 0.15, 0.15),
                  seed: int = 0, prior: str = DEFAULT_PRIOR, without_own_share: float = 0.0,
                  reader_options: dict | None = None) -> dict:
    """Build a dataset folder (see the module docs); returns its metadata.

    ``reader_options``: options for reading the line files (:func:`sssbathy.formats.read_swath`).

    ``without_own_share``: this share of the lines (chosen with ``seed``) is cut a second time as if
    its own sparse depth had failed: no soundings of its own, only the other lines' associated. The
    copy goes in the same split as the line. Without it every window has the line's own nadir depth,
    and a network trained on them is confidently wrong on a line that has only other lines'
    soundings (docs/network.md, "Inference").
    """
    try:
        check_prior(prior)
    except ValueError as error:
        raise ConfigError(str(error)) from error
    if not 0 <= overlap < 1:
        raise ConfigError(f"overlap must be in [0, 1), got {overlap}")
    if not 0 <= without_own_share <= 1:
        raise ConfigError(f"without-own share must be in [0, 1], got {without_own_share}")
    stride = max(1, int(round(window * (1 - overlap))))
    tmp = Path(tempfile.mkdtemp(prefix=".dataset-", dir=out_dir.parent if out_dir.parent.exists() else None))
    rng = np.random.default_rng([seed, 7])  # which lines get a copy without their own sparse depth
    try:
        lines_meta: list[dict] = []
        for survey in surveys:
            terrain = Raster.open(survey.terrain)
            swaths = [read_swath(path, **(reader_options or {})).to_crs(terrain.crs) for path in survey.lines]
            own = [sparse.soundings(s) for s in swaths]
            soundings = concat_soundings(own)
            for i, (path, swath, mine) in enumerate(progress(list(zip(survey.lines, swaths, own)), desc=f"draping {survey.name}", unit="line")):
                variants = [(SparseDepth(mine, associate(swath, soundings)), True)]
                if without_own_share > 0 and rng.random() < without_own_share:
                    others = concat_soundings([s for j, s in enumerate(own) if j != i])
                    image = associate(swath, others)
                    if image.count:  # a line no other line's soundings reach would be a window without any
                        variants.append((SparseDepth(empty_soundings(swath, sparse.name), image), False))
                original = len(lines_meta)
                draped = drape_line(swath, terrain)  # once: a copy has the same target
                for line_sparse, own_sparse in variants:
                    arrays = line_arrays(swath, draped, line_sparse, bins, prior)
                    index = len(lines_meta)
                    for side, a in arrays.items():
                        np.savez(tmp / f"{index}_{side}.npz", intensity=a.intensity, sparse=a.sparse, target=a.target, mask=a.mask,
                                 prior=a.prior, distance=a.distance)
                    lines_meta.append({"survey": survey.name, "file": str(path), "terrain": str(survey.terrain),
                                       "pings": swath.n_pings, "samples": swath.n_samples,
                                       "soundings_associated": line_sparse.image.count, "own_sparse": own_sparse,
                                       **({} if own_sparse else {"copy_of": original}),
                                       "range_m": float(np.median(swath.slant_range_m))})
        # Splits are drawn over the lines themselves (the same as without copies); a copy joins its line's.
        originals = [m for m in lines_meta if m["own_sparse"]]
        for meta, label in zip(originals, assign_splits(len(originals), fractions, seed)):
            meta["split"] = label
        for meta in lines_meta:
            if not meta["own_sparse"]:
                meta["split"] = lines_meta[meta["copy_of"]]["split"]
        counts = _write_windows(tmp, lines_meta, out_dir, window, stride, bins)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    meta = {
        "format": FORMAT,
        "version": VERSION,
        "window_pings": window,
        "bins": bins,
        "stride_pings": stride,
        "overlap": overlap,
        "channels": ["intensity: log(I / per-bin line median), clipped to +-3", "sparse depth below the sonar, m (0: none)"],
        "target": "seabed depth below the sonar (altitude of the seabed point each pixel images), m",
        "sparse_source": sparse.name,
        "prior": prior,
        "augmentation": "along-track flips at training time",
        "seed": seed,
        "without_own_share": without_own_share,
        "splits": counts,
        "lines": lines_meta,
    }
    (out_dir / "meta.json").write_text(json.dumps(meta, indent=2))
    return meta


def _write_windows(tmp: Path, lines_meta: list[dict], out_dir: Path, window: int, stride: int, bins: int) -> dict[str, int]:
    plan: dict[str, list[tuple[int, str, int]]] = {s: [] for s in SPLITS}
    for index, meta in enumerate(lines_meta):
        for side in ("port", "starboard"):
            for start in window_starts(meta["pings"], window, stride):
                plan[meta["split"]].append((index, side, start))
    out_dir.mkdir(parents=True, exist_ok=True)
    for split, items in plan.items():
        folder = out_dir / split
        folder.mkdir(exist_ok=True)
        n = len(items)
        inputs = np.lib.format.open_memmap(folder / "inputs.npy", mode="w+", dtype=np.float16, shape=(n, 2, window, bins))
        target = np.lib.format.open_memmap(folder / "target.npy", mode="w+", dtype=np.float16, shape=(n, window, bins))
        mask = np.lib.format.open_memmap(folder / "mask.npy", mode="w+", dtype=np.uint8, shape=(n, window, bins))
        prior = np.lib.format.open_memmap(folder / "prior.npy", mode="w+", dtype=np.float16, shape=(n, window, bins))
        distance = np.lib.format.open_memmap(folder / "distance.npy", mode="w+", dtype=np.float16, shape=(n, window, bins))
        loaded: dict[tuple[int, str], dict] = {}
        for w, (index, side, start) in enumerate(items):
            key = (index, side)
            if key not in loaded:
                loaded.clear()
                with np.load(tmp / f"{index}_{side}.npz") as data:
                    loaded[key] = {k: data[k] for k in data.files}
            a = loaded[key]
            sl = slice(start, start + window)
            inputs[w, 0] = a["intensity"][sl]
            inputs[w, 1] = a["sparse"][sl]
            target[w] = a["target"][sl]
            mask[w] = a["mask"][sl]
            prior[w] = a["prior"][sl]
            distance[w] = a["distance"][sl]  # float16 keeps inf for "nothing known"
        for arr in (inputs, target, mask, prior, distance):
            arr.flush()
        del inputs, target, mask, prior, distance
        (folder / "index.json").write_text(json.dumps(
            [{"line": i, "side": s, "ping": p, "range_m": lines_meta[i]["range_m"]} for i, s, p in items]))
    return {split: len(items) for split, items in plan.items()}


def survey_from_folder(folder: Path) -> SurveyInput:
    """A simulated survey folder (``lines/*.npz`` and ``terrain.tif``) as a dataset input."""
    lines = sorted((folder / "lines").glob("*.npz")) or sorted((folder / "lines").glob("*.xtf"))
    terrain = folder / "terrain.tif"
    if not lines or not terrain.is_file():
        raise ConfigError(f"{folder}: expected lines/*.npz (or *.xtf) and terrain.tif, as sssbathy simulate writes")
    return SurveyInput(lines, terrain, folder.name)
