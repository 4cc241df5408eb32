"""Copy trained checkpoints into the package as shipped weights and write their registry.

    python -m benchmarks.register_weights /tmp/sssbathy-weights

Expects ``ensemble/member_*/`` and ``sidescan-only/`` training folders under the folder (as
benchmarks/train_shipped_weights.sh writes). Of each folder's ``best.pt`` (best validation NLL)
and ``final.pt`` (the last epoch; built from ``last.pt`` for older runs) the one with the lower
validation MAE is shipped. Each file's sha256 goes into
sssbathy/weights/registry.json, with the training history and provenance from its metadata.
"""

from __future__ import annotations

import functools
import json
import shutil
import sys
from pathlib import Path

import torch

from sssbathy.nn.checkpoint import load_checkpoint, sha256_of
from sssbathy.nn.train import open_datasets, score_checkpoint
from sssbathy.weights import REGISTRY, WEIGHTS_DIR


def final_checkpoint(folder: Path) -> Path | None:
    """``final.pt`` of a training folder; for runs from before it existed, built from ``last.pt``."""
    final = folder / "final.pt"
    if final.is_file():
        return final
    last, best, history_file = folder / "last.pt", folder / "best.pt", folder / "history.json"
    if not (last.is_file() and best.is_file() and history_file.is_file()):
        return None
    from sssbathy.nn.checkpoint import save_checkpoint
    from sssbathy.nn.model import Architecture, DepthFCN

    meta = load_checkpoint(best).meta
    history = json.loads(history_file.read_text())
    model = DepthFCN(Architecture(**meta["architecture"]))
    model.load_state_dict(torch.load(last, map_location="cpu", weights_only=True)["state_dict"])
    keep = {k: v for k, v in meta.items() if k not in ("format", "format_version", "sssbathy_version", "architecture", "inputs", "output")}
    save_checkpoint(model, final, {**keep, "history": history, "best_epoch": history[-1]["epoch"],
                                   "best_val_nll": history[-1]["val_nll"], "selection": "final epoch"})
    return final


def pick(folder: Path) -> tuple[Path, str, dict[str, float]]:
    """The member's checkpoint with the lower validation MAE: best validation NLL, or the final epoch.

    Both are scored again on the validation windows of the datasets the final epoch trained on
    (a run that was resumed with more surveys validated on other windows before), as
    ``sssbathy train`` scores them; where those folders are gone, the recorded figures decide.
    Returns the path, why it was kept, and each candidate's validation MAE.
    """
    best = folder / "best.pt"
    candidates = [(best, "best validation NLL")]
    final = final_checkpoint(folder)
    if final is not None:
        candidates.append((final, "final epoch"))
    datasets = [Path(d) for d in load_checkpoint(candidates[-1][0]).meta["provenance"]["dataset"].split(", ")]
    val_set = open_datasets(datasets)[2] if all((d / "meta.json").is_file() for d in datasets) else None

    def val_mae(path: Path) -> float:
        loaded = load_checkpoint(path)
        if val_set is not None:
            return score_checkpoint(loaded.model, loaded.meta, val_set)["mae_m"]
        meta = loaded.meta
        return next(h["val_mae_m"] for h in meta["history"] if h["epoch"] == meta["best_epoch"])

    scores = {path.name: val_mae(path) for path, _ in candidates}
    path, why = min(candidates, key=lambda c: scores[c[0].name])
    return path, why, scores


@functools.cache  # read before the registry is rewritten
def shipped_registry() -> dict:
    """The registry as it stands before this run rewrites it."""
    return json.loads(REGISTRY.read_text()) if REGISTRY.is_file() else {}


def registered_member(sha256: str) -> dict | None:
    """The shipped registry's entry for the weights file with this sha256, if any."""
    return next((m for value in shipped_registry().values() for m in value["members"] if m["sha256"] == sha256), None)


@functools.cache  # called for the registry, the curves and the printed table; each call loads checkpoints
def run_history(folder: Path) -> list[dict]:
    """A run's history.json, preceded by the history of the checkpoint it started from (``--init``), if any.

    The run's epochs are numbered on from the epoch of that checkpoint, and its minutes added to
    all the minutes the earlier run took (its epochs after the checkpoint cost time too); the
    first epoch of the run is marked ``started_from``. A folder with only a checkpoint (shipped
    weights copied out to start from) has the history that checkpoint carries, which ends at its
    kept epoch: the earlier run's minutes after that epoch are then not counted.
    """
    own_file = folder / "history.json"
    own = json.loads(own_file.read_text()) if own_file.is_file() else []
    if not own and (folder / "best.pt").is_file():
        # A folder holding only a checkpoint (a copy of shipped weights, say): the history it carries,
        # which ends at its kept epoch.
        own = load_checkpoint(folder / "best.pt").meta.get("history") or []
    command = folder / "train_command.json"
    init = json.loads(command.read_text()).get("init") if command.is_file() else None
    if init and Path(init).resolve().parent == WEIGHTS_DIR.resolve():
        # Registering overwrites the package's files, so the history of the run it started from
        # would be read from the new weights themselves.
        sys.exit(f"{command}: the run started from {init}, a file that registering replaces; "
                 "copy the shipped file out of the package and name the copy as --init")
    if not init or not own or not Path(init).is_file():
        return own
    before = run_history(Path(init).parent)
    start = load_checkpoint(Path(init)).meta
    upto = start.get("best_epoch", before[-1]["epoch"] if before else 0)
    spent = before[-1]["minutes"] if before else 0.0
    joined = [h for h in before if h["epoch"] <= upto]
    for i, h in enumerate(own):
        joined.append({**h, "epoch": h["epoch"] + upto, "minutes": h["minutes"] + spent,
                       **({"started_from": f"width {start['architecture']['width']}, epoch {upto}"} if i == 0 else {})})
    return joined


def entry(folders: list[Path], name: str, description: str, commands: list[str]) -> dict:
    members = []
    for i, folder in enumerate(folders):
        source, why, scores = pick(folder)
        target = WEIGHTS_DIR / f"{name}-{i}.pt"
        shutil.copyfile(source, target)
        unchanged = registered_member(sha256_of(target))
        if unchanged is not None:
            # Weights shipped already (a model not retrained this time): keep their record, which has
            # their whole run; the folder may hold only the checkpoint.
            members.append({**unchanged, "file": target.name})
            continue
        meta = load_checkpoint(target).meta
        history = run_history(source.parent)
        members.append({
            "file": target.name,
            "sha256": sha256_of(target),
            "bytes": target.stat().st_size,
            "best_epoch": meta.get("best_epoch"),
            "best_val_nll": meta.get("best_val_nll"),
            "val_mae_m": [round(h["val_mae_m"], 4) for h in history],
            "minutes": round(history[-1]["minutes"], 1) if history else None,
            "training": meta.get("training"),
            "selected": f"{source.name} ({why}; of best.pt and final.pt, the lower validation MAE)",
            "validation_mae_m": {name: round(value, 4) for name, value in scores.items()},
            "source": str(source.parent),
        })
    first = load_checkpoint(WEIGHTS_DIR / members[0]["file"]).meta
    return {"description": description, "members": members, "architecture": first["architecture"],
            "bins": first["bins"], "window_pings": first["window_pings"], "provenance": first["provenance"],
            "commands": commands}


def plot_curves(registry: dict, path: Path) -> None:
    """Training and validation NLL, and validation MAE, per epoch for every shipped member."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
    for name, value in registry.items():
        for member in value["members"]:
            # The whole run (history.json beside the checkpoint, and the run it started from), not
            # just the epochs up to the best.
            history = run_history(Path(member.get("source", ""))) or load_checkpoint(WEIGHTS_DIR / member["file"]).meta["history"]
            epochs = [h["epoch"] for h in history]
            label = member["file"]
            axes[0].plot(epochs, [h["train_nll"] for h in history], "--", label=f"{label} train")
            axes[0].plot(epochs, [h["val_nll"] for h in history], "-", label=f"{label} val")
            axes[1].plot(epochs, [h["val_mae_m"] for h in history], "-o", ms=3, label=label)
            for h, before in zip(history[1:], history[:-1]):
                # Resumed runs: the schedule restarts there; new datasets change the validation windows.
                if h.get("resumed") or h.get("started_from") or h.get("datasets", 1) != before.get("datasets", 1):
                    why = ("--init" if h.get("started_from") else
                           "more surveys join" if h.get("datasets", 1) != before.get("datasets", 1) else "resumed")
                    for ax in axes:
                        ax.axvline(h["epoch"] - 0.5, color="grey", ls=":", lw=1)
                    axes[1].annotate(why, (h["epoch"] - 0.5, 0.98), xycoords=("data", "axes fraction"), fontsize=6, rotation=90, va="top")
    axes[0].set_xlabel("epoch (100 steps of 8 crops)")
    axes[0].set_ylabel("Laplace NLL (per-range units)")
    axes[1].set_xlabel("epoch")
    axes[1].set_ylabel("validation MAE (m)")
    axes[0].legend(fontsize=6)
    axes[1].legend(fontsize=6)
    fig.suptitle("training of the shipped weights (CPU, benchmarks/train_shipped_weights.sh); kept per run: best.pt or final.pt, the lower val MAE")
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def main() -> None:
    root = Path(sys.argv[1])
    # How the runs were made: ROOT/commands.txt (one command per line) when the training was not
    # the plain two-step default.
    listed = root / "commands.txt"
    commands = ([line for line in listed.read_text().splitlines() if line.strip()] if listed.is_file() else
                ["bash benchmarks/make_training_data.sh /tmp/sssbathy-train",
                 f"bash benchmarks/train_shipped_weights.sh /tmp/sssbathy-train/data {root}"])
    commands.append(f"python -m benchmarks.register_weights {root}")
    registry = {
        "builtin": entry(sorted(p.parent for p in root.glob("ensemble/member_*/best.pt")), "fcn",
                         "ensemble of FCNs trained on domain-randomised simulated surveys (gothenburg and flat-lake presets)", commands),
        "builtin-sidescan-only": entry([root / "sidescan-only"], "fcn-sidescan-only",
                                       "the same FCN trained with the sparse-depth channel zeroed (the no-sparse ablation)", commands),
    }
    REGISTRY.write_text(json.dumps(registry, indent=1) + "\n")
    plot_curves(registry, Path(__file__).resolve().parents[1] / "docs" / "figures" / "training_curves.png")
    # The table docs/network.md shows, printed rather than typed.
    print("| weights | file | sha256 (first 12) | epochs trained | minutes | kept | kept epoch | val MAE best.pt (m) | val MAE final.pt (m) |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for name, value in registry.items():
        for m in value["members"]:
            scores = m["validation_mae_m"]
            print(f"| {name} | {m['file']} | {m['sha256'][:12]} | {len(m['val_mae_m'])} | "
                  f"{m['minutes'] if m['minutes'] is not None else float('nan'):.0f} | {m['selected'].split(' (')[0]} | {m['best_epoch']} | "
                  f"{scores.get('best.pt', float('nan')):.3f} | {scores.get('final.pt', float('nan')):.3f} |")


if __name__ == "__main__":
    main()
