"""A learned action that fails in a later world gets a limit of its own (issue 22, cps/lessons.py).

The PyBullet campaign's step 4: the push found on a 13 cm cover was planned for a 15 cm lid
because the lesson said where the *parent* fails, and nothing said where the *discovery* works;
it failed there, and was planned there again.  Here the same on the symbolic backend, with a
rule by which the new wide lid resists the discovery (a slippery lid: the push toward the robot,
mixed_covers' discovery, slides over it) while a push away takes it off: the discovery is limited
where it failed at once (not planned there again in that world, so another push is tried), and
the lesson recomputed after the run keeps it for the cover it was found on and excludes the lid
by what the camera sees; a third world like the second is solved at NOE 0."""

from __future__ import annotations

import json

import pytest
import yaml

from cpsdsl.cps import lessons
from cpsdsl.cps.agent import Agent, Options
from cpsdsl.cps.run import load_knowledge, run_scenario
from cpsdsl.rundir.write import Trace
from cpsdsl.lang import load
from cpsdsl.pddl.planner import PlannerError
from cpsdsl.symbolic.rules import load_rules
from cpsdsl.world import open_world
from conftest import ROOT, records

pytestmark = pytest.mark.unit

SLIPPERY = '''
novelty slippery "the new wide lid is slippery: a push toward the robot slides over it" {
  tray_lid.friction = 0.1
}
'''


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    root = tmp_path_factory.mktemp("limits")
    rules = yaml.safe_load((ROOT / "scenarios" / "kitchen.rules.yaml").read_text())
    rules["push"].insert(0, {"when": {"target.friction": "< 0.2", "orientation": ">= 90 deg"}, "then": "stuck"})
    (root / "rules.yaml").write_text(yaml.safe_dump(rules))
    (root / "slippery.cps").write_text((ROOT / "scenarios" / "new_wide_cover.cps").read_text() + SLIPPERY)
    opts = {"backend": "symbolic", "world_options": {"rules": load_rules(root / "rules.yaml")}}
    first = run_scenario(load(ROOT / "scenarios" / "mixed_covers.cps"), "heavier", Options(seed=0), root / "1", **opts)
    second = run_scenario(load(root / "slippery.cps"), "slippery", Options(seed=0), root / "2", knowledge=root / "1", **opts)
    third = run_scenario(load(root / "slippery.cps"), "slippery", Options(seed=0), root / "3", knowledge=root / "2", **opts)
    return root, first, second, third


def test_a_discovery_that_fails_in_a_later_world_is_not_planned_there_again(campaign):
    root, first, second, _ = campaign
    found = first["success_actions"]
    assert first["solved"] and found
    plans = [r["plan"] for r in records(root / "2", "episode")]
    used = [s for s in plans[0] if s.startswith(tuple(f"{n}(tray_lid" for n in found))]
    assert used, plans[0]  # the lesson sends the new wide lid to the discovery ...
    failed = [r for r in records(root / "2", "action") if r["verdict"] == "fail"]
    assert failed[0]["name"] == used[0].split("(")[0] and failed[0]["args"][0] == "tray_lid"  # ... which fails there
    revised = records(root / "2", "revised")
    assert [(r["action"], r["precondition"]) for r in revised][:1] == [
        (failed[0]["name"], f"not learned_resists_{failed[0]['name']}(o)")]
    assert not any(s in plan for plan in plans[1:] for s in used), plans  # not planned on the lid again
    assert second["solved"]


def test_the_limit_is_revised_on_all_the_cases_into_what_the_camera_sees(campaign):
    root, first, second, _ = campaign
    d = first["success_actions"][0]
    lessons = json.loads((root / "2" / "lessons.json").read_text())
    mine = [t for a, t in lessons["lessons"] if a == d]
    assert "learned_wide(o)" in mine and len(mine) == 2, mine  # its context kept, and one limit (not stacked)
    limit = next(t for t in mine if t != "learned_wide(o)")
    name = limit.removeprefix("not ").split("(")[0]
    module = (root / "2" / "learned.cpsd").read_text()
    assert name == f"learned_wide_resists_{d}"  # a kind, named for what it resists
    assert f"predicate {name}(o: item) := size_x(o) >= 0.14" in module.splitlines()  # the 15 cm lid, not the 13 cm cover
    assert {c["entities"][0]: c["ok"] for c in lessons["cases"][d]} == {"wide_cover": True, "tray_lid": False}


def test_the_world_that_contradicted_it_is_solved_at_noe_0_the_next_time(campaign):
    root, _, second, third = campaign
    assert second["noe"] > 0 and third["solved"] and third["noe"] == 0


@pytest.mark.integration
def test_where_the_lessons_leave_no_plan_the_agent_plans_without_them(campaign):
    """The parent is excluded from the wide lid, and so is its one discovery once limited there:
    the lessons are evidence, not the world's laws, so the agent plans as the paper would."""
    root, first, _, _ = campaign
    model = load(root / "slippery.cps")
    kb = load_knowledge(model, root / "1")
    d = first["success_actions"][0]
    assert lessons.limit(kb, d, ("tray_lid", "loc_a")) is not None
    world = open_world("symbolic", model.world("slippery"), rules=load_rules(root / "rules.yaml"))
    try:
        agent = Agent(model, world, Options(), Trace(None), kb=kb)
        state = agent.reset_world()
        kb.ground(world.snapshot(), model.world("slippery"))
        with pytest.raises(PlannerError):
            agent.make_plan(state, None)
        plan, _ = agent.plan_episode(state)
        assert any(s.args[0] == "tray_lid" for s in plan.steps)
    finally:
        world.close()


def test_a_credited_variant_that_worked_only_where_the_parent_works_leaves_the_parent_preferred_there():
    """Negative transfer (the PyBullet campaign's steps 5-7): the search credited a push found on the
    cap, a narrow cover the default push moves, beside the discovery for the wide lid.  It is no
    discovery: it loses its preference, the learned domain leaves it out (its effects and context
    are the parent's), and the narrow cover is pushed by the parent alone, without costs."""
    from dataclasses import replace

    from cpsdsl.cps.kb import COST_BASE, COST_PREFERRED, KnowledgeBase
    from cpsdsl.cps.lessons import Case
    from cpsdsl.provenance import Provenance

    kb = KnowledgeBase.from_model(load(ROOT / "scenarios" / "mixed_covers.cps"))
    push = kb["push"]
    box = {"size_x": 0.09, "size_y": 0.07, "size_z": 0.02, "position_x": 0.5, "position_y": -0.13, "height": 0.09}

    def seen(entity, ok, **f):
        return Case((entity,), frozenset(), (tuple(sorted({**box, **f}.items())),), ok)

    for name, setting in (("push_orientation_120", ("orientation", 120.0)), ("push_movement_magnitude_0_1067",
                                                                             ("movement_magnitude", 0.1067))):
        settings = tuple(setting if k == setting[0] else (k, v) for k, v in push.settings)
        kb.add(replace(push, name=name, settings=settings, cost=COST_PREFERRED,
                       provenance=Provenance("push", (setting[0],), (str(setting[1]),), "focused", 1, 0)))
    kb.cases = {"push": [seen("wide_cover", False, size_x=0.13), seen("cover", True)],
                "push_orientation_120": [seen("wide_cover", True, size_x=0.13)],
                "push_movement_magnitude_0_1067": [seen("cover", True)]}
    lessons.teach(kb, [], [("push_orientation_120", "push_movement_magnitude_0_1067")], None)
    assert [(a, lessons.literal_text(x)) for a, x in kb.lessons] == [
        ("push", "not learned_wide(o)"), ("push_orientation_120", "learned_wide(o)")]
    assert kb["push_movement_magnitude_0_1067"].cost == COST_BASE
    written = {a.name: a for a in kb.domain(costs=True).actions}
    assert "push_movement_magnitude_0_1067" not in {a.name for a in kb.domain(emit="informative").actions}
    assert "learned_wide" not in str(written["push_movement_magnitude_0_1067"].pre)  # --emit all: the parent's cost
    assert "push_movement_magnitude_0_1067" not in kb.cases
