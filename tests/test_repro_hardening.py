"""Reproducibility hardening (issue 24): a saved world comes back as the state it was, and a
killed or interrupted process says so and leaves nothing behind.

A step leaves a multibody's link frames one step behind its joints, where restoreState
puts them at the joints: a variant replayed from its context (reached by stepping) once
aimed a pull a hair apart from the run (whose variant ran after a restore) and came out
otherwise.  Each mechanism shape here is moved, saved mid-motion, moved otherwise, restored,
and must be seen and move on exactly (bit for bit) as the first time.
"""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pybullet as p
import pytest

from cpsdsl import catalog
from cpsdsl.lang import load
from conftest import ROOT, interruptible, working_in

pytestmark = pytest.mark.physics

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


OPERATE = {"lever1": "throw_lever", "drawer1": "open_drawer", "door1": "open_door", "knob1": "turn_on",
           "btn1": "press_switch"}


@pytest.mark.parametrize("name", sorted(MECHANISMS))
def test_the_symbolic_world_restores_a_moved_mechanism_exactly(tmp_path, name):
    """The symbolic backend's token, held to the same rule: after its mechanism moved, saved,
    everything else operated, restored: seen as saved, and the next action comes out as the first time."""
    from cpsdsl.symbolic.rules import load_rules
    from cpsdsl.world import open_world

    path = tmp_path / "mechanisms.cps"
    path.write_text(_scenario())
    model = load(path, (str(ROOT / "domains"),))
    world = open_world("symbolic", model.world(None), rules=load_rules(ROOT / "scenarios" / "workshop.rules.yaml"))
    run = lambda n: world.execute(model.action(OPERATE[n]), (n,), {})  # noqa: E731
    others = [n for n in sorted(MECHANISMS) if n != name]
    run(name)
    token, saved = world.save(), world.snapshot()
    first = run(others[0]), world.snapshot(), world.observe()
    for n in (name, *others):
        run(n)
    world.restore(token)
    assert world.snapshot() == saved
    assert (run(others[0]), world.snapshot(), world.observe()) == first


# ---- signals and scratch folders ------------------------------------------------------------------

CPSDSL = [sys.executable, "-m", "cpsdsl"]
SYMBOLIC = [str(ROOT / "scenarios" / "burner.cps"), "--rules", str(ROOT / "scenarios" / "kitchen.rules.yaml")]


def _start(args: list[str], tmp: Path) -> subprocess.Popen:
    """A cpsdsl command in a session of its own (so a Ctrl-C can be sent to its group, as a terminal
    does), its temporary folders in `tmp`."""
    return subprocess.Popen(CPSDSL + args, env={**os.environ, "TMPDIR": str(tmp)}, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True, start_new_session=True, preexec_fn=interruptible)


def _wait_for(proc: subprocess.Popen, ready, within_s: float = 300.0) -> None:
    deadline = time.monotonic() + within_s
    while not ready():
        assert proc.poll() is None and time.monotonic() < deadline, "the command ended before it could be stopped"
        time.sleep(0.01)


def _planning(tmp: Path) -> bool:
    return any(f.name.startswith("cpsdsl-fd-") for f in tmp.iterdir())


def _left(tmp: Path, within_s: float = 5.0) -> tuple[list[str], list[str]]:
    """Planner folders left in `tmp`, and processes still working in one `within_s` on (a killed
    process takes a moment to go)."""
    deadline = time.monotonic() + within_s
    while True:
        inside = working_in(tmp)
        if not inside or time.monotonic() > deadline:
            return [f.name for f in tmp.iterdir() if f.name.startswith("cpsdsl-fd-")], inside
        time.sleep(0.1)


@pytest.mark.parametrize("signum, code, word", [(signal.SIGTERM, 143, "terminated"),
                                                (signal.SIGINT, 130, "interrupted")])
def test_a_stopped_bench_exits_as_run_does_and_keeps_its_trials(tmp_path, signum, code, word):
    """SIGTERM 143, Ctrl-C 130 (as `run` and the README say), stopped while a worker plans: the
    finished trials stay for --resume, and no planner folder or process is left."""
    from cpsdsl.bench.rows import load_rows

    out, tmp = tmp_path / "bench", tmp_path / "tmp"
    tmp.mkdir()
    proc = _start(["bench", *SYMBOLIC, "--world-backend", "symbolic", "--trials", "4", "--workers", "1",
                   "--max-episodes", "3", "--out", str(out)], tmp)
    _wait_for(proc, lambda: load_rows(out) and _planning(tmp))
    if signum == signal.SIGINT:
        os.killpg(proc.pid, signum)  # Ctrl-C reaches the whole foreground group
    else:
        proc.send_signal(signum)  # `kill`, `timeout`: the parent only
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == code, err
    assert f"cpsdsl: {word};" in err and "--resume" in err and "Traceback" not in err
    rows = load_rows(out)
    assert 1 <= len(rows) < 4 and all(r["status"] == "ok" for r in rows)
    assert _left(tmp) == ([], [])


def test_a_run_stopped_while_it_plans_leaves_no_planner_folder_or_process(tmp_path):
    out, tmp = tmp_path / "run", tmp_path / "tmp"
    tmp.mkdir()
    proc = _start(["run", *SYMBOLIC, "--backend", "symbolic", "--out", str(out), "--json"], tmp)
    _wait_for(proc, lambda: (out / "trace.jsonl").exists() and _planning(tmp))  # a planner call of the run itself
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 143 and "Traceback" not in err, err
    assert _left(tmp) == ([], [])


def test_a_planner_timeout_leaves_no_search_running(tmp_path, monkeypatch):
    """Fast Downward's driver starts its search as a process of its own: killing the driver alone
    (a timeout, Ctrl-C, SIGTERM) once left the search running in a removed folder."""
    import tempfile

    from cpsdsl.pddl import planner

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    n = 40  # blind search over 2^40 states
    domain = (f"(define (domain d) (:requirements :strips) (:predicates {' '.join(f'(p{i})' for i in range(n))})"
              + "".join(f"(:action a{i} :parameters () :precondition (and) :effect (p{i}))" for i in range(n)) + ")")
    problem = f"(define (problem q) (:domain d) (:init) (:goal (and {' '.join(f'(p{i})' for i in range(n))})))"
    with pytest.raises(planner.PlannerError, match="no plan within"):
        planner.plan(domain, problem, "astar(blind())", timeout_s=3)
    assert _left(tmp_path, within_s=1.0) == ([], [])  # killed at once, not when its next output finds no reader
