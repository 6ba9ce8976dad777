"""No wrong answer from an unphysical world (issue 10, first part).

Bounds that keep the simulation physical are located errors at check time;
a world that is not physical before any action is an input error (exit 2);
a world that stops being physical during an episode is never "solved"; a
skill cannot run for ever; a controller novelty cannot take a controller
outside its declared range.
"""

from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import pytest

from cpsdsl.ground import Body, WorldDiverged, check_physical, nominal_snapshot
from cpsdsl.lang import LangError, load
from cpsdsl.model import ControllerChange, Novelty, SetProperty
from conftest import ROOT

pytestmark = pytest.mark.physics

HEAVY = (ROOT / "scenarios" / "heavy_cover.cps").read_text()


def errors(text: str) -> list[str]:
    Path("s.cps").write_text(text)
    with pytest.raises(LangError) as e:
        load("s.cps")
    return [d.render(None).splitlines()[0] for d in e.value.diagnostics]


@pytest.mark.parametrize("old, new, message", [
    ("cover.mass = 6.0", "cover.mass = 1e308", "mass of 1e+308 after the novelty is not physical"),
    ("cover.mass = 6.0", "cover.mass *= 1e300", "mass of 5e+299 after the novelty is not physical"),
    ("cover.friction = 0.7", "cover.restitution = 2", "restitution of 2 after the novelty is not physical"),
    ("cover.mass = 6.0", "controller push.rate = -1000", "-1000 is outside the declared range of `push.rate`"),
    ("cover.mass = 6.0", "controller push.movement_magnitude = 1e6",
     "1e+06 is outside the declared range of `push.movement_magnitude`"),
    ("cover.mass = 6.0", "controller push.rate *= 0", "a factor on a controller parameter must be positive"),
    ("friction 0.5\n", "friction -1\n", "friction of -1 of the table is not physical"),
    ("robot panda at (0.0, 0.0)", "robot panda at (1e308, -1e308)", "1e+308 m is outside the workspace"),
    ("location loc_a = (0.50, 0.00)", "location loc_a = (1e308, 1e308)", "1e+308 m is outside the workspace"),
    ("entity cup ", "entity table ", "`table` is a body of the world itself and cannot name an entity"),
    ("location loc_a", "location floor", "`floor` is a body of the world itself and cannot name an object"),
    ("mass 0.5", "mass 0.5 restitution 1.5", "restitution of 1.5 is not physical"),
    ("box(0.09, 0.07, 0.02)", "box(1e300, 1e300, 1e300)", "a size of 1e+300 m is not physical"),  # OverflowError
    ("box(0.09, 0.07, 0.02)", "box(0.09, 1e-300, 0.02)", "a size of 1e-300 m is not physical"),
    ("r=0.035", "r=3", "a size of 3 m is not physical"),
    ("size (0.55, 0.9)", "size (0.55, 1e9)", "1e+09 m is outside the workspace"),
    ("cover.friction = 0.7", "redefine covered(o: item) := covered(o)",  # RecursionError
     "under novelty `heavier`, the grounding of `covered` depends on itself"),
    ("cover.friction = 0.7", "redefine covered(o: item) := cooking(o)",  # through cooking, which uses covered
     "under novelty `heavier`, the grounding of `covered` depends on itself"),
])
def test_unphysical_values_are_located_errors(folder, old, new, message):
    assert old in HEAVY
    found = errors(HEAVY.replace(old, new, 1))
    assert any(message in line for line in found), found
    assert all(line.startswith("s.cps:") for line in found)  # each with its file and place


def test_in_range_values_still_check_clean(folder):
    Path("s.cps").write_text(HEAVY.replace("cover.mass = 6.0", "cover.mass = 6.0\n  controller push.rate *= 0.5\n"
                                           "  redefine cooking(c: container) := covered(c)"))  # no circle: covered is its own
    assert load("s.cps").novelties


def test_a_snapshot_with_nan_or_a_body_kilometres_away_is_not_physical():
    snap = nominal_snapshot(load(str(ROOT / "scenarios" / "heavy_cover.cps")))
    check_physical(snap)
    nan = replace(snap, bodies={**snap.bodies, "cover": Body((float("nan"),) * 3, (0, 0, 0), (0, 0, 0))})
    with pytest.raises(WorldDiverged, match="cover position is"):
        check_physical(nan)
    far = replace(snap, bodies={**snap.bodies, "cover": Body((1e4, 0, 0.7), (1e4, 0, 0.7), (1e4, 0, 0.7))})
    with pytest.raises(WorldDiverged, match="m from the arm"):
        check_physical(far)
    with pytest.raises(WorldDiverged, match="joint"):
        check_physical(replace(snap, joints={("cup", "hinge"): float("inf")}))


def test_a_world_that_is_not_physical_before_any_action_is_an_input_error(tmp_path):
    """The checker lets no such file through, but a Model built in code (the Python API)
    can hold anything: the simulator's own guard refuses the run instead of answering."""
    from cpsdsl.cps.agent import Options
    from cpsdsl.cps.run import run_scenario
    from cpsdsl.lang import InputError

    model = load(str(ROOT / "scenarios" / "heavy_cover.cps"))
    huge = replace(model, novelties=(Novelty("huge", "a cover of 1e308 kg", (SetProperty("cover", "mass", 1e308),)),))
    with pytest.raises(InputError, match="not physical before any action.*cover position is"):
        run_scenario(huge, "huge", Options(seed=0, max_episodes=2), tmp_path)


def test_a_skill_cannot_run_for_ever_and_a_controller_novelty_stays_in_range():
    from cpsdsl.sim.world import SKILL_BUDGET_S, PyBulletWorld as World

    model = load(str(ROOT / "scenarios" / "heavy_cover.cps"))
    world = World(model.world("heavier"))
    try:
        t0 = world.sim_time
        result = world.execute(model.action("push"), ("cover", "loc_a"), {"rate": 1.0, "movement_magnitude": 5.0})
        assert not result.ok and "budget" in result.message
        assert result.sim_s <= 2 * SKILL_BUDGET_S + 1 and world.sim_time - t0 == pytest.approx(result.sim_s)
        world.observe()  # the world is still physical and observable
    finally:
        world.close()
    fast = replace(model.world(None), controller_changes=(ControllerChange("push", "rate", 1e6, scale=True),))
    world = World(fast)
    try:
        result = world.execute(model.action("push"), ("cover", "loc_a"), {})
        assert result.ok and result.sim_s > 1.0  # executed at 150 cm/s (the range's top), not as a jump
    finally:
        world.close()


def test_cli_reports_unphysical_input_with_a_location_and_no_traceback(folder):
    Path("s.cps").write_text(HEAVY.replace("cover.mass = 6.0", "cover.mass = 1e308"))
    proc = subprocess.run([sys.executable, "-m", "cpsdsl", "run", "s.cps", "--json"], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 1 and "not physical" in proc.stderr and "Traceback" not in proc.stderr
    assert not proc.stdout.strip() or json.loads(proc.stdout)


def test_an_init_fact_the_world_does_not_show_ends_the_run_with_a_reason(folder):
    text = HEAVY.replace("goal not at(cover, loc_a)", "init shaken(cup)\ngoal shaken(cup)")
    Path("s.cps").write_text(text)
    proc = subprocess.run([sys.executable, "-m", "cpsdsl", "run", "s.cps", "--json", "--out", "run"],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 1, proc.stderr
    summary = json.loads(proc.stdout)
    assert not summary["solved"] and "the plan is empty" in summary["end"] and summary["episodes"] == 1
