"""The inputs the fuzzers found bugs with (corpus.json), replayed: each is now refused in one line naming
the file, or (``expect: ok``) read and run as the valid data it is."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests.fuzz import mutations as m
from tests.fuzz import targets as t

CORPUS = json.loads((Path(__file__).parent / "corpus.json").read_text())


@pytest.mark.parametrize("entry", CORPUS, ids=[entry["signature"][:40] for entry in CORPUS])
def test_a_found_input_is_refused_in_one_line(entry: dict, tmp_path: Path) -> None:
    recipe = [m.from_record(record) for record in entry["recipe"]]
    if entry["target"] in ("xtf", "run"):
        path = tmp_path / "found.xtf"
        path.write_bytes(m.apply_all(t.EXAMPLE_XTF.read_bytes(), recipe))
        outcome = (t.read_xtf if entry["target"] == "xtf" else t.run_xtf)(path)
    elif entry["target"] == "npz":
        arrays = t.npz_arrays(t.example_npz(tmp_path / "example.npz"))
        for mutation in recipe:
            arrays = mutation.apply(arrays)
        path = tmp_path / "found.npz"
        t.write_npz(arrays, path)
        outcome = t.read_npz(path)
    elif entry["target"] == "pipeline":
        text = t.EXAMPLE_PIPELINE.read_text()
        for mutation in recipe:
            text = mutation.apply(text)
        path = t.pipeline_folder(tmp_path)
        path.write_bytes(m.encode_text(text))
        outcome = t.load_pipeline_file(path)
    else:
        meta, state = t.checkpoint_parts(t.example_checkpoint())
        for mutation in recipe:
            meta, state = mutation.apply(meta, state)
        path = tmp_path / "found.pt"
        t.write_checkpoint(meta, state, path)
        outcome = t.load_weights(path)
    expected = entry.get("expect", "refused")
    assert outcome.status == expected, f"{entry['signature']}: {outcome}"
    if expected == "refused":
        assert str(path) in outcome.message and "\n" not in outcome.message
