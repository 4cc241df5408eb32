"""sssbathy train --init: from a checkpoint file or from the shipped weights, member by member."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from click.testing import CliRunner

from sssbathy.cli.main import cli
from sssbathy.nn.checkpoint import load_checkpoint
from sssbathy.sim.settings import resolve_settings
from sssbathy.sim.simulate import simulate_survey
from sssbathy.weights import builtin_members


@pytest.fixture(scope="module")
def dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A dataset cut as the shipped weights were (256 bins, 256-ping windows)."""
    root = tmp_path_factory.mktemp("finetune")
    settings, _ = resolve_settings("tiny", {"lines": 2, "crossing_lines": 1}, seed=12)
    simulate_survey(settings, root / "survey", seed=12)
    result = CliRunner().invoke(cli, ["-q", "dataset", "--survey", str(root / "survey"), "--out", str(root / "data"),
                                      "--split", "2,1,0"])
    assert result.exit_code == 0, result.output
    return root / "data"


def test_init_builtin_starts_each_member_from_its_shipped_member(dataset: Path, tmp_path: Path) -> None:
    out = tmp_path / "mine"
    result = CliRunner().invoke(cli, ["-q", "train", str(dataset), "--out", str(out), "--init", "builtin", "--ensemble", "2",
                                      "--epochs", "1", "--steps", "2", "--batch", "2", "--crop", "32", "--warmup", "2"])
    assert result.exit_code == 0, result.output
    shipped = builtin_members("builtin")
    for k in range(2):
        meta = load_checkpoint(out / f"member_{k}" / "best.pt").meta
        assert meta["provenance"]["initialised_from"]["sha256"] == shipped[k][1]
    assert json.loads((out / "train_command.json").read_text())["init"] == [str(shipped[0][0]), str(shipped[1][0])]


def test_init_that_is_neither_a_file_nor_shipped_weights_is_refused(dataset: Path, tmp_path: Path) -> None:
    result = CliRunner().invoke(cli, ["train", str(dataset), "--out", str(tmp_path / "x"), "--init", "bultin"])
    assert result.exit_code == 2
    assert "bultin: no such checkpoint file, and no shipped weights of that name (shipped: builtin" in result.output
