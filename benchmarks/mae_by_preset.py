"""Per-pixel MAE of checkpoints on the gothenburg-like and the flat-lake windows apart.

    python -m benchmarks.mae_by_preset old-0.pt sssbathy/weights/fcn-0.pt ...
    SSSBATHY_DATASETS=dataA,data2A,data3A,data4A,data5A,data6A python -m benchmarks.mae_by_preset ...

Every third validation and test window of the training datasets (the four of DATA below, or the
folders under /tmp/sssbathy-train that SSSBATHY_DATASETS names), split by the preset of the survey
each window's line comes from (the survey name's prefix, goth or lake).
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import numpy as np
import torch

from sssbathy.nn.checkpoint import load_checkpoint
from sssbathy.nn.train import WindowSet, predict

DATA = [Path(f"/tmp/sssbathy-train/{name}")
        for name in os.environ.get("SSSBATHY_DATASETS", "dataA,data2A,data3A,data4A").split(",")]


def main() -> None:
    models = {path: load_checkpoint(Path(path)).model for path in sys.argv[1:]}
    sums: dict[tuple[str, str], list[float]] = {}
    for folder in DATA:
        meta = json.loads((folder / "meta.json").read_text())
        for split in ("val", "test"):
            windows = WindowSet(folder, split)
            index = json.loads((folder / split / "index.json").read_text())
            kinds = np.array([meta["lines"][item["line"]]["survey"][:4] for item in index])
            for kind in ("goth", "lake"):
                idx = np.where(kinds == kind)[0][::3]
                for chunk in np.array_split(idx, max(1, len(idx) // 8)):
                    if chunk.size == 0:
                        continue
                    x, y, mask = windows.batch(chunk, None, None, False)
                    r = torch.from_numpy(windows.range_m[chunk]).view(-1, 1, 1, 1)
                    with torch.inference_mode():
                        for path, model in models.items():
                            mean, _ = predict(model, x)
                            err = (torch.abs(mean - y) * r)[mask.bool()]
                            total = sums.setdefault((kind, path), [0.0, 0.0])
                            total[0] += float(err.sum())
                            total[1] += float(err.numel())
    for (kind, path), (err_sum, pixels) in sorted(sums.items()):
        print(f"{kind} {path}: MAE {err_sum / pixels:.4f} m over {int(pixels)} pixels")


if __name__ == "__main__":
    main()
