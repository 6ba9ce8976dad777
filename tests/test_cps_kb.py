"""The knowledge base as PDDL: forcing Ψ into a plan, cost preference, precondition revision.

Every plan here comes from the real Fast Downward on the emitted text."""

import re
import tempfile
from dataclasses import replace
from pathlib import Path

import pytest


from cpsdsl.cps.agent import novel_effects, precondition_lessons
from cpsdsl.cps.kb import KAction, KnowledgeBase
from cpsdsl.provenance import Provenance, variant_name
from cpsdsl.ground import Observer, nominal_snapshot
from cpsdsl.lang import load
from cpsdsl.model import Literal, Param
from cpsdsl.pddl import ir
from cpsdsl.pddl.compile import problem_ir
from cpsdsl.pddl.planner import plan
from cpsdsl.pddl.render import render_domain, render_problem
from conftest import strict_domain, strict_problem

pytestmark = pytest.mark.unit

BURNER = "scenarios/burner.cps"
PRESS = "push_orientation_90_r_btn"


def _setup(novelty="needs_button"):
    model = load(BURNER)
    world = model.world(novelty)
    facts = Observer(world).observe(nominal_snapshot(world))
    return model, world, facts, KnowledgeBase.from_model(model)


def _press(kb):
    return KAction(PRESS, "push", (), (Literal("at", ("r_btn", "loc_e")),),
                   (Literal("pressed", ("r_btn",)), Literal("powered", ("burner",))),
                   (("rate", 7.0), ("orientation", 90.0), ("movement_magnitude", 0.13)),
                   bound=(("o", "r_btn"), ("from", "loc_e")),
                   provenance=Provenance("push", ("orientation",), ("90",), "defocused", 9, 0))


def _solve(kb, world, facts, forced=None, costs=True):
    d = kb.domain(forced=forced, costs=costs)
    extra = (ir.Atom("cps_tried"),) if forced else ()
    p = problem_ir(world, facts, constants=d.constants, goal_extra=extra,
                   metric="minimize (total-cost)" if costs else None,
                   init_extra=(ir.InitNum(ir.Atom("total-cost"), 0.0),) if costs else ())
    return render_domain(d), render_problem(p), [s.name for s in plan(render_domain(d), render_problem(p)).steps]


def test_variant_names_are_pddl_names():
    name = variant_name("push", {"rate": 76.5, "orientation": 180.0}, ("rate", "orientation"), ("r_btn",))
    assert name == "push_rate_76_5_orientation_180_r_btn"
    assert re.fullmatch(r"[a-z][a-z0-9_]*", variant_name("push", {"rate": 50.6666667}, ("rate",)))


@pytest.mark.integration
def test_an_untried_action_is_forced_into_the_next_plan():
    model, world, facts, kb = _setup()
    kb.add(_press(kb))
    *_, steps = _solve(kb, world, facts)
    assert PRESS not in steps  # nothing asks for it: the planner has no reason to press
    *_, steps = _solve(kb, world, facts, forced=PRESS)
    assert steps[0] == PRESS and steps[-1] == "cook" and steps.count(PRESS) == 1


@pytest.mark.integration
def test_a_preferred_variant_is_cheaper_than_its_parent():
    heavy = load("scenarios/heavy_cover.cps")
    hkb = KnowledgeBase.from_model(heavy)
    hkb.add(replace(hkb["push"], name="push_orientation_180",
                    settings=(("rate", 7.0), ("orientation", 180.0), ("movement_magnitude", 0.13)),
                    provenance=Provenance("push", ("orientation",), ("180",), "focused", 3, 0)))
    hworld = heavy.world("heavier")
    hfacts = Observer(hworld).observe(nominal_snapshot(hworld))
    hkb.prefer("push_orientation_180")
    *_, steps = _solve(hkb, hworld, hfacts)
    assert steps == ["push_orientation_180"]
    hkb.actions["push_orientation_180"] = replace(hkb["push_orientation_180"], cost=50)
    *_, steps = _solve(hkb, hworld, hfacts)
    assert steps == ["push"]  # the assertion above is about costs, not name order


@pytest.mark.integration
def test_precondition_revision_makes_the_learned_domain_plan_the_press_before_cook():
    model, world, facts, kb = _setup()
    kb.add(_press(kb))
    lessons = precondition_lessons(novel_effects(kb, kb[PRESS], ()), kb["cook"], ("cup", "burner"))
    assert lessons == [Literal("powered", ("h",))]
    for lit in lessons:
        kb.add_precondition("cook", lit)
    kb.prefer(PRESS)
    domain, problem, steps = _solve(kb, world, facts)
    assert PRESS in steps and steps.index(PRESS) < steps.index("cook")
    assert "(powered ?h)" in domain.split("(:action cook")[1].split("(:action")[0]
    assert "; learned: parent=push param=orientation value=90 mode=defocused episode=9 seed=0" in domain
    with tempfile.TemporaryDirectory() as tmp:  # an independent strict parser accepts both
        Path(tmp, "d.pddl").write_text(domain)
        Path(tmp, "p.pddl").write_text(problem)
        d = strict_domain(Path(tmp, "d.pddl"))
        strict_problem(Path(tmp, "p.pddl"))
    assert {a.name for a in d.actions} >= {PRESS, "cook"}


def test_lessons_fall_back_to_grounded_effects_when_none_involves_a_f():
    model, world, facts, kb = _setup()
    novel = (Literal("pressed", ("l_btn",)),)
    assert precondition_lessons(novel, kb["cook"], ("cup", "burner")) == [Literal("pressed", ("l_btn",))]


@pytest.mark.integration
def test_a_lifted_discovery_is_grounded_through_its_instance_never_by_parameter_name():
    """Seed 1 of the burner once wrote `(pressed o)` into cook: the discovery was
    lifted (pressed ?o) and the lesson copied the parameter name as a constant."""
    model, world, facts, kb = _setup()
    lifted = KAction("push_orientation_60_button", "push", (Param("o", "button"), Param("from", "location")),
                     (Literal("at", ("o", "from")),), (Literal("pressed", ("o",)),),
                     (("rate", 7.0), ("orientation", 60.0), ("movement_magnitude", 0.13)),
                     provenance=Provenance("push", ("orientation",), ("60",), "defocused"))
    kb.add(lifted)
    novel = novel_effects(kb, lifted, ("r_btn", "loc_e"))  # the step of the plan that worked
    assert novel == (Literal("pressed", ("r_btn",)),)
    for lit in precondition_lessons(novel, kb["cook"], ("cup", "burner")):
        kb.add_precondition("cook", lit)
    domain, problem, steps = _solve(kb, world, facts)
    assert "(pressed r_btn)" in domain.split("(:action cook")[1].split("(:action")[0]
    assert "(:constants" in domain and "r_btn - button" in domain
    with tempfile.TemporaryDirectory() as tmp:
        Path(tmp, "d.pddl").write_text(domain)
        Path(tmp, "p.pddl").write_text(problem)
        strict_domain(Path(tmp, "d.pddl"))
        strict_problem(Path(tmp, "p.pddl"))
    assert steps.index("push_orientation_60_button") < steps.index("cook")


def test_the_learned_domain_leaves_out_variants_that_change_nothing():
    model, world, facts, kb = _setup()
    same = replace(kb["push"], name="push_rate_50", settings=(("rate", 50.0),),
                   provenance=Provenance("push", ("rate",), ("50",), "focused"))
    kb.add(same)
    kb.add(_press(kb))
    assert not kb.informative(kb["push_rate_50"]) and kb.informative(kb[PRESS])
    names = {a.name for a in kb.domain(emit="informative").actions}
    assert PRESS in names and "push_rate_50" not in names and "push" in names
    assert "push_rate_50" in {a.name for a in kb.domain(emit="all").actions}
    kb.prefer("push_rate_50")  # part of a plan that worked: it stays
    assert "push_rate_50" in {a.name for a in kb.domain(emit="informative").actions}


def test_an_invalid_learned_domain_is_refused_before_it_is_written():
    import pytest

    from cpsdsl.pddl.validate import InvalidPDDL

    model, world, facts, kb = _setup()
    kb.add(_press(kb))
    kb.add_precondition("cook", Literal("pressed", ("o",)))  # a bare parameter name of another action
    with pytest.raises(InvalidPDDL, match="cook"):
        kb.domain()


def test_controllers_yaml_lists_every_action_and_learned_provenance():
    import yaml
    model, world, facts, kb = _setup()
    kb.add(_press(kb))
    doc = yaml.safe_load(kb.controllers_yaml())["controllers"]
    assert set(doc) == {a.name for a in model.actions} | {PRESS}
    assert doc[PRESS]["settings"]["orientation"] == 90.0 and doc[PRESS]["bound"] == {"o": "r_btn", "from": "loc_e"}
    assert doc["push"]["settings"] == {"rate": 7.0, "orientation": 0.0, "movement_magnitude": 0.13}
    assert doc[PRESS]["provenance"]["mode"] == "defocused"


def test_a_second_discovery_at_the_same_setting_gets_a_name_of_its_own():
    model, world, facts, kb = _setup()
    focused = replace(kb["push"], name="push_orientation_60", settings=(("orientation", 60.0),),
                      provenance=Provenance("push", ("orientation",), ("60",), "focused"))
    kb.add(focused)
    lifted = replace(focused, eff=(Literal("pressed", ("o",)),), params=(Param("o", "item"), Param("from", "location")))
    named = kb.named(lifted, "push_orientation_60", "push_orientation_60_box")
    assert named.name == "push_orientation_60_box"  # never silently dropped as a duplicate
    assert kb.named(replace(focused, provenance=None), "push_orientation_60", "x").name == "push_orientation_60"


def test_a_lesson_never_names_an_entity_spelt_like_a_parameter_of_the_action():
    model, world, facts, kb = _setup()
    # an entity called `h` would read as cook's parameter ?h once written into cook
    assert precondition_lessons((Literal("pressed", ("h",)),), kb["cook"], ("cup", "burner")) == []
    assert precondition_lessons((Literal("pressed", ("h",)), Literal("powered", ("burner",))), kb["cook"],
                                ("cup", "burner")) == [Literal("powered", ("h",))]
