"""Checkpoint loading: bad metadata is one error line naming the file and the field, never a traceback."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import torch

from sssbathy.errors import DataFileError
from sssbathy.nn.checkpoint import load_checkpoint
from sssbathy.weights import builtin_members


def _tampered(tmp_path: Path, change) -> Path:
    blob = torch.load(builtin_members("builtin")[0][0], map_location="cpu", weights_only=True)
    meta = json.loads(blob["meta"])
    change(meta)
    blob["meta"] = json.dumps(meta)
    path = tmp_path / "member.pt"
    torch.save(blob, path)
    return path


@pytest.mark.parametrize("change, message", [
    (lambda m: m.pop("bins"), "checkpoint metadata bins: Field required"),
    (lambda m: m.update(bins=10**12), "checkpoint metadata bins: Input should be less than or equal to 8192"),
    (lambda m: m.update(window_pings=-256), "checkpoint metadata window_pings: Input should be greater than or equal to 4"),
    (lambda m: m.update(bins="many"), "checkpoint metadata bins: Input should be a valid integer"),
    (lambda m: m["architecture"].update(width=10**9), "checkpoint metadata architecture.width: Input should be less"),
    (lambda m: m["architecture"].update(colour="blue"), "checkpoint metadata architecture.colour: Extra inputs"),
])
def test_bad_metadata_is_one_line(tmp_path: Path, change, message: str) -> None:
    path = _tampered(tmp_path, change)
    with pytest.raises(DataFileError) as info:
        load_checkpoint(path)
    assert str(info.value).startswith(f"{path}: ") and message in str(info.value) and "\n" not in str(info.value)


def test_numbers_as_text_and_unknown_provenance_keys_are_accepted(tmp_path: Path) -> None:
    path = _tampered(tmp_path, lambda m: m.update(bins="256", notes={"who": "a surveyor"}))
    loaded = load_checkpoint(path)
    assert loaded.meta["bins"] == 256 and loaded.meta["notes"] == {"who": "a surveyor"}


def test_a_saved_checkpoint_is_checked_against_the_sha256_recorded_beside_it(tmp_path: Path) -> None:
    import hashlib

    from sssbathy.nn.checkpoint import save_checkpoint
    from sssbathy.nn.model import Architecture, DepthFCN

    path = tmp_path / "best.pt"
    digest = save_checkpoint(DepthFCN(Architecture(width=4, blocks=1)), path, {"bins": 64, "window_pings": 64})
    record = tmp_path / "best.pt.sha256"
    assert record.read_text() == f"{digest}  best.pt\n" and digest == hashlib.sha256(path.read_bytes()).hexdigest()
    assert load_checkpoint(path).sha256 == digest
    # Changed after saving (a bit flipped, another file copied over it): refused, one line.
    original = path.read_bytes()
    data = bytearray(original)
    data[-100] ^= 1
    path.write_bytes(bytes(data))
    with pytest.raises(DataFileError, match=r"best.pt: weights sha256 .* does not match .* recorded beside it \(best.pt.sha256\)"):
        load_checkpoint(path)
    path.write_bytes(original)
    record.write_text("not a digest\n")
    with pytest.raises(DataFileError, match="best.pt.sha256: not a sha256 record"):
        load_checkpoint(path)
    record.unlink()  # no record (a checkpoint from elsewhere): nothing to check it against
    assert load_checkpoint(path).sha256 == digest
