"""Benchmark (not a test): how fast the simulated world runs.

For each scenario: simulated seconds per wall second of its full plan
executed with default controllers, against raw `stepSimulation` (no IK, no
perception) of the same scene -- (a) stepped at rest from time zero, and
(b) the same trajectory, i.e. the share of the run's wall time spent inside
`stepSimulation` (a moving arm in contact costs more per step than a scene
at rest, so (b) is the fair overhead figure).  Goal: ratio >= 0.7.  Also the
wall time of one full observation (goal < 2 ms).

    python bench/bench_sim.py
"""

from __future__ import annotations

import time
from pathlib import Path

import pybullet as p

from cpsdsl.lang import load
from cpsdsl.pddl.compile import compile_model
from cpsdsl.pddl.planner import plan
from cpsdsl.sim.world import PyBulletWorld

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ("heavy_cover", "light_cover", "burner")
RAW_STEPS = 5000
OBSERVATIONS = 500


def original_plan(model) -> tuple:
    """Fast Downward's plan for the scenario's original world."""
    domain, problem = compile_model(model, None)
    return tuple((s.name, s.args) for s in plan(domain, problem).steps)


def bench(name: str) -> dict[str, float]:
    model = load(str(ROOT / "scenarios" / f"{name}.cps"))
    steps = original_plan(model)
    world = PyBulletWorld(model)
    stepping = [0.0]
    step = p.stepSimulation

    def timed_step(*args, **kwargs):
        t = time.perf_counter()
        step(*args, **kwargs)
        stepping[0] += time.perf_counter() - t

    p.stepSimulation = timed_step
    t0, wall0 = world.sim_time, time.perf_counter()
    try:
        for action, args in steps:
            world.execute(model.action(action), args, {})
    finally:
        p.stepSimulation = step
    wall = time.perf_counter() - wall0
    skills = (world.sim_time - t0) / wall

    world.reset()
    wall0 = time.perf_counter()
    for _ in range(RAW_STEPS):
        p.stepSimulation(physicsClientId=world.client)
    raw = RAW_STEPS / 240 / (time.perf_counter() - wall0)

    wall0 = time.perf_counter()
    for _ in range(OBSERVATIONS):
        world.observe()
    observe_ms = (time.perf_counter() - wall0) / OBSERVATIONS * 1e3
    world.close()
    return {
        "skills_x_realtime": skills,
        "raw_x_realtime": raw,
        "ratio": skills / raw,
        "physics_share": stepping[0] / wall,
        "observe_ms": observe_ms,
    }


if __name__ == "__main__":
    print(
        f"{'scenario':12} {'skills sim-s/wall-s':>20} {'raw (at rest)':>14} {'ratio':>6} "
        f"{'same-trajectory ratio':>22} {'observe ms':>11}"
    )
    for name in SCENARIOS:
        r = bench(name)
        print(
            f"{name:12} {r['skills_x_realtime']:20.1f} {r['raw_x_realtime']:14.1f} {r['ratio']:6.2f} "
            f"{r['physics_share']:22.2f} {r['observe_ms']:11.3f}"
        )
