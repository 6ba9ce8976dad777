"""The written World interface (`cpsdsl.world`), held against every registered backend.

The same assertions for PyBullet, MuJoCo (skipped where `mujoco`, an extra, is missing) and the
symbolic backend: what a new backend
must pass before the agent may run on it (add its name to BACKENDS and it is
tested here too).
"""

from dataclasses import replace

import pytest

from cpsdsl.ground import Snapshot
from cpsdsl.lang import load
from cpsdsl.model import ControllerChange, Fact
from cpsdsl.world import BACKENDS, World, controller_values, open_world
from conftest import ROOT

pytestmark = pytest.mark.physics

BURNER = load(ROOT / "scenarios/burner.cps")


@pytest.fixture(scope="module", params=sorted(BACKENDS))
def world(request):
    if request.param == "mujoco":
        pytest.importorskip("mujoco", reason="the mujoco backend is an extra: pip install '.[mujoco]'")
    w = open_world(request.param, BURNER.world("needs_button"))
    yield w
    w.close()


def test_a_backend_offers_every_method_of_the_interface(world):
    assert isinstance(world, World)
    assert isinstance(world.snapshot(), Snapshot)
    assert world.objects() == BURNER.world("needs_button").objects()


def test_a_backend_names_itself_and_scores_atoms_as_it_observes_them(world):
    d = world.describe()
    assert d["backend"] in BACKENDS and world.__class__.__name__ == BACKENDS[d["backend"]].split(":")[1]
    assert isinstance(d["engine"], str) and d["engine"]
    world.reset()
    atoms = world.observe()
    probe = [Fact("covered", ("cup",)), Fact("powered", ("burner",)), Fact("at", ("cover", "loc_a"))]
    scores = world.scores(probe)
    assert {f: s.margin >= 0 for f, s in scores.items()} == {f: f in atoms for f in probe}


def test_observe_execute_save_restore_reset_discard_and_the_clock(world):
    world.reset()
    zero = world.observe()
    assert Fact("covered", ("cup",)) in zero and Fact("powered", ("burner",)) not in zero
    token = world.save()
    t0 = world.sim_time
    push = BURNER.action("push")
    result = world.execute(push, ("r_btn", "loc_e"), {"orientation": 90.0})  # a press from above
    assert result.ok and result.sim_s > 0 and world.sim_time == pytest.approx(t0 + result.sim_s)
    pressed = world.observe()
    assert Fact("pressed", ("r_btn",)) in pressed and Fact("powered", ("burner",)) in pressed
    world.restore(token)  # exact, latch memory included; the clock does not rewind
    assert world.observe() == zero and world.sim_time >= t0 + result.sim_s
    world.execute(push, ("r_btn", "loc_e"), {"orientation": 90.0})
    assert world.observe() == pressed
    world.reset()
    assert world.observe() == zero
    world.discard(token)


def test_a_packed_state_restores_exactly_in_another_world_of_the_same_model(world):
    """`pack`/`unpack` (parallel rollouts, cps/pool.py): a state reached by acting, restored in a
    fresh world, gives the same rollout to the last bit as restoring it where it was saved."""
    world.reset()
    world.execute(BURNER.action("uncover_obj"), ("cup", "cover", "loc_a"), {})
    token = world.save()
    data = world.pack(token)
    assert isinstance(data, bytes)
    push = BURNER.action("push")
    settings = {"orientation": 60.0, "rate": 40.0, "movement_magnitude": 0.2}

    def rollout(w, t):
        w.restore(t)
        result = w.execute(push, ("cup", "loc_a"), settings)
        snap = w.snapshot()
        return result, w.observe(), {n: b.pos for n, b in snap.bodies.items()}, snap.joints

    here = rollout(world, token)
    other = open_world(world.describe()["backend"], BURNER.world("needs_button"))
    try:
        other.execute(push, ("r_btn", "loc_e"), {"orientation": 90.0})  # another history before
        there = rollout(other, other.unpack(data))
    finally:
        other.close()
    assert there == here and here[0].sim_s > 0
    world.discard(token)


def test_a_controller_failure_is_a_result_not_an_exception(world):
    world.reset()
    # a static plate cannot be carried: PyBullet's fingers close through it (the grasp missed), MuJoCo's
    # jam on it and it does not rise (it slipped out); either way the controller says so
    result = world.execute(BURNER.action("put_on_burner"), ("burner", "cup"), {})
    assert not result.ok and result.message


def test_controller_novelties_and_units_are_resolved_before_any_backend_sees_them():
    push = BURNER.action("push")
    weakened = replace(BURNER.world(None), controller_changes=(ControllerChange("push", "rate", 0.5, scale=True),
                                                               ControllerChange("push", "orientation", 500.0)))
    si = controller_values(weakened, push, {"rate": 10.0})
    assert si["rate"] == pytest.approx(0.05)  # 10 cm/s halved, in m/s
    assert si["orientation"] == pytest.approx(3.141592653589793)  # pinned, clamped to 180 deg, in rad
    assert si["movement_magnitude"] == pytest.approx(0.13)
