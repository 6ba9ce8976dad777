"""Issue 23: worlds only a new controller solves, and tool use (scenarios/gadgets.cpsd).

sideways_lever.cps and reversed_lever.cps: a lever turned a quarter or half turn, so the pull
(the one controller the robot knows for it) drags its grip across or against the way the stick
tilts; far_switch.cps: a switch beyond the arm's reach and a stick on the table, pressed by a
`poke` (the motion skill with the stick as its instrument); far_lever.cps: the reversed lever beyond
reach, thrown by a `sweep` of the stick.  The agent runs are symbolic;
the PyBullet test shows what contact physics decides: the motion a search found does it, the
default and an extreme pull (or any press) do not, and a fast long pull does throw the
sideways lever (in PyBullet that world is not motion-only: docs/results.md).
"""

from __future__ import annotations

import json

import pytest

import cpsdsl
from cpsdsl.cps import motion_search
from cpsdsl.cps.agent import Options
from cpsdsl.cps.run import run_scenario
from cpsdsl.lang import load
from cpsdsl.model import Fact
from conftest import ROOT, records

pytestmark = pytest.mark.physics

WORLDS = {"sideways_lever": "stroke_", "reversed_lever": "stroke_", "far_switch": "poke_", "far_lever": "sweep_"}
# motions a search found in PyBullet (bench/motion_search.py), written out: a stroke across or against
# the way the pull goes, at the grip's height, and the stick's end brought down on the switch's plunger
FOUND = {
    "sideways_lever": ("stroke", ("lever1",), {"y_from": 0.06, "z_from": -0.015, "y_to": -0.08, "z_to": -0.015}),
    "reversed_lever": ("stroke", ("lever1",), {"x_from": -0.05, "z_from": -0.015, "x_to": 0.12, "z_to": -0.015}),
    "far_switch": ("poke", ("switch1", "stick1"), {"z_from": 0.03, "z_to": -0.03}),
    "far_lever": ("sweep", ("lever1", "stick1"), {"x_from": -0.05, "z_from": -0.015, "x_to": 0.08, "z_to": -0.015}),
}
GOAL = {"sideways_lever": Fact("thrown", ("lever1",)), "reversed_lever": Fact("thrown", ("lever1",)),
        "far_switch": Fact("pressed", ("switch1",)), "far_lever": Fact("thrown", ("lever1",))}


def run(out, scenario: str, strategy: str = "informed", seed: int = 0, novelty: str | None = "", **kw) -> dict:
    model = load(ROOT / "scenarios" / f"{scenario}.cps")
    return run_scenario(model, model.default_novelty() if novelty == "" else novelty,
                        Options(seed=seed, strategy=strategy), out, backend="symbolic", **kw)


def of_type(out, kind: str) -> list[dict]:
    return [r for r in records(out) if r["type"] == kind]


@pytest.mark.parametrize("scenario", sorted(WORLDS))
def test_no_variant_of_a_known_controller_solves_the_world_but_a_motion_does(scenario, tmp_path):
    original = run(tmp_path / "o", scenario, strategy="paper", novelty=None)
    assert original["solved"] and original["noe"] == 0  # the known controller works in the world it was made for
    without = run(tmp_path / "a", scenario, strategy="informed-no-motion")
    assert not without["solved"] and without["end"].startswith("no candidates left to explore")
    # no motion search ran: the one search that may say why it ended is the `flat` part's stop
    assert all(r["reason"].startswith("margins flat") and " missing " in r["aep"] for r in of_type(tmp_path / "a", "search_end"))
    found = run(tmp_path / "b", scenario)
    assert found["solved"], found["end"]
    (motion,) = [a for a in found["success_actions"] if a.startswith(WORLDS[scenario])]
    learned = next(r for r in of_type(tmp_path / "b", "learned") if r["action"] == motion)
    assert learned["mode"] == "motion"
    ends = of_type(tmp_path / "b", "search_end")
    assert ends[-1]["reason"].startswith("a motion met every missing effect")


def test_a_poke_names_its_instrument_so_the_planner_knows_it_needs_the_stick(tmp_path):
    from conftest import strict_domain

    run(tmp_path, "far_switch")
    domain = strict_domain(tmp_path / "domain.learned.pddl")
    (poke,) = [a for a in domain.actions if a.name.startswith("poke_")]
    assert [str(p.type_tags and sorted(p.type_tags)[0]) for p in poke.parameters] == ["switch", "stick"]
    text = (tmp_path / "domain.learned.pddl").read_text()
    block = text[text.index(f"(:action {poke.name}"):]
    assert "(handy ?k)" in block[:block.index(":effect")] and "(pressed ?s)" in block[:block.index("\n  )")]
    bare, tool = of_type(tmp_path, "search_end")  # the bare stroke first: the switch is out of the hand's reach
    assert bare["aep"].startswith("stroke(switch1)") and bare["tried"] == motion_search.MOTION_POPSIZE
    assert bare["reason"].startswith(f"the controller failed in each of the first {motion_search.MOTION_POPSIZE}")
    assert tool["aep"].startswith("poke(switch1, stick1)") and tool["reason"].startswith("a motion met")


def test_a_learned_poke_is_reused_from_knowledge_at_noe_0_and_the_same_seed_gives_the_same_bytes(tmp_path):
    run(tmp_path / "a", "far_switch", seed=3)
    run(tmp_path / "b", "far_switch", seed=3)
    for f in ("domain.learned.pddl", "controllers.yaml"):
        assert (tmp_path / "a" / f).read_bytes() == (tmp_path / "b" / f).read_bytes()
    strip = lambda out: [json.dumps({k: v for k, v in r.items() if "wall" not in k}, sort_keys=True)  # noqa: E731
                         for r in records(out)]
    assert strip(tmp_path / "a") == strip(tmp_path / "b")
    again = run(tmp_path / "again", "far_switch", knowledge=tmp_path / "a")
    assert again["solved"] and again["noe"] == 0 and any(a.startswith("poke_") for a in again["success_actions"])


def test_a_latched_goal_scores_the_best_it_reached_so_a_search_can_climb_toward_it():
    """A sprung lever pushed part-way swings back: its `thrown` margin is how far it went, still < 0."""
    model = load(ROOT / "scenarios" / "reversed_lever.cps")
    world = cpsdsl.open_world(model, "reversed", backend="symbolic")
    goal = GOAL["reversed_lever"]
    start = world.save()
    assert world.scores({goal})[goal].margin == pytest.approx(-0.3)
    world.execute(model.action("stroke"), ("lever1",), {"x_from": -0.05, "z_from": -0.015, "x_to": 0.0, "z_to": -0.015})
    assert world.snapshot().joints[("lever1", "pivot")] == 0.0 and goal not in world.observe()
    part = world.scores({goal})[goal].margin
    assert -0.3 < part < 0
    world.restore(start)
    assert world.scores({goal})[goal].margin == pytest.approx(-0.3)


@pytest.mark.parametrize("scenario", sorted(WORLDS))
def test_in_pybullet_the_known_controller_fails_and_the_found_motion_succeeds(scenario):
    pytest.importorskip("pybullet")
    model = load(ROOT / "scenarios" / f"{scenario}.cps")
    world = cpsdsl.open_world(model, model.default_novelty(), backend="pybullet")
    goal = GOAL[scenario]
    known = model.action("press_switch" if scenario == "far_switch" else "throw_lever")
    try:
        start = world.save()
        # the default, an extreme, and a fast long pull: that one throws the sideways lever in PyBullet (a run
        # learned `throw_lever_rate_20`), and threw the reversed one until its pivot got a damper
        fast = {"rate": 20, "movement_magnitude": 0.2}
        if scenario == "sideways_lever":
            world.execute(known, ("lever1",), fast)
            assert goal in world.observe()
        for settings in ({}, {"orientation": 60, "movement_magnitude": 0.2, "grip": 70},
                         *([fast] if scenario == "reversed_lever" else [])):
            world.restore(start)
            r = world.execute(known, tuple(GOAL[scenario].args), settings if known.name == "throw_lever" else {})
            assert goal not in world.observe(), settings
        if scenario.startswith("far_"):  # beyond the arm's reach: every setting of the known controller
            assert not r.ok and "unreachable" in r.message
        world.restore(start)
        action, args, settings = FOUND[scenario]
        r = world.execute(model.action(action), args, settings)
        assert r.ok and goal in world.observe(), r.message
    finally:
        world.close()
