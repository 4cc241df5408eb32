"""Training the depth network on a dataset folder (``sssbathy train``).

Each step draws windows at random, crops ``crop_pings`` consecutive pings (all range bins, so
the range coordinate stays exact), flips half of them along track, and minimises the Laplace
negative log-likelihood over valid pixels. After each epoch the validation split is scored; the
checkpoint with the best validation NLL is kept (``best.pt``), the latest (``last.pt``, with the
optimiser state) lets a run resume, and the last epoch is also written as a checkpoint (``final.pt``). ``ensemble`` members differ in their seed.
"""

from __future__ import annotations

import json
import logging
import math
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from sssbathy.atomic import atomic_path
from sssbathy.errors import ConfigError, DataFileError
from sssbathy.nn.checkpoint import load_checkpoint, save_checkpoint
from sssbathy.nn.inputs import no_prior, recorded_prior, window_inputs
from sssbathy.nn.model import Architecture, DepthFCN, laplace_nll
from sssbathy.nn.widen import widen
from sssbathy.progress import progress

log = logging.getLogger(__name__)


@dataclass
class TrainSettings:
    """Hyper-parameters of one training run."""

    epochs: int = 10
    steps_per_epoch: int = 200
    batch: int = 8
    crop_pings: int = 128
    lr: float = 2e-3
    weight_decay: float = 1e-4
    beta: float = 1.0  # beta-NLL weighting of the training loss (0: the paper's plain NLL); see laplace_nll
    width: int = 16
    blocks: int = 7
    seed: int = 0
    zero_sparse: bool = False
    max_minutes: float | None = None
    val_windows: int = 64
    device: str = "auto"
    # A checkpoint to start from (a path), widened to ``width`` when narrower (sssbathy.nn.widen).
    # When resuming from last.pt it is still checked and recorded in the provenance, but its
    # weights are replaced by last.pt's.
    init: str | None = None
    # Steps of linear learning-rate warm-up: a fine-tuning starts with fresh Adam moments, whose
    # first steps move every weight by about the full learning rate whatever its gradient.
    warmup_steps: int = 0


class WindowSet:
    """One split of a dataset folder, memory-mapped."""

    def __init__(self, folder: Path, split: str) -> None:
        base = folder / split
        if not (base / "inputs.npy").is_file():
            raise DataFileError(f"{base}: no inputs.npy (not an sssbathy dataset split)")
        self.inputs = np.load(base / "inputs.npy", mmap_mode="r")
        self.target = np.load(base / "target.npy", mmap_mode="r")
        self.mask = np.load(base / "mask.npy", mmap_mode="r")
        self.prior = np.load(base / "prior.npy", mmap_mode="r")
        if not (base / "distance.npy").is_file():
            raise DataFileError(f"{base}: no distance.npy (a dataset from an older sssbathy; rebuild it with sssbathy dataset)")
        self.distance = np.load(base / "distance.npy", mmap_mode="r")
        index = json.loads((base / "index.json").read_text())
        self.range_m = np.array([item["range_m"] for item in index], dtype=np.float32)

    def __len__(self) -> int:
        return int(self.inputs.shape[0])

    def batch(self, idx: np.ndarray, crop: int | None, rng: np.random.Generator | None, zero_sparse: bool) -> tuple[torch.Tensor, ...]:
        """Network inputs, target (per slant range) and mask for windows ``idx``."""
        window = self.inputs.shape[2]
        xs, ys, ms = [], [], []
        for i in idx:
            start = 0 if crop is None or rng is None else int(rng.integers(0, window - crop + 1))
            sl = slice(start, start + (crop or window))
            r = self.range_m[i]
            intensity = np.asarray(self.inputs[i, 0, sl], dtype=np.float32)
            if zero_sparse:
                sparse = np.zeros_like(intensity)
                prior, distance = no_prior(intensity.shape)
            else:
                sparse = np.asarray(self.inputs[i, 1, sl], dtype=np.float32)
                prior = np.asarray(self.prior[i, sl], dtype=np.float32)
                distance = np.asarray(self.distance[i, sl], dtype=np.float32)
            x = window_inputs(intensity, sparse, prior, distance, r)
            y = np.asarray(self.target[i, sl], dtype=np.float32)[None] / r
            m = np.asarray(self.mask[i, sl], dtype=np.float32)[None]
            if rng is not None and rng.random() < 0.5:  # along-track flip
                x, y, m = x[:, ::-1], y[:, ::-1], m[:, ::-1]
            xs.append(np.ascontiguousarray(x))
            ys.append(np.ascontiguousarray(y))
            ms.append(np.ascontiguousarray(m))
        return torch.from_numpy(np.stack(xs)), torch.from_numpy(np.stack(ys)), torch.from_numpy(np.stack(ms))


class CombinedWindows:
    """The same split of several dataset folders, indexed as one (windows in folder order).

    Lets new surveys join a training without rebuilding (and re-splitting) the dataset that is
    already there: the lines of each folder keep the split they were given.
    """

    def __init__(self, parts: list[WindowSet]) -> None:
        self.parts = parts
        self.offsets = np.cumsum([0] + [len(p) for p in parts])
        self.range_m = np.concatenate([p.range_m for p in parts]) if parts else np.zeros(0, np.float32)

    def __len__(self) -> int:
        return int(self.offsets[-1])

    def batch(self, idx: np.ndarray, crop: int | None, rng: np.random.Generator | None, zero_sparse: bool) -> tuple[torch.Tensor, ...]:
        """As :meth:`WindowSet.batch`, each window taken from the folder that holds it."""
        owner = np.searchsorted(self.offsets, idx, side="right") - 1
        pieces = [self.parts[o].batch(np.array([i - self.offsets[o]]), crop, rng, zero_sparse) for i, o in zip(idx, owner)]
        return tuple(torch.cat(column) for column in zip(*pieces))


def open_datasets(datasets: list[Path]) -> tuple[dict, CombinedWindows, CombinedWindows]:
    """Metadata of the first folder, and the train and validation windows of all of them.

    Raises :class:`DataFileError` naming the folder whose windows are not the first one's size,
    or whose prior channel was interpolated another way.
    """
    for folder in datasets:
        if not (folder / "meta.json").is_file():
            raise DataFileError(f"{folder}: no meta.json (not a folder written by sssbathy dataset)")
    metas = [json.loads((folder / "meta.json").read_text()) for folder in datasets]
    for meta in metas:
        meta["prior"] = recorded_prior(meta)  # datasets from before the prior was recorded name none
    for folder, meta in zip(datasets[1:], metas[1:]):
        for key in ("bins", "window_pings"):
            if meta[key] != metas[0][key]:
                raise DataFileError(f"{folder}: {key} = {meta[key]}, but {datasets[0]} has {metas[0][key]}; "
                                    "datasets trained together need the same window size")
        if meta["prior"] != metas[0]["prior"]:
            raise DataFileError(f"{folder}: prior = {meta['prior']}, but {datasets[0]} has {metas[0]['prior']}; "
                                "datasets trained together need the same prior (rebuild one with sssbathy dataset --prior)")
    train_set = CombinedWindows([WindowSet(folder, "train") for folder in datasets])
    val_set = CombinedWindows([WindowSet(folder, "val") for folder in datasets if (folder / "val" / "inputs.npy").is_file()])
    merged = {**metas[0], "lines": [line for meta in metas for line in meta["lines"]],
              "splits": {split: sum(meta["splits"].get(split, 0) for meta in metas) for split in metas[0]["splits"]}}
    return merged, train_set, val_set


def pick_device(name: str) -> torch.device:
    """``auto``: CUDA when available, else CPU."""
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    try:
        return torch.device(name)
    except RuntimeError as error:
        raise ConfigError(f"--device {name!r}: {error}") from error


def evaluate(model: DepthFCN, data: WindowSet | CombinedWindows, settings: TrainSettings, device: torch.device) -> dict[str, float]:
    """Validation NLL and MAE (metres) over up to ``val_windows`` windows (the same ones each epoch)."""
    count = min(len(data), settings.val_windows)
    idx = np.linspace(0, len(data) - 1, count).astype(int) if count else np.zeros(0, int)
    nll_sum, abs_sum, pixels = 0.0, 0.0, 0.0
    model.eval()
    with torch.inference_mode():
        for chunk in np.array_split(idx, max(1, math.ceil(count / settings.batch))):
            if chunk.size == 0:
                continue
            x, y, m = (t.to(device) for t in data.batch(chunk, None, None, settings.zero_sparse))
            mean, scale = model.depth(x)
            valid = m.bool()
            n = float(valid.sum())
            if n == 0:
                continue
            nll_sum += float(laplace_nll(mean, scale, y, m)) * n
            r = torch.from_numpy(data.range_m[chunk]).to(device).view(-1, 1, 1, 1)
            abs_sum += float((torch.abs(mean - y) * r)[valid].sum())
            pixels += n
    model.train()
    return {"nll": nll_sum / max(pixels, 1), "mae_m": abs_sum / max(pixels, 1)}


def score_checkpoint(model: DepthFCN, meta: dict[str, Any], data: WindowSet | CombinedWindows) -> dict[str, float]:
    """Validation NLL and MAE of a saved model on ``data``, with the settings it was trained with (on the CPU)."""
    settings = TrainSettings(**{**meta["training"], "device": "cpu"})
    return evaluate(model, data, settings, torch.device("cpu"))


def initial_weights(model: DepthFCN, path: Path, meta: dict[str, Any], settings: TrainSettings) -> dict[str, Any]:
    """Load ``path`` into ``model`` (widened to the model's width if narrower); return what it was, for the provenance.

    Raises :class:`DataFileError` (naming the file) when the checkpoint cannot start this
    training: another depth of network, output unit, prior (unless the sparse channel is zeroed),
    window, or sparse channel.
    """
    loaded = load_checkpoint(path, bins=int(meta["bins"]))
    start = loaded.model.arch
    if start.blocks != model.arch.blocks or start.output_unit != model.arch.output_unit:
        raise DataFileError(f"{path}: has {start.blocks} residual blocks and output unit {start.output_unit}; "
                            f"this training has {model.arch.blocks} and {model.arch.output_unit}")
    if start.width > model.arch.width:
        raise DataFileError(f"{path}: width {start.width} is wider than --width {model.arch.width} (networks are only widened)")
    zeroed = loaded.meta.get("sparse_channel") == "zeroed"
    if zeroed != settings.zero_sparse:
        raise DataFileError(f"{path}: trained with the sparse channel {'zeroed' if zeroed else 'used'}; "
                            f"this training {'zeroes' if settings.zero_sparse else 'uses'} it")
    # A sidescan-only network never sees the prior (its channel is zeroed), so which one the
    # windows were built with does not matter to it.
    if not zeroed and recorded_prior(loaded.meta) != meta["prior"]:
        raise DataFileError(f"{path}: trained with the {recorded_prior(loaded.meta)} prior, the dataset has the {meta['prior']} one")
    model.load_state_dict(widen(loaded.model, model.arch.width, seed=settings.seed).state_dict())
    history = loaded.meta.get("history") or [{}]
    log.info("starting from %s (width %d -> %d)", path, start.width, model.arch.width)
    return {"file": path.name, "sha256": loaded.sha256, "width": start.width, "epochs": history[-1].get("epoch"),
            "minutes": history[-1].get("minutes"), "provenance": loaded.meta.get("provenance")}


def train(dataset: Path | list[Path], out_dir: Path, settings: TrainSettings, resume: bool = False) -> dict[str, Any]:
    """Train one model into ``out_dir`` (best.pt, last.pt, history.json); return its summary.

    ``dataset`` is one dataset folder or several (their train splits train, their validation
    splits validate, together). Resuming on other folders than before is allowed (new surveys
    join a run); the best validation NLL then restarts, since it was scored on other windows.
    """
    datasets = [dataset] if isinstance(dataset, Path) else list(dataset)
    names = [str(d) for d in datasets]  # as the resume state records them
    torch.manual_seed(settings.seed)
    rng = np.random.default_rng(settings.seed)
    device = pick_device(settings.device)
    meta, train_set, val_set = open_datasets(datasets)
    if len(train_set) == 0:
        raise DataFileError(f"{', '.join(names)}: the train split has no windows")
    crop = min(settings.crop_pings, int(meta["window_pings"]))
    arch = Architecture(width=settings.width, blocks=settings.blocks)
    model = DepthFCN(arch)
    init_record = initial_weights(model, Path(settings.init), meta, settings) if settings.init else None
    model = model.to(device)
    optimiser = torch.optim.AdamW(model.parameters(), lr=settings.lr, weight_decay=settings.weight_decay)
    total_steps = settings.epochs * settings.steps_per_epoch
    started = time.perf_counter()  # set again below once a resumed run's minutes are known

    def cosine(step: int) -> float:
        # The schedule follows the steps only (never the clock), so the same seed, data and budget
        # give the same weights on any machine; --max-minutes stops a run, --resume continues it.
        done = min(step, total_steps) / total_steps
        warmup = min(1.0, (step + 1) / settings.warmup_steps) if settings.warmup_steps else 1.0
        return warmup * 0.5 * (1 + math.cos(math.pi * done))

    schedule = torch.optim.lr_scheduler.LambdaLR(optimiser, cosine)
    out_dir.mkdir(parents=True, exist_ok=True)
    history: list[dict[str, float]] = []
    best = math.inf
    start_epoch = 0
    last = out_dir / "last.pt"
    if resume and last.is_file():
        blob = torch.load(last, map_location="cpu", weights_only=True)
        model.load_state_dict(blob["state_dict"])
        optimiser.load_state_dict(blob["optimiser"])
        schedule.load_state_dict(blob["schedule"])
        state = json.loads(blob["progress"])
        history, best, start_epoch = state["history"], state["best"], state["epoch"]
        if state.get("datasets", names) != names:
            log.warning("%s: resuming on other datasets (%s) than before (%s): the best validation NLL restarts on the new "
                        "validation windows", out_dir, ", ".join(names), ", ".join(state["datasets"]))
            best = math.inf
        # A fresh stream per resume point: re-seeding with the seed alone would replay the very
        # batches and crops of the first epochs.
        rng = np.random.default_rng([settings.seed, start_epoch])
        log.info("resuming %s at epoch %d", out_dir, start_epoch)
    # Minutes count the whole training, across resumes, so max_minutes is a total budget.
    started = time.perf_counter() - (history[-1]["minutes"] * 60.0 if history else 0.0)
    provenance = {"dataset": ", ".join(names), "surveys": sorted({line["survey"] for line in meta["lines"]}),
                  "lines": len(meta["lines"]), "windows": meta["splits"], "sparse_source": meta.get("sparse_source")}
    if init_record:
        provenance["initialised_from"] = init_record
    # ``history`` is the same list throughout, so this metadata follows it epoch by epoch.
    ck_meta = {"bins": meta["bins"], "window_pings": meta["window_pings"], "training": asdict(settings),
               "history": history, "provenance": provenance, "sparse_channel": "zeroed" if settings.zero_sparse else "used",
               "prior": meta["prior"]}
    for epoch in range(start_epoch, settings.epochs):
        losses = []
        bar = progress(range(settings.steps_per_epoch), desc=f"epoch {epoch + 1}/{settings.epochs}", total=settings.steps_per_epoch, unit="step")
        for _ in bar:
            idx = rng.integers(0, len(train_set), settings.batch)
            x, y, m = (t.to(device) for t in train_set.batch(idx, crop, rng, settings.zero_sparse))
            mean, scale = model.depth(x)
            loss = laplace_nll(mean, scale, y, m, beta=settings.beta)
            optimiser.zero_grad(set_to_none=True)
            loss.backward()
            torch.nn.utils.clip_grad_norm_(model.parameters(), 5.0)
            optimiser.step()
            schedule.step()
            losses.append(float(loss.detach()))
            if hasattr(bar, "set_postfix"):
                bar.set_postfix(loss=f"{np.mean(losses[-20:]):.3f}")
        scores = evaluate(model, val_set, settings, device) if len(val_set) else {"nll": float(np.mean(losses)), "mae_m": float("nan")}
        record = {"epoch": epoch + 1, "train_nll": float(np.mean(losses)), "val_nll": scores["nll"], "val_mae_m": scores["mae_m"],
                  "minutes": (time.perf_counter() - started) / 60.0, "datasets": len(datasets)}
        if resume and epoch == start_epoch and start_epoch > 0:
            record["resumed"] = True  # where a longer budget restarted the schedule (marked in the curves)
        history.append(record)
        log.info("epoch %d: train NLL %.4f, val NLL %.4f, val MAE %.3f m", epoch + 1, record["train_nll"], record["val_nll"], record["val_mae_m"])
        if scores["nll"] < best:
            best = scores["nll"]
            save_checkpoint(model.to("cpu"), out_dir / "best.pt", {**ck_meta, "best_epoch": epoch + 1, "best_val_nll": best})
            model.to(device)
        progress_state = json.dumps({"history": history, "best": best, "epoch": epoch + 1, "datasets": names})
        # Written atomically: a run killed while saving must resume from the previous epoch's state.
        with atomic_path(last) as tmp:
            torch.save({"state_dict": {k: v.detach().cpu() for k, v in model.state_dict().items()},
                        "optimiser": optimiser.state_dict(), "schedule": schedule.state_dict(), "progress": progress_state}, tmp)
        with atomic_path(out_dir / "history.json") as tmp:
            tmp.write_text(json.dumps(history, indent=1))
        if settings.max_minutes is not None and (time.perf_counter() - started) / 60.0 > settings.max_minutes:
            log.warning("stopping after epoch %d: time budget of %.0f minutes used", epoch + 1, settings.max_minutes)
            break
    if history:
        # The end of the cosine schedule is often the best depth even when the noisy validation
        # NLL peaked earlier; keep it too, so the weights can be chosen on validation MAE.
        final_meta = {**ck_meta, "best_epoch": history[-1]["epoch"], "best_val_nll": history[-1]["val_nll"], "selection": "final epoch"}
        save_checkpoint(model.to("cpu"), out_dir / "final.pt", final_meta)
        model.to(device)
    return {"out_dir": str(out_dir), "best_val_nll": best, "epochs": len(history), "history": history}
