"""The pipeline document's pydantic models: defaults, shorthands, and every problem in one pass."""

from __future__ import annotations

from sssbathy.fusers.accumulator import MAX_GRID_CELLS
from sssbathy.pipeline.document import read_document

MINIMAL = {"version": 1, "reader": "readers.npz", "writers": ["writers.geotiff"]}


def test_defaults_and_shorthands() -> None:
    document, problems = read_document(MINIMAL)
    assert problems == [] and document is not None
    assert (document.reader.type, document.estimator.type, document.fuser.type) == ("readers.npz", "estimators.flat", "fusers.weighted")
    assert document.sparse_depth.type == "sparse.altimeter" and document.writers[0].options == {}
    assert (document.grid.resolution_m, document.grid.aoi, document.grid.max_cells) == (0.5, None, MAX_GRID_CELLS)
    assert document.crs == "auto" and document.survey_check == "blend" and document.execution.executor == "auto"


def test_yaml_spellings() -> None:
    """YAML reads ``off`` as false, ``4e9`` as a string and an EPSG code as a number."""
    document, problems = read_document({**MINIMAL, "survey_check": False, "grid": {"max_cells": "4e9"}, "crs": 32633})
    assert problems == [] and document is not None
    assert (document.survey_check, document.grid.max_cells, document.crs) == ("off", 4_000_000_000, "32633")


def test_every_problem_in_one_pass_and_the_rest_still_read() -> None:
    data = {**MINIMAL, "version": 2, "grid": {"resolution_m": -1, "resolutin": 1}, "survey_check": "maybe",
            "estimator": {"type": "estimators.fcn", "opts": {}}, "colour": "blue"}
    document, problems = read_document(data)
    assert dict(problems) == {
        ("version",): "unsupported pipeline version 2; this sssbathy reads version 1",
        ("grid", "resolution_m"): "must be a positive number of metres, got -1",
        ("grid", "resolutin"): "unknown grid option (did you mean 'resolution_m'?)",
        ("survey_check",): "must be one of blend, report, off, got 'maybe'",
        ("estimator", "opts"): "unknown key (did you mean 'options'?); a stage has 'type' and 'options'",
        ("colour",): "unknown key; expected one of version, crs, reader, sparse_depth, estimator, fuser, grid, "
                     "survey_check, execution, writers",
    }
    # The keys with problems fall back to their defaults; the reader and writers are still there to check.
    assert document is not None and document.grid.resolution_m == 0.5 and document.reader.type == "readers.npz"


def test_without_reader_or_writers_there_is_no_document() -> None:
    document, problems = read_document({"version": 1, "writers": []})
    assert document is None
    assert dict(problems) == {(): "missing 'reader' stage", ("writers",): "'writers' must be a non-empty list of writer stages"}


def test_a_key_that_is_not_a_name_is_a_problem_and_the_rest_still_read() -> None:
    # YAML reads `~: 3` as the key None and `7: x` as the key 7 (found by the fuzz run, input 9769 of seed 3).
    document, problems = read_document({**MINIMAL, None: 3, 7: "x"})
    assert problems == [((), "a key must be a name, got None"), ((), "a key must be a name, got 7")]
    assert document is not None and document.reader.type == "readers.npz"
