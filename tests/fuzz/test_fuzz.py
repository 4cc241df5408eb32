"""Property: a mutated XTF, npz, pipeline or checkpoint is read, or refused with one line naming the file.

Never a traceback, and an XTF file read without error keeps or counts every ping it holds
(targets.py). The examples are mutations of the shipped example files (mutations.py); the long
run of the same checks is ``python -m benchmarks.fuzz``.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.fuzz import mutations as m
from tests.fuzz import targets as t

XTF = t.EXAMPLE_XTF.read_bytes()
PACKETS = t.packet_starts(XTF)


@st.composite
def xtf_mutation(draw) -> m.ByteMutation:
    """A byte mutation, mostly in a packet's ping and channel headers (where changed values still parse)."""
    if draw(st.booleans()):
        position = draw(st.sampled_from(PACKETS)) + draw(st.integers(0, 256 + 2 * 64 - 1))
    else:
        position = draw(st.integers(0, len(XTF) - 1))
    kind = draw(st.sampled_from(m.BYTE_KINDS))
    return m.ByteMutation(kind, position / len(XTF), draw(st.integers(0, 4095)))


@pytest.fixture(scope="module")
def work() -> Path:
    with tempfile.TemporaryDirectory() as folder:
        yield Path(folder)


def _assert_clean(outcome: t.Outcome, path: Path) -> None:
    assert outcome.status in ("ok", "refused")
    if outcome.status == "refused":
        assert str(path) in outcome.message or path.name in outcome.message, outcome.message


@given(mutations=st.lists(xtf_mutation(), min_size=1, max_size=4))
def test_a_mutated_xtf_is_read_or_refused(work: Path, mutations: list[m.ByteMutation]) -> None:
    path = work / "mutated.xtf"
    path.write_bytes(m.apply_all(XTF, mutations))
    _assert_clean(t.read_xtf(path), path)


@settings(max_examples=25)
@given(mutations=st.lists(xtf_mutation(), min_size=1, max_size=2))
def test_a_mutated_xtf_runs_or_is_refused(work: Path, mutations: list[m.ByteMutation]) -> None:
    """A whole run (flat-seabed estimator): the pings it used or counted as dropped are all the file's."""
    folder = work / "run"
    folder.mkdir(exist_ok=True)
    path = folder / "mutated.xtf"
    path.write_bytes(m.apply_all(XTF, mutations))
    _assert_clean(t.run_xtf(path), path)


@given(mutations=st.lists(st.builds(m.ArrayMutation, st.sampled_from(m.ARRAY_KINDS), st.integers(0, 63),
                                    st.floats(0, 0.999), st.integers(0, 63)), min_size=1, max_size=3))
def test_a_mutated_npz_is_read_or_refused(work: Path, mutations: list[m.ArrayMutation]) -> None:
    arrays = t.npz_arrays(t.example_npz(work / "example.npz"))
    for mutation in mutations:
        arrays = mutation.apply(arrays)
    path = work / "mutated.npz"
    t.write_npz(arrays, path)
    _assert_clean(t.read_npz(path), path)


@given(mutations=st.lists(st.builds(m.TextMutation, st.sampled_from(("scalar", "scalar", "drop", "repeat", "indent", "bytes")),
                                    st.integers(0, 63), st.integers(0, 7), st.integers(0, 255)), min_size=1, max_size=3))
def test_a_mutated_pipeline_is_validated_or_refused(work: Path, mutations: list[m.TextMutation]) -> None:
    text = t.EXAMPLE_PIPELINE.read_text()
    for mutation in mutations:
        text = mutation.apply(text)
    path = t.pipeline_folder(work / "pipeline")
    path.write_bytes(m.encode_text(text))
    outcome = t.load_pipeline_file(path)
    assert outcome.status in ("ok", "refused")


@given(mutations=st.lists(st.builds(m.MetaMutation, st.sampled_from(m.META_KINDS), st.integers(0, 255), st.integers(0, 63)),
                          min_size=1, max_size=3))
def test_a_mutated_checkpoint_is_loaded_or_refused(work: Path, mutations: list[m.MetaMutation]) -> None:
    meta, state = t.checkpoint_parts(t.example_checkpoint())
    for mutation in mutations:
        meta, state = mutation.apply(meta, state)
    path = work / "mutated.pt"
    t.write_checkpoint(meta, state, path)
    _assert_clean(t.load_weights(path), path)
