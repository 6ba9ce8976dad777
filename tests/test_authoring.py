"""Authoring gaps closed (issue 27): a novelty may fix or free a body (`static`), repaint it
(`color`), move a location or region, or add one; each checked, applied to the world only, and
run on both backends (the library's `fixed_cover` and `moved_mark`)."""

from __future__ import annotations

import pytest

import cpsdsl
from cpsdsl import catalog
from cpsdsl.diagnostics import LangError
from cpsdsl.model import Location, Placement, Region
from conftest import ROOT

pytestmark = pytest.mark.unit

HEAD = """scenario s
use kitchen
robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5
location loc_a = (0.50, 0.00)
region tray = (0.40, 0.10) .. (0.60, 0.30)
entity cup   : container cylinder(r=0.035, h=0.08)  static  friction 1.0  at loc_a  color blue
entity cover : lid       box(0.09, 0.07, 0.02)      mass 0.5  friction 0.5  on cup  color green
goal not at(cover, loc_a)
"""


def world(changes: str, novelty: str = "n"):
    model = cpsdsl.loads(HEAD + f'novelty {novelty} "x" {{\n{changes}\n}}\n', name=str(ROOT / "scenarios" / "s.cps"))
    return model, model.world(novelty)


def errors(changes: str) -> list[str]:
    with pytest.raises(LangError) as e:
        world(changes)
    return [d.message for d in e.value.diagnostics]


def test_a_novelty_fixes_frees_and_repaints_a_body_in_its_world_only():
    model, w = world("cover.static = true\ncover.color = red\ncup.static = false\ncup.mass = 0.4")
    cover, cup = (next(e for e in w.entities if e.name == n) for n in ("cover", "cup"))
    assert cover.static and cover.color == catalog.COLORS["red"] and not cup.static and cup.mass == 0.4
    original = {e.name: e for e in model.entities}
    assert not original["cover"].static and original["cup"].static and original["cover"].color == catalog.COLORS["green"]


@pytest.mark.parametrize("changes, words", [
    ("cover.static = 3", "`cover.static` is set to a word"),
    ("cover.static = maybe", "`cover.static` is set to a word"),
    ("cover.color = purplish", "`cover.color` is set to a word"),
    ("cover.color *= 2", "`cover.color` is set to a word"),
    ("cup.static = false", "frees `cup` (static = false), which was declared static, without giving it a mass"),
])
def test_what_a_novelty_cannot_set_is_a_located_error(changes, words):
    assert any(words in m for m in errors(changes)), errors(changes)


def test_a_novelty_moves_a_region_and_a_location_and_adds_one():
    model, w = world("region tray = (0.40, -0.30) .. (0.60, -0.10)\nlocation loc_a = (0.50, 0.20)\n"
                     "location loc_z = (0.45, 0.20)")
    assert w.regions == (Region("tray", 0.40, -0.30, 0.60, -0.10),)
    assert w.locations == (Location("loc_a", 0.50, 0.20), Location("loc_z", 0.45, 0.20))
    cup = next(e for e in w.entities if e.name == "cup")
    assert cup.placement == Placement("xy", x=0.50, y=0.00)  # the mark moved, not the cup standing on it
    assert model.locations == (Location("loc_a", 0.50, 0.00),) and model.regions[0].y0 == 0.10
    _, problem = cpsdsl.compile(model, "n")
    assert "loc_z - location" in problem  # a new place is an object of the novel world


@pytest.mark.parametrize("changes, words", [
    ("location tray = (0.1, 0.1)", "novelty sets location `tray`, but that name is a region"),
    ("region loc_a = (0.1, 0.1) .. (0.2, 0.2)", "novelty sets region `loc_a`, but that name is a location"),
    ("location cover = (0.3, 0.3)", "novelty sets location `cover`, but that name is an entity"),
    ("region r2 = (0.5, 0.5) .. (0.4, 0.6)", "region `r2` is empty or inverted"),
    ("location far = (9.0, 0.0)", "9 m is outside the workspace"),
])
def test_a_place_a_novelty_cannot_set_is_a_located_error(changes, words):
    assert any(words in m for m in errors(changes)), errors(changes)


RULES = ROOT / "scenarios" / "kitchen.rules.yaml"


@pytest.mark.integration
def test_the_library_worlds_run_as_they_say_in_the_symbolic_world(tmp_path):
    fixed = cpsdsl.load(ROOT / "scenarios" / "fixed_cover.cps")
    summary = cpsdsl.run(fixed, "fixed", out=tmp_path / "fixed", backend="symbolic", rules=RULES)
    assert not summary["solved"] and summary["end"] == "no candidates left to explore"
    moved = cpsdsl.load(ROOT / "scenarios" / "moved_mark.cps")
    summary = cpsdsl.run(moved, "repainted_mark", out=tmp_path / "moved", backend="symbolic", rules=RULES)
    assert summary["solved"] and summary["noe"] == 0 and summary["episodes"] == 1
    plan = (tmp_path / "moved" / "plans" / "episode-001.plan").read_text()
    assert plan.startswith("; cost = 0")  # nothing to do: the goal holds as the world is seen
