"""Meta-tests: every built-in stage honours the stage contract, and the docs match the code."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from sssbathy.registry import StageRegistry, default_registry
from sssbathy.stage_docs import plain_text, stages_markdown
from sssbathy.stages.base import ROLE_PREFIX

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def registry() -> StageRegistry:
    reg = StageRegistry()
    reg.load_entry_points()
    return reg


def test_every_stage_has_summary_role_and_documented_options(registry: StageRegistry) -> None:
    for name in registry.names():
        cls = registry.get(name)
        assert cls.summary(), f"{name} has no docstring summary"
        assert name.split(".")[0] == ROLE_PREFIX[cls.role]
        assert cls.Options.model_config.get("extra") == "forbid", f"{name} options accept unknown keys"
        for option, info in cls.Options.model_fields.items():
            assert info.description, f"{name}.{option} has no description"
            extra = info.json_schema_extra
            assert isinstance(extra, dict) and "unit" in extra, f"{name}.{option} declares no unit"


def test_stage_reference_is_up_to_date(registry: StageRegistry) -> None:
    current = (ROOT / "docs" / "stages.md").read_text()
    assert current == stages_markdown(registry), "docs/stages.md is stale: run `sssbathy stages --markdown > docs/stages.md`"


def test_stage_descriptions_for_the_terminal_have_no_sphinx_markup() -> None:
    assert plain_text("see :func:`water_column` and :class:`~sssbathy.products.FusedGrid`, ``x``") == \
        "see water_column and FusedGrid, x"
    registry = default_registry()
    for name in registry.names():
        text = plain_text(registry.get(name).description())
        assert "``" not in text and not re.search(r":[a-z]+:`", text), name
