"""bench/scaling.py's scenarios (issue 25): the burner with N distractors is a file a user could
have written, clean under the strict checker (every distractor within the arm's reach, none
overlapping), with N more entities and the same goal and novelty."""

from __future__ import annotations

import importlib.util

import pytest

from cpsdsl import load

from conftest import ROOT

pytestmark = pytest.mark.unit


def _scaling():
    spec = importlib.util.spec_from_file_location("scaling", ROOT / "bench" / "scaling.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_distractor_scenarios_check_strictly_and_add_only_entities(tmp_path):
    files = _scaling().write_scenarios([0, 5, 20], tmp_path)  # SystemExit with the diagnostics otherwise
    burner = load(ROOT / "scenarios" / "burner.cps")
    for n, path in zip((0, 5, 20), files):
        model = load(path)
        assert model.name == f"burner_d{n}" and len(model.entities) == len(burner.entities) + n
        assert model.problem == burner.problem and [v.name for v in model.novelties] == ["needs_button"]
    kinds = {e.type for e in load(files[-1]).entities[len(burner.entities):]}
    assert kinds == {"item", "button", "container"}
