"""Reproducibility hardening (issue 24): a saved world comes back as the state it was, and a
killed or interrupted process says so and leaves nothing behind.

A step leaves a multibody's link frames one step behind its joints, where restoreState
puts them at the joints: a variant replayed from its context (reached by stepping) once
aimed a pull a hair apart from the run (whose variant ran after a restore) and came out
otherwise.  Each mechanism shape here is moved, saved mid-motion, moved otherwise, restored,
and must be seen and move on exactly (bit for bit) as the first time.
"""

import pybullet as p
import pytest

from cpsdsl import catalog
from cpsdsl.lang import load
from conftest import ROOT

MECHANISMS = {"lever1": "lever()", "drawer1": "drawer()", "door1": "door()", "knob1": "knob()", "btn1": "button(0.06)"}
TYPES = {"lever1": "toggle", "drawer1": "cabinet", "door1": "cupboard", "knob1": "dial", "btn1": "switch"}
AT = {"lever1": (0.45, 0.30), "drawer1": (0.50, 0.10), "door1": (0.50, -0.15), "knob1": (0.32, -0.30),
      "btn1": (0.30, 0.12)}
# free joints (no friction, no detent), one damped: what moves keeps moving, and the damper's motor is exercised
LOOSE = {"lever1": "pivot", "drawer1": "slide", "door1": "hinge", "knob1": "dial", "btn1": "plunger"}


def _scenario() -> str:
    lines = ["scenario mechanisms", "use workshop", "robot panda at (0.0, 0.0)",
             "table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5"]
    lines += [f"entity {n} : {TYPES[n]} {shape} static at {AT[n]} friction 1.0" for n, shape in MECHANISMS.items()]
    lines += ["goal drawer_open(drawer1)", 'novelty loose "free joints" {']
    lines += [f"  {n}.{j}.friction = 0" for n, j in LOOSE.items()]
    lines += ["  btn1.plunger.detent = 0", "  door1.hinge.damping = 0.02", "}"]
    return "\n".join(lines) + "\n"


def test_every_mechanism_shape_is_covered():
    assert {s for s, k in catalog.SHAPES.items() if k.joints} == {v.split("(")[0] for v in MECHANISMS.values()}


@pytest.fixture(scope="module")
def world(tmp_path_factory):
    from cpsdsl.sim.world import PyBulletWorld

    path = tmp_path_factory.mktemp("mech") / "mechanisms.cps"
    path.write_text(_scenario())
    model = load(path, (str(ROOT / "domains"),))
    w = PyBulletWorld(model.world(model.check_novelty("loose")))
    yield w
    w.close()


def _kick(world, name: str, speed: float) -> None:
    body, index = world.scene.bodies[name], world.scene.joints[(name, LOOSE[name])]
    q = p.getJointState(body, index, physicsClientId=world.client)[0]
    p.resetJointState(body, index, q, targetVelocity=speed, physicsClientId=world.client)


def _seen(world, name: str) -> tuple:
    """What perception and the skills read of the mechanism: its joint and every link's frame and box."""
    c, body = world.client, world.scene.bodies[name]
    links = range(p.getNumJoints(body, physicsClientId=c))
    return (p.getJointState(body, world.scene.joints[(name, LOOSE[name])], physicsClientId=c)[:2],
            tuple(p.getLinkState(body, k, physicsClientId=c)[:6] for k in links),
            tuple(p.getAABB(body, k, physicsClientId=c) for k in (-1, *links)),
            world.perception.body(name), world.perception.handle(name))


def _run(world, name: str, steps: int) -> list:
    out = []
    for _ in range(steps):
        world._step()
        out.append(_seen(world, name))
    return out


@pytest.mark.parametrize("name", sorted(MECHANISMS))
def test_a_state_saved_mid_motion_is_restored_exactly(world, name):
    world.reset()
    _kick(world, name, 2.0)
    _run(world, name, 12)  # steps that moved the joint
    token = world.save()
    assert _seen(world, name)[0][1] != 0.0, "the joint should still be moving when saved"
    saved = _seen(world, name)
    first = _run(world, name, 150)
    _kick(world, name, -3.0)  # other motion, then back
    _run(world, name, 60)
    world.restore(token)
    assert _seen(world, name) == saved
    assert _run(world, name, 150) == first
    world.discard(token)


def test_a_variant_after_a_restore_is_the_variant_run_straight_on(tmp_path):
    """The found case, end to end: a pull of a door from a state reached by stepping (as a replay
    runs it) and from the same state restored after another pull (as the agent ran it)."""
    from cpsdsl.sim.world import PyBulletWorld

    path = tmp_path / "door.cps"
    path.write_text("scenario door\nuse workshop\nrobot panda at (0.0, 0.0)\n"
                    "table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5\n"
                    "entity door1 : cupboard door() static at (0.50, -0.15) friction 1.0\n"
                    "goal door_open(door1)\n")
    model = load(path, (str(ROOT / "domains"),))
    world = PyBulletWorld(model.world(None))
    try:
        door = model.action("open_door")
        _kick(world, "door1", 0.05)  # the door creeping, as one is after a skill nearby
        world._step()
        token = world.save()
        poses = []
        world.watch(lambda: poses.append(world.arm.tool().tolist()))
        straight = world.execute(door, ("door1",), {"movement_magnitude": 0.02})
        first, poses[:] = list(poses), []
        world.restore(token)
        again = world.execute(door, ("door1",), {"movement_magnitude": 0.02})
        assert (again.ok, again.sim_s, poses) == (straight.ok, straight.sim_s, first)
    finally:
        world.close()
