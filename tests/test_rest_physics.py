"""Issue 23, "a discovery judged by the whole rest of the plan" (informed's `rest` part), in
PyBullet contact physics (tests/test_rest.py has it in the symbolic backend).

scenarios/crate_in_lane.cps (domain pads.cpsd): the crate must leave its mark before the cup
goes onto the pad behind it, and the push travels a quarter of what it is told.  The longest push
(0.3 m) clears the lane but presses the crate against the small pad right behind it, so the
cup set down there later does not rest on the pad; a middle one (0.2 m) serves both steps.
Physics decides both: nothing here is declared.  scenarios/crate_aside.cps, the control: the
pad stands aside and the cup is too heavy to lift, so put_on fails with or without the push,
and the check must blame nothing.
"""

from __future__ import annotations

import json

import pytest

from cpsdsl.cps.agent import Options
from cpsdsl.cps.run import run_scenario
from cpsdsl.lang import load
from cpsdsl.model import Fact
from cpsdsl.world import open_world
from conftest import ROOT, records

pytestmark = pytest.mark.physics

HARMFUL = "push_movement_magnitude_0_3"
ON_PAD = Fact("on_pad", ("cup", "pad"))
LANE = Fact("lane_clear", ("loc_a",))


def run(out, scenario: str, strategy: str = "informed", seed: int = 0) -> dict:
    model = load(ROOT / "scenarios" / f"{scenario}.cps")
    return run_scenario(model, model.default_novelty(), Options(seed=seed, strategy=strategy), out, backend="pybullet")


@pytest.fixture(scope="module")
def lane():
    model = load(ROOT / "scenarios" / "crate_in_lane.cps")
    world = open_world("pybullet", model.world(model.default_novelty()))
    yield model, world
    world.close()


def _put_after(model, world, start, push: dict | None) -> tuple[bool, bool]:
    """From the novel world's start: the push (None: none), then put_on(cup, pad); whether the
    push cleared the lane and whether the cup then rests on the pad."""
    world.restore(start)
    if push is not None:
        assert world.execute(model.action("push"), ("crate", "loc_a"), push).ok
    cleared = LANE in world.observe()
    world.execute(model.action("put_on"), ("cup", "pad", "loc_a"), {})
    return cleared, ON_PAD in world.observe()


def test_the_longest_push_clears_the_lane_and_ruins_the_put_a_middle_one_serves_both(lane):
    model, world = lane
    start = world.save()
    assert _put_after(model, world, start, {}) == (False, True)  # the default: short of the lane's 5 cm
    assert _put_after(model, world, start, None)[1]  # with no push at all, the put works
    assert _put_after(model, world, start, {"movement_magnitude": 0.3}) == (True, False)
    assert _put_after(model, world, start, {"movement_magnitude": 0.203333}) == (True, True)


@pytest.mark.parametrize("scenario", ["crate_in_lane", "crate_aside"])
def test_the_original_world_is_solved_at_noe_0(scenario, tmp_path):
    model = load(ROOT / "scenarios" / f"{scenario}.cps")
    summary = run_scenario(model, None, Options(seed=0, strategy="paper"), tmp_path / "o", backend="pybullet")
    assert summary["solved"] and summary["noe"] == 0


def test_the_later_failure_is_blamed_on_the_long_push_and_its_search_resumes(tmp_path):
    summary = run(tmp_path / "rest", "crate_in_lane")
    (blame,) = records(tmp_path / "rest", "blame")
    assert blame["blamed"] and blame["discovery"] == HARMFUL and blame["step"] == 0 and blame["found_by"] == 1
    assert blame["failure"] == "put_on(cup, pad, loc_a) missing on_pad(cup, pad)"
    assert blame["reason"].endswith("put_on(cup, pad, loc_a) works")
    assert summary["solved"] and HARMFUL not in summary["success_actions"]
    fix = summary["success_actions"][0]
    ahead = [r for r in records(tmp_path / "rest", "look_ahead") if r["action"] == fix]
    assert ahead and ahead[0]["failed_at"] is None and ahead[0]["incubation"] == 1  # the push's own incubation


@pytest.mark.slow
def test_in_the_control_the_check_runs_and_changes_nothing(tmp_path):
    summary = run(tmp_path / "rest", "crate_aside")
    (blame,) = records(tmp_path / "rest", "blame")
    assert not blame["blamed"] and blame["reason"].endswith("put_on(cup, pad, loc_a) fails too")
    assert not summary["solved"]  # nothing the robot knows lifts the heavy cup
    run(tmp_path / "norest", "crate_aside", strategy="informed-no-rest")

    def trace(out):
        return [json.dumps({k: v for k, v in r.items() if "wall" not in k}, sort_keys=True)
                for r in records(out) if r["type"] != "blame"]

    assert trace(tmp_path / "rest") == trace(tmp_path / "norest")
