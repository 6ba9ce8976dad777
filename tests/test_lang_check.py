"""The checker: every construct checked into the Model; `use` resolution; the doc cannot drift."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from cpsdsl import catalog
from cpsdsl import model as m
from cpsdsl.lang import LangError, load
from cpsdsl.lang.check import library, search_dirs
from conftest import ROOT

pytestmark = pytest.mark.unit

DOMAINS = ROOT / "domains"
SCENARIOS = sorted((ROOT / "scenarios").glob("*.cps"))

# A small world on the kitchen domain; tests append to it.
HEAD = """scenario s
use kitchen
location loc_a = (0.5, 0.0)
location loc_c = (0.45, -0.2)
entity cup    : container cylinder(r=0.035, h=0.08) mass 1.0 at loc_a
entity cover  : lid box(0.09, 0.09, 0.02) mass 0.3 on cup
entity burner : heater plate(0.12, 0.12) static at loc_c
entity r_btn  : button button(0.06) static at (0.62, -0.3)
"""


@pytest.fixture(autouse=True)
def _no_cpsdsl_path(monkeypatch):
    """A CPSDSL_PATH in the caller's environment must not change what these tests resolve."""
    monkeypatch.delenv("CPSDSL_PATH", raising=False)


def with_kitchen(tmp_path: Path) -> Path:
    shutil.copytree(DOMAINS, tmp_path / "domains", dirs_exist_ok=True)
    return tmp_path


def scenario(tmp_path: Path, text: str, name: str = "s.cps") -> m.Model:
    with_kitchen(tmp_path)
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return load(p)


def kitchen_scenario(tmp_path: Path, extra: str = "", goal: str = "goal cooking(cup)") -> m.Model:
    return scenario(tmp_path, HEAD + extra + "\n" + goal + "\n")


def domain_scenario(tmp_path: Path, domain: str, world: str = "") -> m.Model:
    """A module `d` written for the test, and a scenario using it (or, without a world, the module alone)."""
    (tmp_path / "d.cpsd").write_text("domain d\n" + domain, encoding="utf-8")
    if not world:
        return load(tmp_path / "d.cpsd")
    p = tmp_path / "s.cps"
    p.write_text("scenario s\nuse d\n" + world, encoding="utf-8")
    return load(p)


def messages(exc: LangError) -> list[str]:
    return [d.message for d in exc.diagnostics]


# ---- the shipped files ---------------------------------------------------------------


@pytest.mark.integration
@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_shipped_scenarios_check_clean(path):
    model = load(path)
    own = {"tall_block": "blocks", "sideways_crate": "crates", "crate_short_push": "crates",
           "anchored_crate": "crates", "sideways_lever": "gadgets", "reversed_lever": "gadgets",
           "far_switch": "gadgets", "far_lever": "gadgets", "icy_patch": "crates", "crates_by_walls": "walls",
           "crates_by_walls_control": "walls", "crate_newly_close": "walls", "ajar_drawers": "drawers",
           "gummed_drawer": "drawers", "sagging_drawers": "drawers", "crate_in_lane": "pads", "crate_aside": "pads"}  # scenarios with a domain module of their own, beside them
    expected = "workshop" if path.stem.startswith("workshop_") else own.get(path.stem, "kitchen")
    assert model.name == path.stem and model.domain == expected
    if model.domain == "blocks":
        assert [(a.name, a.controller.skill) for a in model.actions] == [("push", "push")]
    elif model.domain == "crates":  # a push, and a motion for a search to shape (issue 23)
        assert [(a.name, a.controller.skill) for a in model.actions] == [("slide", "push"), ("stroke", "motion")]
    elif model.domain == "walls":  # a push over two objects: a crate and the wall it slides along (issue 22)
        assert [(a.name, a.controller.skill, len(a.params)) for a in model.actions] == [("slide", "push", 3)]
    elif model.domain == "drawers":  # two pulls of one drawer: a little ajar, then out (issue 22's fluent)
        assert [(a.name, a.controller.skill) for a in model.actions] == [("look_in", "pull"), ("pull_out", "pull")]
    elif model.domain == "gadgets":  # a known controller per mechanism, a motion, and the motion with a tool
        assert [(a.name, a.controller.skill) for a in model.actions] == [
            ("throw_lever", "pull"), ("press_switch", "press"), ("stroke", "motion"), ("poke", "motion_with"),
            ("sweep", "motion_with")]
    elif model.domain == "pads":  # a push that clears a lane, and a pick-and-place (issue 23's `rest` part)
        assert [(a.name, a.controller.skill) for a in model.actions] == [("push", "push"), ("put_on", "pick_place")]
    elif model.domain == "kitchen":
        assert [a.name for a in model.actions] == [
            "push", "uncover_obj", "shake", "prep_food", "put_on_burner", "cover_obj", "cook"]
        # push and shake are parameterisable (Table III), the other five are not
        assert {a.name for a in model.actions if a.parameterisable} == {"push", "shake"}
    else:  # every workshop action operates a mechanism with a parameterised skill
        assert [(a.name, a.controller.skill) for a in model.actions] == [
            ("open_drawer", "pull"), ("open_door", "pull"), ("throw_lever", "pull"), ("turn_on", "turn"),
            ("press_switch", "press")]
    for a in model.actions:
        if a.parameterisable:
            assert [p.name for p in a.controller.params] == list(catalog.SKILLS[a.controller.skill].params)
            for p in a.controller.params:
                assert p.kind == "continuous" and p.lower < p.upper and p.lower <= p.default <= p.upper
    assert len(model.novelties) == 1 and model.default_novelty() == model.novelties[0].name
    assert model.problem.goal


def test_shipped_goals_and_novelty_kinds():
    heavy, light, burner = (load(ROOT / "scenarios" / f"{s}.cps") for s in ("heavy_cover", "light_cover", "burner"))
    assert heavy.problem.goal == (m.Literal("at", ("cover", "loc_a"), False),)
    assert light.problem.goal == burner.problem.goal == (m.Literal("cooking", ("cup",), True),)
    heavier = heavy.novelties[0].changes
    assert m.SetProperty("cover", "mass", 6.0) in heavier
    assert all(isinstance(c, m.SetProperty) and c.entity == "cover" for c in light.novelties[0].changes)
    (redef,) = burner.novelties[0].changes
    assert redef == m.Redefine("powered", m.GLatched(m.GPred("pressed", (m.Const("r_btn"),))))
    assert {e.name for e in burner.entities} >= {"l_btn", "r_btn", "burner"}


def test_domain_module_checks_on_its_own():
    model = load(DOMAINS / "kitchen.cpsd")
    assert model.name == model.domain == "kitchen"
    assert model.entities == () and model.problem.goal == ()
    assert len(model.predicates) == 11 and len(model.actions) == 7  # lid_of included


# ---- types ----------------------------------------------------------------------------------------


def test_types_with_inheritance(tmp_path):
    model = domain_scenario(
        tmp_path,
        "type item\ntype container : item\ntype pot : container\ntype lid : item\n"
        "predicate full(c: container) := visible(c)\n",
        "location l = (0.5, 0)\nentity p : pot box(0.1, 0.1, 0.1) at l\ngoal full(p)\n",
    )
    assert {(t.name, t.parent) for t in model.types} == {
        ("item", "object"), ("container", "item"), ("pot", "container"), ("lid", "item")}
    assert model.type_chain("pot") == ("pot", "container", "item", "object")
    assert model.is_subtype("pot", "item") and not model.is_subtype("lid", "container")
    # a subtype is accepted where its ancestor is expected
    assert model.problem.goal == (m.Literal("full", ("p",)),)
    assert model.objects() == {"l": "location", "p": "pot"}
    assert model.objects_of("item") == ("p",)


def test_types_declared_after_use_are_known(tmp_path):
    model = domain_scenario(tmp_path, "type b : a\ntype a\n")
    assert {(t.name, t.parent) for t in model.types} == {("a", "object"), ("b", "a")}


# ---- predicates: every relation and measure ----------------------------------------------------


RELATION_CASES = {
    "near": ("near(o, l, 0.05)", m.GRel("near", (m.Var("o"), m.Var("l"), m.Num(0.05)))),
    "resting_on": ("resting_on(o, table)", m.GRel("resting_on", (m.Var("o"), m.Const("table")))),
    "above": ("above(o, cup)", m.GRel("above", (m.Var("o"), m.Const("cup")))),
    "touching": ("touching(o, robot)", m.GRel("touching", (m.Var("o"), m.Const("robot")))),
    "inside": ("inside(o, ws)", m.GRel("inside", (m.Var("o"), m.Const("ws")))),
    "within_reach": ("within_reach(o)", m.GRel("within_reach", (m.Var("o"),))),
    "visible": ("visible(o)", m.GRel("visible", (m.Var("o"),))),
    "lifted": ("lifted(o, 0.03)", m.GRel("lifted", (m.Var("o"), m.Num(0.03)))),
    "moved": ("moved(o, 0.02)", m.GRel("moved", (m.Var("o"), m.Num(0.02)))),
    "colored": ("colored(o, red)", m.GRel("colored", (m.Var("o"), m.Str("red")))),
    "shaped": ("shaped(o, cylinder)", m.GRel("shaped", (m.Var("o"), m.Str("cylinder")))),
    "typed": ("typed(o, item)", m.GRel("typed", (m.Var("o"), m.Str("item")))),
}


def test_relation_cases_cover_the_catalog():
    assert set(RELATION_CASES) == set(catalog.RELATIONS)


@pytest.mark.parametrize("rel", sorted(RELATION_CASES))
def test_each_builtin_relation_checks(tmp_path, rel):
    text, expected = RELATION_CASES[rel]
    model = domain_scenario(
        tmp_path,
        f"type item\npredicate p(o: item, l: location) := {text}\n",
        "location l = (0.5, 0)\nregion ws = (0.2, -0.4) .. (0.9, 0.4)\n"
        "entity cup : item box(0.1, 0.1, 0.1) at l\ngoal p(cup, l)\n",
    )
    assert model.predicate("p").grounding == expected
    assert model.predicate("p").params == (m.Param("o", "item"), m.Param("l", "location"))


def test_support_words_and_region_or_entity_arguments(tmp_path):
    model = domain_scenario(
        tmp_path,
        "type item\npredicate fallen(o: item) := resting_on(o, floor) or inside(o, cup) or touching(o, cup)\n",
        "location l = (0.5, 0)\nentity cup : item box(0.1, 0.1, 0.1) at l\ngoal not fallen(cup)\n",
    )
    assert model.predicate("fallen").grounding == m.GOr((
        m.GRel("resting_on", (m.Var("o"), m.Const("floor"))),
        m.GRel("inside", (m.Var("o"), m.Const("cup"))),
        m.GRel("touching", (m.Var("o"), m.Const("cup"))),
    ))


@pytest.mark.parametrize("op", catalog.COMPARISONS)
@pytest.mark.parametrize(
    "measure, args, terms",
    [
        ("joint", "o, plunger", (m.Var("o"), m.Str("plunger"))),
        ("distance", "o, l", (m.Var("o"), m.Var("l"))),
        ("height", "o", (m.Var("o"),)),
        ("position_x", "o", (m.Var("o"),)),
        ("position_y", "o", (m.Var("o"),)),
        ("opening", "o, slide", (m.Var("o"), m.Str("slide"))),
        ("size_x", "o", (m.Var("o"),)),
        ("size_y", "o", (m.Var("o"),)),
        ("size_z", "o", (m.Var("o"),)),
    ],
)
def test_each_measure_and_comparison_checks(tmp_path, measure, args, terms, op):
    model = domain_scenario(
        tmp_path,
        f"type item\npredicate p(o: item, l: location) := {measure}({args}) {op} 0.25\n",
    )
    assert model.predicate("p").grounding == m.GCompare(measure, terms, op, 0.25)


def test_measure_cases_cover_the_catalog():
    assert {"joint", "distance", "height", "opening", "position_x", "position_y", "size_x", "size_y",
            "size_z"} == set(catalog.MEASURES)


def test_connectives_quantifiers_and_latched(tmp_path):
    model = domain_scenario(
        tmp_path,
        "type item\ntype lid : item\n"
        "predicate covered(o: item) := exists k: lid . resting_on(k, o)\n"
        "predicate all_still(o: item) := forall x: item . not moved(x, 0.01)\n"
        "predicate shaken(o: item) := latched lifted(o, 0.03)\n"
        "predicate ready(o: item) := latched (shaken(o) and not covered(o)) or false\n"
        "predicate odd(o: item) := not exists k: lid . resting_on(k, o) and true\n",
    )
    p = model.predicate
    assert p("covered").grounding == m.GExists(m.Param("k", "lid"), m.GRel("resting_on", (m.Var("k"), m.Var("o"))))
    assert p("all_still").grounding == m.GForall(
        m.Param("x", "item"), m.GNot(m.GRel("moved", (m.Var("x"), m.Num(0.01)))))
    assert p("shaken").grounding == m.GLatched(m.GRel("lifted", (m.Var("o"), m.Num(0.03))))
    assert p("ready").grounding == m.GOr((
        m.GLatched(m.GAnd((m.GPred("shaken", (m.Var("o"),)), m.GNot(m.GPred("covered", (m.Var("o"),)))))),
        m.GFalse(),
    ))
    assert p("odd").grounding == m.GNot(m.GExists(m.Param("k", "lid"), m.GAnd((
        m.GRel("resting_on", (m.Var("k"), m.Var("o"))), m.GTrue()))))


def test_grounding_may_name_scenario_objects(tmp_path):
    model = kitchen_scenario(tmp_path)
    assert model.predicate("at").grounding.args[1] == m.Var("l")
    # a scenario's novelty may name its entities as constants (r_btn here)
    model = kitchen_scenario(tmp_path, 'novelty n "d" { redefine powered(h: heater) := latched pressed(r_btn) }')
    assert model.novelties[0].changes[0].grounding == m.GLatched(m.GPred("pressed", (m.Const("r_btn"),)))


def test_predicate_use_accepts_sub_and_supertypes(tmp_path):
    model = domain_scenario(
        tmp_path,
        "type item\ntype container : item\n"
        "predicate held(o: item) := touching(o, robot)\n"
        "predicate full(c: container) := visible(c)\n"
        "predicate both(c: container, o: item) := held(c) and full(o)\n",
    )
    assert model.predicate("both").grounding == m.GAnd((m.GPred("held", (m.Var("c"),)), m.GPred("full", (m.Var("o"),))))


# ---- actions and controllers -----------------------------------------------------------------------


def test_action_with_continuous_specs_units_and_literals(tmp_path):
    model = domain_scenario(
        tmp_path,
        "type item\npredicate here(o: item, l: location) := near(o, l, 0.05)\n"
        "predicate gone(o: item) := not visible(o)\n"
        "action shove(o: item, from: location)\n"
        "  controller push(target = o) {\n"
        "    rate = 0.07 m/s in [0.01, 1.5]\n"
        "    orientation = 0.5 rad in [0, 3.14]\n"
        "    movement_magnitude = 13 cm in [1, 30]\n"
        "  }\n"
        "  pre here(o, from) and not gone(o)\n"
        "  eff not here(o, from) and gone(o)\n",
    )
    a = model.action("shove")
    assert a.params == (m.Param("o", "item"), m.Param("from", "location"))
    assert a.pre == (m.Literal("here", ("o", "from")), m.Literal("gone", ("o",), False))
    assert a.eff == (m.Literal("here", ("o", "from"), False), m.Literal("gone", ("o",)))
    assert a.controller == m.Controller("push", (("target", "o"),), (
        m.ParamSpec("rate", "continuous", 0.07, 0.01, 1.5, "m/s"),
        m.ParamSpec("orientation", "continuous", 0.5, 0.0, 3.14, "rad"),
        m.ParamSpec("movement_magnitude", "continuous", 13.0, 1.0, 30.0, "cm"),
    ))
    assert a.parameterisable and a.controller.defaults() == {"rate": 0.07, "orientation": 0.5, "movement_magnitude": 13.0}


def test_every_unit_is_accepted_for_its_dimension(tmp_path, monkeypatch):
    # a test skill with one parameter per dimension (the built-in skills use speed, angle, length)
    dims = sorted({dim for _, dim in catalog.UNITS.values()})
    monkeypatch.setitem(catalog.SKILLS, "probe", catalog.SkillSig((), {d: d for d in dims}, "test skill"))
    actions = "".join(
        f"action a{i}()\n  controller probe {{ {dim} = 2 {unit} in [1, 3] }}\n"
        for i, (unit, (_, dim)) in enumerate(catalog.UNITS.items())
    )
    model = domain_scenario(tmp_path, actions)
    got = {a.controller.params[0].unit for a in model.actions}
    assert got == set(catalog.UNITS)


def test_a_spec_without_unit_is_accepted(tmp_path):
    model = domain_scenario(tmp_path, "type item\naction a(o: item) controller shake(target = o) { rate = 0.07 in [0.01, 1.5] }\n")
    assert model.action("a").controller.params == (m.ParamSpec("rate", "continuous", 0.07, 0.01, 1.5, None),)


def test_discrete_specs_for_a_choice_parameter(tmp_path, monkeypatch):
    monkeypatch.setitem(catalog.SKILLS, "grip", catalog.SkillSig(("target",), {"mode": "choice"}, "test skill"))
    model = domain_scenario(
        tmp_path, "type item\naction g(o: item) controller grip(target = o) { mode = power of {pinch, power, hook} }\n")
    spec = model.action("g").controller.spec("mode")
    assert spec == m.ParamSpec("mode", "discrete", "power", choices=("pinch", "power", "hook"))
    assert model.action("g").parameterisable


def test_discrete_spec_for_a_numeric_parameter_is_refused(tmp_path):
    with pytest.raises(LangError) as e:
        domain_scenario(tmp_path, "type item\naction a(o: item) controller shake(target = o) { orientation = top of {side, top} }\n")
    assert messages(e.value) == ["`orientation` of skill `shake` is an angle, not a choice of words"]


def test_non_parameterisable_actions(tmp_path):
    model = domain_scenario(
        tmp_path,
        "type item\npredicate done(o: item) := true\n"
        "action finish(o: item) controller wait eff done(o)\n"
        "action place(o: item, s: item) controller pick_place(object = o, onto = s)\n"
        "action open(o: item) controller uncover(container = o) pre done(o)\n",
    )
    assert not any(a.parameterisable for a in model.actions)
    assert model.action("finish").controller == m.Controller("wait")
    assert model.action("place").controller.roles == (("object", "o"), ("onto", "s"))
    assert model.action("open").pre == (m.Literal("done", ("o",)),) and model.action("open").eff == ()


def test_every_skill_with_its_roles(tmp_path):
    actions = []
    for name, sig in catalog.SKILLS.items():
        params = ", ".join(f"p{i}: item" for i in range(len(sig.roles)))
        roles = ", ".join(f"{r} = p{i}" for i, r in enumerate(sig.roles))
        actions.append(f"action do_{name}({params}) controller {name}({roles})\n")
    model = domain_scenario(tmp_path, "type item\n" + "".join(actions))
    for name, sig in catalog.SKILLS.items():
        assert [r for r, _ in model.action(f"do_{name}").controller.roles] == list(sig.roles)


# ---- the world ---------------------------------------------------------------------------------------


def test_robot_table_locations_regions(tmp_path):
    model = kitchen_scenario(
        tmp_path,
        "robot panda at (0.1, -0.2)\ntable at (0.4, 0.1) size (0.6, 0.8) height 0.7 friction 0.3\n"
        "region ws = (0.2, -0.4) .. (0.9, 0.4)\n",
    )
    assert model.robot == m.Robot("panda", 0.1, -0.2)
    assert model.table == m.Table(0.4, 0.1, 0.6, 0.8, 0.7, 0.3)
    assert model.locations == (m.Location("loc_a", 0.5, 0.0), m.Location("loc_c", 0.45, -0.2))
    assert model.regions == (m.Region("ws", 0.2, -0.4, 0.9, 0.4),)


def test_defaults_without_robot_and_table(tmp_path):
    model = kitchen_scenario(tmp_path)
    assert model.robot == m.Robot("panda") and model.table == m.Table()


def test_entities_with_every_property_and_placement(tmp_path):
    model = kitchen_scenario(
        tmp_path,
        "entity a : item box(0.1, 0.2, 0.3) mass 2 friction 0.8 restitution 0.4 color (0.1, 0.2, 0.3) at (0.3, 0.1)\n"
        "entity b : item cylinder(h=0.1, r=0.2) color (0.1, 0.2, 0.3, 0.4) on a\n".replace("h=0.1, r=0.2", "r=0.2, h=0.1")
        + "location loc_e = (0.3, -0.3)\nentity c : item button(s=0.05) static color purple at loc_e\n",
    )
    a, b, c = model.entity("a"), model.entity("b"), model.entity("c")
    assert a.shape == m.Shape("box", (("sx", 0.1), ("sy", 0.2), ("sz", 0.3)))
    assert (a.mass, a.friction, a.restitution, a.color, a.static) == (2.0, 0.8, 0.4, (0.1, 0.2, 0.3, 1.0), False)
    assert a.placement == m.Placement("xy", x=0.3, y=0.1)
    assert b.shape == m.Shape("cylinder", (("r", 0.2), ("h", 0.1)))
    assert b.color == (0.1, 0.2, 0.3, 0.4) and b.placement == m.Placement("on", "a")
    assert (b.mass, b.friction, b.restitution) == (m.Entity.mass, m.Entity.friction, m.Entity.restitution)
    assert c.static and c.color == catalog.COLORS["purple"] and c.placement == m.Placement("location", "loc_e")
    assert model.entity("cover").placement == m.Placement("on", "cup")
    assert model.entity("burner").shape == m.Shape("plate", (("sx", 0.12), ("sy", 0.12)))


@pytest.mark.parametrize("colour", sorted(catalog.COLORS))
def test_every_named_colour(tmp_path, colour):
    model = kitchen_scenario(tmp_path, f"entity x : item box(0.1, 0.1, 0.1) color {colour} at (0.3, 0.2)")
    assert model.entity("x").color == catalog.COLORS[colour]


def test_entities_may_stand_on_entities_declared_later(tmp_path):
    model = kitchen_scenario(tmp_path, "entity top : item box(0.1, 0.1, 0.1) on base\nentity base : item box(0.2, 0.2, 0.1) at (0.3, 0.2)")
    assert model.entity("top").placement == m.Placement("on", "base")


# ---- init and goal ---------------------------------------------------------------------------------------


def test_init_facts_and_goal_with_negation(tmp_path):
    model = kitchen_scenario(
        tmp_path, "init shaken(cup), pressed(r_btn)\ninit is_visible(cover)",
        goal="goal cooking(cup) and not at(cover, loc_a) and not covered(cup)")
    assert model.problem.init == (m.Fact("shaken", ("cup",)), m.Fact("pressed", ("r_btn",)), m.Fact("is_visible", ("cover",)))
    assert model.problem.goal == (
        m.Literal("cooking", ("cup",)), m.Literal("at", ("cover", "loc_a"), False), m.Literal("covered", ("cup",), False))


# ---- novelties and jitter --------------------------------------------------------------------------------------


NOVELTY = """
novelty everything "every kind of change" {
  cover.mass = 6.0
  cup.friction *= 0.5
  cup.restitution = 0.3
  add entity weight : item box(0.05, 0.05, 0.05) mass 2.0 on cover
  add entity pebble : item box(0.01, 0.01, 0.01) on weight
  remove r_btn
  redefine powered(h: heater) := latched touching(weight, robot)
  controller push.rate = 2.5
  controller shake.movement_magnitude *= 0.5
}
novelty second "a second one" { cover.friction = 2 }
"""


def test_novelty_with_every_change_kind(tmp_path):
    model = kitchen_scenario(tmp_path, NOVELTY)
    assert [n.name for n in model.novelties] == ["everything", "second"]
    assert model.default_novelty() == "everything"
    nov = model.get_novelty("everything")
    assert nov.description == "every kind of change"
    kinds = [type(c).__name__ for c in nov.changes]
    assert kinds == ["SetProperty", "SetProperty", "SetProperty", "AddEntity", "AddEntity", "RemoveEntity",
                     "Redefine", "ControllerChange", "ControllerChange"]
    assert nov.changes[0] == m.SetProperty("cover", "mass", 6.0, False)
    assert nov.changes[1] == m.SetProperty("cup", "friction", 0.5, True)
    assert nov.changes[5] == m.RemoveEntity("r_btn")
    assert nov.changes[6] == m.Redefine("powered", m.GLatched(m.GRel("touching", (m.Const("weight"), m.Const("robot")))))
    assert nov.changes[7:] == (m.ControllerChange("push", "rate", 2.5, False),
                               m.ControllerChange("shake", "movement_magnitude", 0.5, True))


def test_world_applies_a_novelty_and_the_agent_keeps_the_original(tmp_path):
    model = kitchen_scenario(tmp_path, NOVELTY)
    world = model.world("everything")
    assert world.novelty == "everything" and model.novelty is None
    assert world.entity("cover").mass == 6.0 and model.entity("cover").mass == 0.3
    assert world.entity("cup").friction == pytest.approx(model.entity("cup").friction * 0.5)
    assert world.entity("cup").restitution == 0.3
    names = {e.name for e in world.entities}
    assert {"weight", "pebble"} <= names and "r_btn" not in names
    assert "r_btn" in {e.name for e in model.entities} and "weight" not in {e.name for e in model.entities}
    assert world.predicate("powered").grounding != model.predicate("powered").grounding == m.GTrue()
    assert world.controller_changes == (m.ControllerChange("push", "rate", 2.5), m.ControllerChange("shake", "movement_magnitude", 0.5, True))
    # the actions (the agent's knowledge) are the same in both
    assert world.actions == model.actions and model.world(None) is model
    assert model.world("second").entity("cover").friction == 2.0


def test_jitter(tmp_path):
    model = kitchen_scenario(tmp_path, "jitter cup.x +- 0.01\njitter cup.y +- 0.02\njitter cover.mass +- 10 %\njitter cover.friction +- 0.2")
    assert model.jitter == (m.Jitter("cup", "x", 0.01), m.Jitter("cup", "y", 0.02),
                            m.Jitter("cover", "mass", pytest.approx(0.1)), m.Jitter("cover", "friction", 0.2))


# ---- `use` resolution ----------------------------------------------------------------------------------------


MINI = "domain {name}\ntype {name}_thing\n"


def _module(folder: Path, name: str, body: str = "") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    p = folder / f"{name}.cpsd"
    p.write_text(MINI.format(name=name) + body, encoding="utf-8")
    return p


def _user(folder: Path, *uses: str) -> Path:
    """A scenario in `folder` using `uses`; its goal comes from a helper module beside it."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "goal_helper.cpsd").write_text("domain goal_helper\npredicate yes() := true\n", encoding="utf-8")
    p = folder / "s.cps"
    p.write_text("scenario s\nuse goal_helper\n" + "".join(f"use {u}\n" for u in uses) + "goal yes()\n",
                 encoding="utf-8")
    return p


def _types(model) -> set[str]:
    return {t.name for t in model.types}


def test_use_from_the_scenario_folder(tmp_path):
    _module(tmp_path, "here")
    assert "here_thing" in _types(load(_user(tmp_path, "here")))


def test_use_from_domains_next_to_the_scenario(tmp_path):
    _module(tmp_path / "domains", "next")
    assert "next_thing" in _types(load(_user(tmp_path, "next")))


def test_use_from_domains_above_the_scenario(tmp_path):
    _module(tmp_path / "domains", "above")
    assert "above_thing" in _types(load(_user(tmp_path / "a" / "b" / "c", "above")))


def test_use_from_path_option(tmp_path):
    _module(tmp_path / "lib", "extra")
    with pytest.raises(LangError):
        load(_user(tmp_path / "work", "extra"))
    model = load(_user(tmp_path / "work", "extra"), (str(tmp_path / "lib"),))
    assert "extra_thing" in _types(model)


def test_use_from_cpsdsl_path(tmp_path, monkeypatch):
    _module(tmp_path / "lib1", "one")
    _module(tmp_path / "lib2", "two")
    monkeypatch.setenv("CPSDSL_PATH", os.pathsep.join([str(tmp_path / "lib1"), str(tmp_path / "lib2")]))
    model = load(_user(tmp_path / "work", "one", "two"))
    assert {"one_thing", "two_thing"} <= _types(model)


def test_resolution_order(tmp_path, monkeypatch):
    # the same module name in every place: the scenario's folder wins, then domains/ (nearest first),
    # then --path, then CPSDSL_PATH
    work = tmp_path / "proj" / "work"
    places = {"folder": work, "domains": work / "domains", "above": tmp_path / "proj" / "domains",
              "path": tmp_path / "p", "env": tmp_path / "e"}
    for tag, folder in places.items():
        _module(folder, "dup", f"type from_{tag}\n")
    monkeypatch.setenv("CPSDSL_PATH", str(places["env"]))
    scen = _user(work, "dup")
    order = []
    for tag in places:
        model = load(scen, (str(places["path"]),))
        (winner,) = [t for t in _types(model) if t.startswith("from_")]
        order.append(winner[len("from_"):])
        (places[winner[len("from_"):]] / "dup.cpsd").unlink()
    assert order == ["folder", "domains", "above", "path", "env"]
    dirs = search_dirs(scen, (str(places["path"]),))
    assert dirs[0] == work.resolve() and dirs[1] == work.resolve() / "domains"
    assert dirs[-3:] == [places["path"], places["env"], library()]


@pytest.mark.integration
def test_path_option_through_the_cli(tmp_path):
    _module(tmp_path / "lib", "extra")
    scen = _user(tmp_path / "work", "extra")
    env = {k: v for k, v in os.environ.items() if k != "CPSDSL_PATH"}
    run = lambda *a: subprocess.run([sys.executable, "-m", "cpsdsl", "check", str(scen), *a],
                                    capture_output=True, text=True, timeout=60, env=env)
    bad, good = run(), run("--path", str(tmp_path / "lib"))
    assert bad.returncode == 1 and "no domain module `extra`" in bad.stderr
    assert good.returncode == 0, good.stderr
    assert good.stdout.startswith(f"{scen}: ok")


def test_modules_use_modules_diamond_loaded_once(tmp_path):
    _module(tmp_path, "base")
    _module(tmp_path, "left", "use base\ntype l : base_thing\n")
    _module(tmp_path, "right", "use base\ntype r : base_thing\n")
    model = load(_user(tmp_path, "left", "right"))
    assert {"base_thing", "left_thing", "right_thing", "l", "r"} <= _types(model)


def test_import_cycle_is_diagnosed(tmp_path):
    _module(tmp_path, "a", "use b\n")
    _module(tmp_path, "b", "use a\n")
    with pytest.raises(LangError) as e:
        load(_user(tmp_path, "a"))
    assert messages(e.value) == ["import cycle: a -> b -> a"]


def test_missing_module_is_diagnosed(tmp_path):
    with pytest.raises(LangError) as e:
        load(_user(tmp_path, "nowhere"))
    assert messages(e.value) == ["no domain module `nowhere`"]


# ---- the language reference cannot drift from the catalogue ----------------------------------------------------


def test_every_catalog_name_is_documented():
    doc = (ROOT / "docs" / "language.md").read_text(encoding="utf-8")
    prose = re.sub(r"```.*?```", "", doc, flags=re.S)  # the tables and text, not the examples
    code = set(re.findall(r"`([^`\n]+)`", prose))  # every name must appear as `code`
    words = set(re.findall(r"[A-Za-z_/]+", " ".join(code)))
    missing = []
    for table in (catalog.RELATIONS, catalog.MEASURES, catalog.SKILLS, catalog.UNITS, catalog.SHAPES, catalog.COLORS):
        missing += [name for name in table if name not in code and name not in words]
    for sig in catalog.SKILLS.values():
        missing += [r for r in sig.roles if r not in words] + [p for p in sig.params if p not in words]
    assert missing == [], f"docs/language.md does not mention: {missing}"


def test_documented_thresholds_match_the_code():
    from cpsdsl import relations

    doc = (ROOT / "docs" / "language.md").read_text(encoding="utf-8")
    for name in ("REACH_M", "ON_TABLE_TOL_M", "ABOVE_TOL_M"):
        value = getattr(relations, name)
        assert re.search(rf"`{name}`[^\n|]*\|\s*`?{re.escape(repr(value))}`?", doc), f"{name} = {value} not in the doc's table"
    for name in ("PLATE_THICKNESS_M", "BUTTON_PROTRUSION_M"):
        assert re.search(rf"`{name}`[^\n|]*\|\s*`?{re.escape(repr(getattr(catalog, name)))}`?", doc), name
    assert re.search(rf"`WAIT_S`[^\n|]*\|\s*{re.escape(repr(catalog.WAIT_S))} s", doc)
    for name in ("BUTTON_HOUSING_RATIO", "BUTTON_PLUNGER_RATIO"):
        assert f"`{name}` = {getattr(catalog, name)!r}" in doc, name


@pytest.mark.integration
def test_the_docs_complete_example_works(tmp_path):
    from cpsdsl.pddl.compile import compile_model
    from cpsdsl.pddl.planner import plan

    doc = (ROOT / "docs" / "language.md").read_text(encoding="utf-8")
    blocks = dict(re.findall(r"```\n# ((?:domains|scenarios)/toy\.cpsd?)\n(.*?)```", doc, re.S))
    assert set(blocks) == {"domains/toy.cpsd", "scenarios/toy.cps"}
    for name, text in blocks.items():
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text(text, encoding="utf-8")
    model = load(tmp_path / "scenarios" / "toy.cps")
    domain, problem = compile_model(model, model.default_novelty())
    for fact in ("(at box1 loc_a)", "(at cap loc_a)", "(covered box1)"):
        assert f"    {fact}\n" in problem
    assert [str(s) for s in plan(domain, problem).steps] == ["push(cap, loc_a)"]


def test_the_docs_examples_parse():
    from cpsdsl.lang.parse import parse_text

    doc = (ROOT / "docs" / "language.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```\n(.*?)```", doc, re.S)
    examples = [b for b in blocks if not re.search(r"\b[A-Z]{3,}\b", b) and ": error:" not in b]
    assert len(examples) >= 10
    for b in examples:
        _, diags = parse_text(b, "doc")
        assert diags == [], (b, [d.render(b) for d in diags])


@pytest.mark.integration
def test_reading_pddl_loads_no_scenario_language():
    """The diagnostics are a leaf: the PDDL reader gets them without the checker or the scenario grammar."""
    code = ("import sys, cpsdsl.pddl.read\n"
            "loaded = sorted(m for m in sys.modules if m.startswith('cpsdsl.lang'))\n"
            "assert not loaded, loaded")
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT)


def test_the_checker_runs_its_phases_in_order():
    from cpsdsl.lang import check

    names = [f"{p.__module__.rsplit('.', 1)[-1]}.{p.__name__}" for p in check.PHASES]
    assert names == ["loader.check_modules", "types.check_types", "types.declare_predicates",
                     "world.check_places", "world.check_entities", "groundings.check_groundings",
                     "actions.check_actions", "world.check_problem", "novelties.check_novelties",
                     "groundings.check_evaluation_cost", "layout.check_layout"]


def test_walk_visits_a_grounding_in_source_order():
    g = m.GAnd((m.GNot(m.GRel("a", ())), m.GExists(m.Param("x", "t"), m.GOr((m.GPred("b", ()), m.GLatched(m.GTrue()))))))
    kinds = [type(n).__name__ for n in m.walk(g)]
    assert kinds == ["GAnd", "GNot", "GRel", "GExists", "GOr", "GPred", "GLatched", "GTrue"]
    assert m.children(m.GRel("a", ())) == ()


def _table(doc: str, header: str) -> list[list[str]]:
    """The body rows of the Markdown table whose header row starts with `header`, as cells
    (a cell that continues the row above, empty in column 1, is kept as it is)."""
    lines = doc.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(header))
    rows = []
    for line in lines[start + 2:]:
        if not line.startswith("|"):
            break
        rows.append([c.strip() for c in line.strip().strip("|").split("|")])
    return rows


def _codes(cell: str) -> list[str]:
    return re.findall(r"`([^`]+)`", cell)


def _number(text: str) -> float:
    return float(text.replace("−", "-"))


def test_the_language_reference_tables_match_the_catalogue_cell_by_cell():
    """Names, their order, arguments, units, roles, parameters and their dimensions, sizes and
    their defaults, joints and their kinds, axes and limits: each table of docs/language.md is a
    view of the catalogue, so a change to one without the other fails here (issue 26)."""
    import math

    doc = (ROOT / "docs" / "language.md").read_text(encoding="utf-8")
    relations = _table(doc, "| relation | arguments |")
    assert [_codes(r[0])[0] for r in relations] == list(catalog.RELATIONS)
    for name, args, _, example in relations:
        rel = catalog.RELATIONS[name.strip("`")]
        assert len(args.strip("()").split(",")) == len(rel.args), name
        assert _codes(example) == [rel.example], name
    margins = [n for r in _table(doc, "| relation | margin |") for n in _codes(r[0])]
    assert sorted(margins) == sorted(catalog.RELATIONS)
    measures = _table(doc, "| measure | arguments |")
    assert [_codes(r[0])[0] for r in measures] == list(catalog.MEASURES)
    for name, args, unit, _, example in measures:
        me = catalog.MEASURES[name.strip("`")]
        assert len(args.strip("()").split(",")) == len(me.args) and unit == me.unit, name
        assert _codes(example) == [me.example], name
    skills = _table(doc, "| skill | roles |")
    assert [_codes(r[0])[0] for r in skills] == list(catalog.SKILLS)
    for name, roles, params, _ in skills:
        sig = catalog.SKILLS[name.strip("`")]
        assert tuple(_codes(roles)) == sig.roles and (roles == "none") == (not sig.roles), name
        documented = {}
        for group in re.findall(r"((?:`\w+`(?:, )?)+) \((\w+)\)", params):
            documented |= dict.fromkeys(_codes(group[0]), group[1])
        assert documented == sig.params and (params == "none") == (not sig.params), name
    shapes = _table(doc, "| shape | sizes |")
    assert [_codes(r[0])[0] for r in shapes] == list(catalog.SHAPES)
    for name, sizes, _ in shapes:
        shape = catalog.SHAPES[name.strip("`")]
        if shape.file:
            continue
        assert tuple(_codes(sizes)) == shape.dims, name
        defaults = re.search(r"\(([\d., ]+)\)", sizes)
        assert (tuple(map(float, defaults.group(1).split(","))) if defaults else ()) == shape.defaults, name
    joints = _table(doc, "| shape | joint | kind |")
    with_joints = [(n, s) for n, s in catalog.SHAPES.items() if s.joints]
    assert [(_codes(r[0])[0], _codes(r[1])[0]) for r in joints] == [(n, j.name) for n, s in with_joints
                                                                        for j in s.joints]
    for row in joints:
        joint = next(j for j in catalog.SHAPES[row[0].strip("`")].joints if j.name == row[1].strip("`"))
        assert row[2] == joint.kind and tuple(a.strip() for a in row[3].split(",")) == joint.axes, row
        lo, hi, unit = re.fullmatch(r"\[(\S+), (\S+)\] (m|deg)", row[4]).groups()
        scale = math.radians(1) if unit == "deg" else 1.0
        assert math.isclose(_number(lo) * scale, joint.lower, abs_tol=1e-12), row
        assert math.isclose(_number(hi) * scale, joint.upper, abs_tol=1e-12), row
        for cell, value in zip(row[5:9], (joint.friction, joint.damping, joint.spring, joint.detent)):
            assert math.isclose(_number(cell.split()[0]), value), (row, cell)
