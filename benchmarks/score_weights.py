"""Validation MAE of checkpoints on the validation windows of dataset folders, as `sssbathy train` scores them.

    python -m benchmarks.score_weights --data /tmp/sssbathy-train/data --data /tmp/sssbathy-train/data2 \
        sssbathy/weights/fcn-0.pt sssbathy/weights/fcn-1.pt sssbathy/weights/fcn-2.pt

Compares weights trained on different datasets on the same windows (e.g. the previous shipped
weights, `git show REV:sssbathy/weights/fcn-0.pt > old-0.pt`, against the current ones). A
checkpoint trained with another prior than the windows' (sssbathy.nn.inputs.PRIORS) is not scored:
score it on a dataset of the same lines built with its prior (sssbathy dataset --prior).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from sssbathy.nn.checkpoint import load_checkpoint
from sssbathy.nn.inputs import recorded_prior
from sssbathy.nn.train import open_datasets, score_checkpoint


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoints", nargs="+", type=Path)
    parser.add_argument("--data", type=Path, action="append", required=True, help="a dataset folder; repeatable")
    args = parser.parse_args()
    meta, _, val_set = open_datasets(args.data)
    for path in args.checkpoints:
        loaded = load_checkpoint(path)
        trained_with = recorded_prior(loaded.meta)
        if loaded.meta.get("sparse_channel") != "zeroed" and trained_with != meta["prior"]:
            print(f"{path}: trained with the {trained_with} prior, the windows have the {meta['prior']} one; not scored")
            continue
        score = score_checkpoint(loaded.model, loaded.meta, val_set)
        scored = min(len(val_set), loaded.meta["training"]["val_windows"])
        print(f"{path}: validation MAE {score['mae_m']:.3f} m, NLL {score['nll']:.3f} ({scored} of {len(val_set)} windows)")


if __name__ == "__main__":
    main()
