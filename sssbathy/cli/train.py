"""``sssbathy train DATASET [DATASET...] --out DIR``: train the depth network (or an ensemble)."""

from __future__ import annotations

import json
from pathlib import Path

import click

from sssbathy.errors import ConfigError
from sssbathy.nn.train import TrainSettings, train
from sssbathy.weights import initial_checkpoints


@click.command("train")
@click.argument("datasets", nargs=-1, required=True, type=click.Path(path_type=Path, file_okay=False, exists=True))
@click.option("--out", "out_dir", required=True, type=click.Path(path_type=Path, file_okay=False), help="Folder for checkpoints.")
@click.option("--epochs", default=10, show_default=True)
@click.option("--steps", "steps_per_epoch", default=200, show_default=True, help="Batches per epoch.")
@click.option("--batch", default=8, show_default=True)
@click.option("--crop", "crop_pings", default=128, show_default=True, help="Pings per training crop (all range bins kept).")
@click.option("--lr", default=2e-3, show_default=True)
@click.option("--beta", default=1.0, show_default=True,
              help="beta-NLL weight of the loss (0: the paper's plain Laplace NLL; 1: every pixel pulls the mean equally).")
@click.option("--width", default=16, show_default=True, help="Channels of the first layer (x2, x4 deeper).")
@click.option("--blocks", default=7, show_default=True, help="Residual blocks.")
@click.option("--seed", default=0, show_default=True)
@click.option("--ensemble", default=1, show_default=True, help="Members to train (seeds seed, seed+1, ...): member_0/, member_1/, ...")
@click.option("--zero-sparse", is_flag=True, help="Zero the sparse-depth channel: the sidescan-only variant.")
@click.option("--max-minutes", type=float, default=None, help="Stop each member after the epoch that passes this time (the learning rate follows the "
              "steps, --epochs x --steps, not this; --resume continues a stopped run).")
@click.option("--device", default="auto", show_default=True, help="auto, cpu, cuda, cuda:1 ...")
@click.option("--init", default=None, metavar="FILE|NAME",
              help="Start from this checkpoint, or from the shipped weights NAME ('builtin': member k starts from shipped "
              "member k); widened to --width, keeping what it computes, when narrower. Fine-tuning on a user's own "
              "dataset: docs/network.md, 'Fine-tuning on your own survey'.")
@click.option("--warmup", "warmup_steps", default=0, show_default=True, help="Steps of linear learning-rate warm-up (useful with --init).")
@click.option("--resume", is_flag=True, help="Continue from last.pt in each member's folder.")
def command(datasets: tuple[Path, ...], out_dir: Path, ensemble: int, resume: bool, **options) -> None:
    """Train on DATASETS (folders from `sssbathy dataset`, used together), keeping the best validation NLL per member."""
    base_seed = options.pop("seed")
    try:
        starts = initial_checkpoints(options.pop("init"), ensemble)
    except ConfigError as error:
        raise click.BadParameter(str(error).removeprefix("--init "), param_hint="--init") from error
    for member in range(ensemble):
        start = starts[member]
        settings = TrainSettings(seed=base_seed + member, init=str(start) if start else None, **options)
        folder = out_dir / f"member_{member}" if ensemble > 1 else out_dir
        result = train(list(datasets), folder, settings, resume=resume)
        click.echo(f"{folder}: best validation NLL {result['best_val_nll']:.4f} after {result['epochs']} epochs")
    record = {"datasets": [str(d) for d in datasets], "ensemble": ensemble, "init": [str(s) if s else None for s in starts], **options}
    (out_dir / "train_command.json").write_text(json.dumps(record, indent=1))
