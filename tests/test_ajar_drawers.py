"""A lesson about a state the plan changes (issue 22): the drawers scenarios, symbolic.

In ajar_drawers the default pull_out fails on a drawer that an earlier look_in left ajar
(a rule on the joint's current position, `target.slide.position`) and works on a shut one:
look_in's own effect says so.  In sagging_drawers no predicate does: look_in's discovery
leaves a drawer far out, so the lesson is a fluent invented over the joint, with the effects
of the actions observed changing it.  gummed_drawer is the control, where a jammed drawer
fails wherever it stands."""

from __future__ import annotations

import pytest

from cpsdsl.cps.agent import Options
from cpsdsl.cps.run import run_scenario
from cpsdsl.diagnostics import InputError
from cpsdsl.lang import load
from cpsdsl.pddl.dialect import strips_domain, strips_problem
from cpsdsl.pddl.planner import resolve
from cpsdsl.pddl.read import read_file
from cpsdsl.symbolic.rules import Condition, load_rules
from conftest import ROOT, records, strict_domain, strict_problem

pytestmark = pytest.mark.integration

RULES = load_rules(ROOT / "scenarios" / "drawers.rules.yaml")


def go(name, out, novelty, knowledge=None, planner="fd:astar(lmcut())", seed=0):
    model = load(ROOT / "scenarios" / f"{name}.cps")
    return run_scenario(model, novelty, Options(seed=seed, planner=planner), out,
                        backend="symbolic", world_options={"rules": RULES}, knowledge=knowledge)


def action_text(run, name: str) -> str:
    text = (run / "domain.learned.pddl").read_text()
    start = text.index(f"(:action {name}\n")
    end = text.find("(:action", start + 1)
    return text[start:end if end > 0 else len(text)]


def test_a_rule_reads_where_a_joint_stands(tmp_path):
    model = load(ROOT / "scenarios" / "ajar_drawers.cps")
    ajar = Condition("target.slide.position", ">=", 0.02)
    assert not ajar.holds(model, {"target": "left"}, {})  # no positions given: at rest
    assert ajar.holds(model, {"target": "left"}, {}, {("left", "slide"): 0.04})
    assert not ajar.holds(model, {"target": "left"}, {}, {("right", "slide"): 0.04})
    assert not Condition("target.dial.position", ">=", 0.0).holds(model, {"target": "left"}, {})  # no such joint
    bad = tmp_path / "bad.yaml"
    bad.write_text('pull:\n  - when: {target.slide.place: ">= 1"}\n    then: stuck\n')
    with pytest.raises(InputError, match=r"joint properties: lower, upper, friction, damping, spring, detent, position"):
        load_rules(bad)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("drawers")
    assert go("ajar_drawers", root / "ajar", "gummed")["solved"]
    assert go("gummed_drawer", root / "control", "jammed")["solved"]
    # sagging: the original world first (the default pull_out works on a drawer 4 cm out), then the novelty
    assert go("sagging_drawers", root / "sagging_original", None)["solved"]
    assert go("sagging_drawers", root / "sagging", "gummed", knowledge=root / "sagging_original")["solved"]
    return root


def parsed(run):
    """The learned domain and problem, by the strict `pddl` package."""
    return strict_domain(run / "domain.learned.pddl"), strict_problem(run / "problem.learned.pddl")


def test_the_drawer_left_ajar_is_the_lesson_and_look_in_makes_it(runs):
    run = runs / "ajar"
    fails = [r for r in records(run, "action") if r["name"] == "pull_out" and r["verdict"] == "fail"]
    assert fails and all(r["args"] != ["middle"] for r in fails)  # the shut drawer comes out by default
    domain, _ = parsed(run)
    text = (run / "domain.learned.pddl").read_text()
    pull_out = text[text.index("(:action pull_out\n"):]
    assert "(not (looked_in ?c))" in pull_out[:pull_out.index("(:action", 1)]
    # the state is a fluent: the action that sets it says so, so the planner knows when it holds
    look_in = text[text.index("(:action look_in\n"):]
    assert "(looked_in ?c)" in look_in[look_in.index(":effect"):]
    assert {a.name for a in domain.actions} >= {"look_in", "pull_out", "pull_out_grip_50"}


def test_lama_first_from_the_knowledge_takes_the_parent_where_it_works(runs, tmp_path):
    summary = go("ajar_drawers", tmp_path / "again", "gummed", knowledge=runs / "ajar", planner="fd:lama-first")
    assert summary["solved"] and summary["noe"] == 0
    plan = records(tmp_path / "again", "episode")[0]["plan"]
    assert "pull_out(middle)" in plan and "pull_out_grip_50(left)" in plan and "pull_out_grip_50(right)" in plan


def test_the_control_learns_no_joint_state(runs, tmp_path):
    run = runs / "control"
    parsed(run)
    module = run / "learned.cpsd"
    assert not module.exists() or "joint(" not in module.read_text()
    fails = {tuple(r["args"]) for r in records(run, "action") if r["name"] == "pull_out" and r["verdict"] == "fail"}
    assert fails == {("middle",)}
    summary = go("gummed_drawer", tmp_path / "again", "jammed", knowledge=run, planner="fd:lama-first")
    assert summary["solved"] and summary["noe"] == 0


def test_a_joint_state_no_predicate_says_is_learned_as_a_fluent(runs):
    run = runs / "sagging"
    parsed(run)
    assert "predicate learned_slide_high(c: cabinet) := joint(c, slide) >= 0.06" in (run / "learned.cpsd").read_text()
    assert "(not (learned_slide_high ?c))" in action_text(run, "pull_out").split(":effect")[0]
    assert "(learned_slide_high ?c)" in action_text(run, "pull_out_grip_50").split(":effect")[0]
    # the actions observed changing it say so: look_in's 8 cm discovery and pull_out leave a drawer far out,
    # the default 4 cm look_in does not
    assert "(learned_slide_high ?c)" in action_text(run, "look_in_movement_magnitude_0_08").split(":effect")[1]
    assert "(learned_slide_high ?c)" in action_text(run, "pull_out").split(":effect")[1]
    assert "learned_slide_high" not in action_text(run, "look_in")
    assert "learned_slide_high" not in (run / "problem.learned.pddl").read_text()  # every drawer starts shut


def test_lama_first_follows_the_fluent(runs, tmp_path):
    summary = go("sagging_drawers", tmp_path / "again", "gummed", knowledge=runs / "sagging", planner="fd:lama-first")
    assert summary["solved"] and summary["noe"] == 0
    plan = records(tmp_path / "again", "episode")[0]["plan"]
    assert "pull_out(middle)" in plan and "pull_out_grip_50(left)" in plan and "pull_out_grip_50(right)" in plan
    judged = [r for r in records(tmp_path / "again", "action") if r["name"] == "look_in_movement_magnitude_0_08"]
    assert judged and all(r["verdict"] == "ok" for r in judged)  # its learned effect held, as perceived


def test_pyperplan_plans_the_strips_dialect_by_the_fluent(runs):
    pytest.importorskip("up_pyperplan")
    run = runs / "sagging"
    d, p = read_file(run / "domain.learned.pddl"), read_file(run / "problem.learned.pddl")
    steps = [(s.name, s.args[0]) for s in resolve("up:pyperplan").solve(strips_domain(d), strips_problem(p, d)).steps]
    assert ("pull_out", "middle") in steps
    assert {n for n, o in steps if o in ("left", "right") and n.startswith("pull_out")} == {"pull_out_grip_50"}, steps


def test_the_fluent_is_the_same_for_the_same_seed(runs, tmp_path):
    go("sagging_drawers", tmp_path / "again", "gummed", knowledge=runs / "sagging_original")
    for name in ("domain.learned.pddl", "problem.learned.pddl", "learned.cpsd", "lessons.json"):
        assert (tmp_path / "again" / name).read_bytes() == (runs / "sagging" / name).read_bytes(), name
