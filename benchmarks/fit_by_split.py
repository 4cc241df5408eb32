"""MAE and NLL of checkpoints on the train, validation and test windows of the training datasets.

    python -m benchmarks.fit_by_split sssbathy/weights/fcn-0.pt [more.pt ...]

A model that fits its training windows no better than unseen ones is short of capacity rather
than of data (docs/network.md, "Widening"). Scores 128 windows per split, spread evenly, of the
four datasets the shipped weights trained on (DATA below), as `sssbathy train` scores validation.
"""

from __future__ import annotations

import sys
from pathlib import Path

from sssbathy.nn.checkpoint import load_checkpoint
from sssbathy.nn.train import CombinedWindows, WindowSet, score_checkpoint

DATA = [Path(f"/tmp/sssbathy-train/{name}") for name in ("dataA", "data2A", "data3A", "data4A")]


def main() -> None:
    for split in ("train", "val", "test"):
        windows = CombinedWindows([WindowSet(folder, split) for folder in DATA])
        for path in sys.argv[1:]:
            loaded = load_checkpoint(Path(path))
            loaded.meta["training"]["val_windows"] = 128
            score = score_checkpoint(loaded.model, loaded.meta, windows)
            print(f"{split:<5} {path}: MAE {score['mae_m']:.3f} m, NLL {score['nll']:.3f}")


if __name__ == "__main__":
    main()
