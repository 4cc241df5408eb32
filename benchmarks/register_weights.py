"""Copy trained checkpoints into the package as shipped weights and write their registry.

    python benchmarks/register_weights.py /tmp/sssbathy-weights

Expects ``ensemble/member_*/best.pt`` and ``sidescan-only/best.pt`` under the folder (as
benchmarks/train_shipped_weights.sh writes). Each file's sha256 goes into
sssbathy/weights/registry.json, with the training history and provenance from its metadata.
"""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

from sssbathy.nn.checkpoint import load_checkpoint, sha256_of
from sssbathy.weights import REGISTRY, WEIGHTS_DIR


def entry(files: list[Path], name: str, description: str) -> dict:
    members = []
    for i, source in enumerate(files):
        target = WEIGHTS_DIR / f"{name}-{i}.pt"
        shutil.copyfile(source, target)
        meta = load_checkpoint(target).meta
        members.append({
            "file": target.name,
            "sha256": sha256_of(target),
            "bytes": target.stat().st_size,
            "best_epoch": meta.get("best_epoch"),
            "best_val_nll": meta.get("best_val_nll"),
            "val_mae_m": [round(h["val_mae_m"], 4) for h in meta.get("history", [])],
            "minutes": round(meta["history"][-1]["minutes"], 1) if meta.get("history") else None,
            "training": meta.get("training"),
        })
    first = load_checkpoint(WEIGHTS_DIR / members[0]["file"]).meta
    return {"description": description, "members": members, "architecture": first["architecture"],
            "bins": first["bins"], "window_pings": first["window_pings"], "provenance": first["provenance"],
            "commands": ["bash benchmarks/make_training_data.sh /tmp/sssbathy-train",
                         "bash benchmarks/train_shipped_weights.sh /tmp/sssbathy-train/data /tmp/sssbathy-weights",
                         "python benchmarks/register_weights.py /tmp/sssbathy-weights"]}


def main() -> None:
    root = Path(sys.argv[1])
    registry = {
        "builtin": entry(sorted(root.glob("ensemble/member_*/best.pt")), "fcn",
                         "ensemble of FCNs trained on domain-randomised simulated surveys (gothenburg and flat-lake presets)"),
        "builtin-sidescan-only": entry([root / "sidescan-only" / "best.pt"], "fcn-sidescan-only",
                                       "the same FCN trained with the sparse-depth channel zeroed (the no-sparse ablation)"),
    }
    REGISTRY.write_text(json.dumps(registry, indent=1) + "\n")
    for name, value in registry.items():
        print(name, [m["file"] for m in value["members"]], [m["sha256"][:12] for m in value["members"]])


if __name__ == "__main__":
    main()
