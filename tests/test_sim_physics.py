"""The paper's facts, emerging from contact physics (real PyBullet, no mocks).

Each run executes a plan (the one Fast Downward finds for the original
problem) step by step in a world built from the scenario text, and checks
what the world shows afterwards.  Nothing in the simulator looks at
parameter values or scenario names to decide an outcome.
"""

from __future__ import annotations

from functools import cache

import pytest

from cpsdsl.lang import load
from cpsdsl.model import Fact, Model
from cpsdsl.sim.world import PyBulletWorld as World
from cpsdsl.world import SkillResult
from conftest import ROOT

pytestmark = pytest.mark.physics

PUSH = ("push", ("cover", "loc_a"))
PLAN_COOK = (
    PUSH,
    ("uncover_obj", ("cup", "cover", "loc_a")),
    ("shake", ("cup",)),
    ("prep_food", ("cup",)),
    ("put_on_burner", ("cup", "burner")),
    ("cover_obj", ("cup", "cover", "burner")),
    ("cook", ("cup", "burner")),
)
PLANS = {"heavy_cover": (PUSH,), "light_cover": PLAN_COOK, "burner": PLAN_COOK}


@cache
def scenario(name: str) -> Model:
    return load(str(ROOT / "scenarios" / f"{name}.cps"))


def effects_met(model: Model, name: str, args, result: SkillResult, after: frozenset[Fact]) -> bool:
    """The skill ran and every expected add is observed, every expected delete observed gone."""
    action = model.action(name)
    sub = dict(zip((p.name for p in action.params), args))
    return result.ok and all(
        (Fact(lit.predicate, tuple(sub.get(a, a) for a in lit.args)) in after) == lit.positive for lit in action.eff
    )


def goal_met(model: Model, facts: frozenset[Fact]) -> bool:
    return all((Fact(g.predicate, g.args) in facts) == g.positive for g in model.problem.goal)


@cache
def run(name: str, novelty: str | None, settings: tuple = (), first: tuple | None = None):
    """Execute the plan (after `first` = (action, args, settings), if given);
    `settings` = ((step index, ((param, value), ...)), ...).
    Returns (per-step (result, effects met, observation), final cover centre)."""
    model = scenario(name)
    world = World(model.world(novelty))
    chosen = {i: dict(s) for i, s in settings}
    plan = PLANS[name]
    if first is not None:
        plan = ((first[0], first[1]),) + plan
        chosen = {i + 1: s for i, s in chosen.items()} | {0: dict(first[2])}
    steps = []
    try:
        for i, (action, args) in enumerate(plan):
            result = world.execute(model.action(action), args, chosen.get(i, {}))
            after = world.observe()
            steps.append((result, effects_met(model, action, args, result, after), after))
        cover = world.perception.body("cover").pos
    finally:
        world.close()
    return steps, cover


def failed(steps) -> list[int]:
    return [i for i, (_, ok, _) in enumerate(steps) if not ok]


@pytest.mark.parametrize("name", sorted(PLANS))
def test_original_plan_achieves_every_effect_and_the_goal(name):
    steps, _ = run(name, None)
    assert failed(steps) == []
    assert goal_met(scenario(name), steps[-1][2])


def test_heavy_cover_default_push_does_not_dislodge_it():
    steps, cover = run("heavy_cover", "heavier")
    assert failed(steps) == [0]
    assert Fact("at", ("cover", "loc_a")) in steps[0][2]
    assert Fact("covered", ("cup",)) in steps[0][2]
    assert abs(cover[0] - 0.5) < 0.01  # it barely moves


def test_heavy_cover_push_from_the_far_side_removes_it():
    steps, _ = run("heavy_cover", "heavier", ((0, (("orientation", 180.0),)),))
    assert failed(steps) == []
    assert Fact("reachable", ("cover",)) in steps[0][2]


def test_light_cover_default_push_throws_it_out_of_reach_so_cover_obj_fails():
    steps, cover = run("light_cover", "lighter")
    push_result, push_ok, after_push = steps[0]
    assert push_ok  # push's own effect holds
    assert Fact("reachable", ("cover",)) not in after_push
    assert Fact("is_visible", ("cover",)) not in after_push
    assert cover[2] < 0.1  # on the floor
    assert failed(steps)[0] == 5  # cover_obj, five steps later
    assert not goal_met(scenario("light_cover"), steps[-1][2])


def test_light_cover_push_toward_the_robot_keeps_it_within_reach():
    steps, _ = run("light_cover", "lighter", ((0, (("orientation", 180.0),)),))
    assert Fact("reachable", ("cover",)) in steps[0][2]
    assert failed(steps) == []
    assert goal_met(scenario("light_cover"), steps[-1][2])


def test_original_light_cover_stays_on_the_table():
    steps, _ = run("light_cover", None)
    assert Fact("reachable", ("cover",)) in steps[0][2]


def test_burner_novelty_cook_fails_because_the_burner_is_not_powered():
    steps, _ = run("burner", "needs_button")
    assert failed(steps) == [6]
    last = steps[-1][2]
    assert Fact("powered", ("burner",)) not in last
    assert Fact("on_burner", ("cup", "burner")) in last and Fact("covered", ("cup",)) in last
    assert not any(f.predicate == "pressed" for _, _, obs in steps for f in obs)


@pytest.fixture(scope="module")
def before_cook():
    """The burner novelty's failure context: the plan run up to cook, saved."""
    model = scenario("burner")
    world = World(model.world("needs_button"))
    for step, step_args in PLAN_COOK[:6]:
        world.execute(model.action(step), step_args, {})
    yield model, world, world.save()
    world.close()


def press(context, action: str, args: tuple, settings: dict):
    """From the failure context: one action, then cook; the observations after each."""
    model, world, token = context
    world.restore(token)
    world.execute(model.action(action), args, settings)
    after_press = world.observe()
    world.execute(model.action("cook"), ("cup", "burner"), {})
    return after_press, world.observe()


@pytest.mark.parametrize(
    "action,args,settings",
    [
        ("push", ("r_btn", "loc_a"), {"orientation": 90.0}),
        ("push", ("r_btn", "loc_a"), {"orientation": 60.0}),
        ("shake", ("r_btn",), {}),
    ],
)
def test_pressing_the_right_button_powers_the_burner(before_cook, action, args, settings):
    after_press, after_cook = press(before_cook, action, args, settings)
    assert Fact("pressed", ("r_btn",)) in after_press
    assert Fact("powered", ("burner",)) in after_press
    assert Fact("cooking", ("cup",)) in after_cook


def test_a_press_at_the_start_of_the_episode_powers_the_later_cook():
    """The latch outlives the press: pressed first, cooking appears six steps later (as the agent plans it)."""
    steps, _ = run("burner", "needs_button", (), first=("push", ("r_btn", "loc_e"), (("orientation", 60.0),)))
    assert Fact("powered", ("burner",)) in steps[0][2]
    assert failed(steps) == [0]  # push's own effect (the button leaves loc_e) cannot hold: it is fixed
    assert goal_met(scenario("burner"), steps[-1][2])


def test_default_push_at_a_button_does_not_press_it(before_cook):
    after_press, _ = press(before_cook, "push", ("r_btn", "loc_a"), {})
    assert Fact("pressed", ("r_btn",)) not in after_press


def test_pressing_the_left_button_does_not_power_the_burner(before_cook):
    after_press, after_cook = press(before_cook, "push", ("l_btn", "loc_a"), {"orientation": 90.0})
    assert Fact("pressed", ("l_btn",)) in after_press
    assert Fact("pressed", ("r_btn",)) not in after_press
    assert Fact("cooking", ("cup",)) not in after_cook


def test_same_inputs_same_trajectory():
    """Two fresh worlds, same plan: identical results, observations and final poses."""
    model = scenario("light_cover")

    def trajectory():
        world = World(model.world("lighter"))
        out = []
        for action, args in PLAN_COOK:
            out.append((world.execute(model.action(action), args, {}), world.observe()))
        out.append(world.perception.bodies())
        world.close()
        return out

    assert trajectory() == trajectory()
