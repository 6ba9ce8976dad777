"""Where a whole run's time goes (issue 25): the numbers of docs/results.md, "Overhead".

    python bench/profile_run.py [--strategy informed] [--seed 0] [--cprofile] SCENARIO ...

For each scenario (its default novelty, PyBullet) a run of `cpsdsl run`'s loop in this process,
timed by the wall clock and by the CPU clocks (this process's, and Fast Downward's from its
ended children and the warm translator's; on a loaded machine the CPU figures are the steadier): its simulated seconds
(summary `sim_s_total`) per second, against raw `stepSimulation` of the same scene at rest
measured right after it (as bench/bench_sim.py does), and its CPU time split into the parts of
TIMED (a thread clock read around each call of the part's functions; none calls another's;
"rest" is what none claims: the agent's loop, the skills' own Python, the arm's commands).  A
moving arm in contact costs more a step than a scene at rest, so the share inside
`stepSimulation` is the fair overhead figure.  `--cprofile` adds the same run under cProfile,
split by function groups (PARTS): its hooks slow every Python call, so it overstates Python's
parts (the latch feed by about 3x); it is there to find the functions, not to weigh them.
The plan memo is emptied before each run, so each plans as a fresh process does.  Other work
shares the cores: compare before and after in one session.
"""

from __future__ import annotations

import argparse
import contextlib
import cProfile
import os
import pstats
import resource
import tempfile
import time
from pathlib import Path

import pybullet as p

from cpsdsl.cps.options import Options
from cpsdsl.cps.run import run_scenario
from cpsdsl.rundir.write import Trace
from cpsdsl.ground import Observer
from cpsdsl.lang import load
from cpsdsl.pddl import planner
from cpsdsl.sim.perceive import Perception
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
    "trace writing": (("rundir/write.py", "add"), ("rundir/write.py", "write")),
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


def raw_rates(model, novelty) -> tuple[float, float]:
    """Simulated seconds per wall second and per CPU second of plain stepping of the scene at rest."""
    world = PyBulletWorld(model.world(novelty))
    t0, c0 = time.perf_counter(), time.process_time()
    for _ in range(RAW_STEPS):
        p.stepSimulation(physicsClientId=world.client)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    world.close()
    return RAW_STEPS / 240 / wall, RAW_STEPS / 240 / cpu


def children_cpu() -> float:
    """CPU seconds of this process's children that have ended (Fast Downward's search), and of the
    running warm translator with its ended children (the translations it forked)."""
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    server = planner._WARM._proc
    warm = 0.0
    if server is not None and server.poll() is None:
        with contextlib.suppress(OSError):  # utime, stime, cutime, cstime, in clock ticks
            ticks = Path(f"/proc/{server.pid}/stat").read_text().rsplit(")", 1)[1].split()[11:15]
            warm = sum(map(int, ticks)) / os.sysconf("SC_CLK_TCK")
    return r.ru_utime + r.ru_stime + warm


# part -> the (owner, attribute) callables whose CPU time it is; none calls another's
TIMED = {
    "physics stepping": ((p, "stepSimulation"),),
    "IK": ((p, "calculateInverseKinematics"),),
    "perception": ((Perception, "snapshot"),),
    "grounding evaluation": ((Observer, "observe"), (Observer, "feed"), (Observer, "score")),
    "state save/restore": tuple((p, f) for f in ("saveState", "restoreState", "removeState", "saveBullet")),
    "scene loading": ((p, "loadURDF"),),
    "planning (in this process)": ((planner.Planner, "solve"),),
    "trace writing": ((Trace, "add"), (Trace, "write")),
}


def cpu_timed(call, *args):
    """`call(*args)`'s result; its wall seconds; CPU seconds in all (this process and the planner's,
    from its ended children); CPU seconds per part of TIMED (this thread's clock around each call:
    about a microsecond a call, where cProfile's hooks slow every Python call); the planner's CPU."""
    spent = dict.fromkeys(TIMED, 0.0)
    saved = []
    for part, targets in TIMED.items():
        for owner, name in targets:
            real = getattr(owner, name, None)
            if real is None:  # an older tree (Observer.feed is new): before and after, one script
                continue
            saved.append((owner, name, real))
            setattr(owner, name, _clocked(real, spent, part))
    t0, c0, k0 = time.perf_counter(), time.process_time(), children_cpu()
    try:
        out = call(*args)
    finally:
        for owner, name, real in reversed(saved):
            setattr(owner, name, real)
    planning_cpu = children_cpu() - k0
    return out, time.perf_counter() - t0, time.process_time() - c0 + planning_cpu, spent, planning_cpu


def _clocked(real, spent: dict, part: str):
    def clocked(*a, **k):
        c = time.thread_time()
        try:
            return real(*a, **k)
        finally:
            spent[part] += time.thread_time() - c
    return clocked


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("files", nargs="+")
    ap.add_argument("--strategy", default="informed")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--cprofile", action="store_true", help="also the run under cProfile")
    ap.add_argument("--out", type=Path, help="where the run directories go (default: a temporary folder)")
    args = ap.parse_args()
    folder = args.out or Path(tempfile.mkdtemp(prefix="cpsdsl-profile-"))
    print(f"run directories: {folder}")
    for file in args.files:
        model = load(file)
        novelty = model.default_novelty()
        opts = Options(seed=args.seed, strategy=args.strategy)
        planner._MEMO.clear()
        s, wall, cpu, spent, plan_cpu = cpu_timed(run_scenario, model, novelty, opts,
                                                  folder / f"{Path(file).stem}-plain")
        raw_wall, raw_cpu = raw_rates(model, novelty)
        sim = s["sim_s_total"]
        print(f"\n{s['scenario']} ({args.strategy}, seed {args.seed}): NOE {s['noe']}, variants "
              f"{s['variant_executions']}, {sim:.1f} simulated s; load average {os.getloadavg()[0]:.1f}")
        print(f"  wall: {wall:.1f} s = {sim / wall:.1f}x real time; raw stepping {raw_wall:.1f}x; ratio "
              f"{sim / wall / raw_wall:.2f}; planning {s['planning_wall_s']:.2f} s = "
              f"{100 * s['planning_wall_s'] / s['wall_s']:.1f} %")
        print(f"  CPU:  {cpu:.1f} s = {sim / cpu:.1f}x real time; raw stepping {raw_cpu:.1f}x; ratio "
              f"{sim / cpu / raw_cpu:.2f}")
        spent["planning (Fast Downward)"] = plan_cpu
        spent["rest"] = cpu - sum(spent.values())
        for part, sec in spent.items():
            print(f"  CPU {part:27} {sec:7.2f} s  {100 * sec / cpu:5.1f} %")
        if not args.cprofile:
            continue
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
