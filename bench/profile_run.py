"""Where a whole run's wall time goes (issue 25): the numbers of docs/results.md, "Overhead".

    python bench/profile_run.py [--strategy informed] [--seed 0] SCENARIO ...

For each scenario (its default novelty, PyBullet) two runs of `cpsdsl run`, in this process:
1. a plain one, timed: its simulated seconds (summary `sim_s_total`) per wall second, against
   raw `stepSimulation` of the same scene at rest measured right after it (as bench/bench_sim.py
   does); the share of its wall time spent inside `stepSimulation` (the same steps, so the fair
   figure: a moving arm in contact costs more a step than a scene at rest); and its planning
   share (`planning_wall_s` / `wall_s`);
2. the same run under cProfile, whose wall time is split into the parts below, each the time
   spent inside one group of functions (they do not nest into one another; "rest" is what no
   group claims: the agent's loop, skills' own Python, imports, parsing).

The profiler slows Python more than C, so the shares of (2) overstate Python's parts; the
ratio of (1) is the figure to compare.  Other work shares the cores: compare before and after
in one session.  The plan memo is emptied before each run, so each plans as a fresh process.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import tempfile
import time
from pathlib import Path

import pybullet as p

from cpsdsl.cps.options import Options
from cpsdsl.cps.run import run_scenario
from cpsdsl.lang import load
from cpsdsl.pddl import planner
from cpsdsl.sim.world import PyBulletWorld

RAW_STEPS = 3000

# part -> (file suffix, function name) whose cumulative time it is; C functions by their name
PARTS: dict[str, tuple[tuple[str, str], ...]] = {
    "physics stepping": (("~", "<built-in method pybullet.stepSimulation>"),),
    "planning": (("pddl/planner.py", "solve"), ("pddl/planner.py", "probe")),
    "IK": (("~", "<built-in method pybullet.calculateInverseKinematics>"),),
    "perception": (("sim/perceive.py", "snapshot"), ("ground.py", "check_physical")),
    "grounding evaluation": (("ground.py", "observe"), ("ground.py", "feed"), ("ground.py", "score")),
    "state save/restore": tuple(("~", f"<built-in method pybullet.{f}>")
                                for f in ("saveState", "restoreState", "removeState", "saveBullet")),
    "trace writing": (("cps/trace.py", "add"), ("cps/trace.py", "write")),
    "view": (("cpsdsl/view.py", "__call__"),),
    "scene loading": (("~", "<built-in method pybullet.loadURDF>"),),
}


def parts(stats: pstats.Stats) -> dict[str, float]:
    """Cumulative seconds per part of PARTS."""
    out = dict.fromkeys(PARTS, 0.0)
    for (file, _line, func), (_cc, _nc, _tt, ct, _callers) in stats.stats.items():  # type: ignore[attr-defined]
        for part, names in PARTS.items():
            if any(file.endswith(f) and func == n for f, n in names):
                out[part] += ct
    return out


def raw_x_realtime(model, novelty) -> float:
    """Simulated seconds per wall second of plain stepping of the scene at rest."""
    world = PyBulletWorld(model.world(novelty))
    t0 = time.perf_counter()
    for _ in range(RAW_STEPS):
        p.stepSimulation(physicsClientId=world.client)
    rate = RAW_STEPS * 1 / 240 / (time.perf_counter() - t0)
    world.close()
    return rate


def stepping_timed(call, *args) -> tuple[dict, float, float]:
    """`call(*args)`'s result, its wall seconds and the seconds of them inside `stepSimulation`."""
    inside = [0.0]
    step = p.stepSimulation

    def timed_step(*a, **k):
        t = time.perf_counter()
        step(*a, **k)
        inside[0] += time.perf_counter() - t

    p.stepSimulation = timed_step
    t0 = time.perf_counter()
    try:
        out = call(*args)
    finally:
        p.stepSimulation = step
    return out, time.perf_counter() - t0, inside[0]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("files", nargs="+")
    ap.add_argument("--strategy", default="informed")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, help="where the run directories go (default: a temporary folder)")
    args = ap.parse_args()
    folder = args.out or Path(tempfile.mkdtemp(prefix="cpsdsl-profile-"))
    print(f"run directories: {folder}")
    for file in args.files:
        model = load(file)
        novelty = model.default_novelty()
        opts = Options(seed=args.seed, strategy=args.strategy)
        planner._MEMO.clear()
        s, wall, stepping = stepping_timed(run_scenario, model, novelty, opts, folder / f"{Path(file).stem}-plain")
        raw = raw_x_realtime(model, novelty)
        run_rate = s["sim_s_total"] / wall
        print(f"\n{s['scenario']} ({args.strategy}, seed {args.seed}): NOE {s['noe']}, variants "
              f"{s['variant_executions']}, {s['sim_s_total']:.1f} simulated s in {wall:.1f} wall s = "
              f"{run_rate:.1f}x real time; raw stepping {raw:.1f}x; ratio {run_rate / raw:.2f}; inside "
              f"stepSimulation {100 * stepping / wall:.1f} %; planning "
              f"{s['planning_wall_s']:.2f} s = {100 * s['planning_wall_s'] / s['wall_s']:.1f} % of the run")
        planner._MEMO.clear()
        prof = cProfile.Profile()
        t0 = time.perf_counter()
        prof.runcall(run_scenario, model, novelty, opts, folder / f"{Path(file).stem}-profiled")
        total = time.perf_counter() - t0
        shares = parts(pstats.Stats(prof))
        shares["rest"] = total - sum(shares.values())
        print(f"  profiled: {total:.1f} wall s")
        for part, sec in shares.items():
            print(f"  {part:22} {sec:7.2f} s  {100 * sec / total:5.1f} %")


if __name__ == "__main__":
    main()
