"""Benchmark (not a test): Fast Downward's translator per plan, warm (a child of the fork server,
`planner.WarmTranslator`) against its own process, alternating in one run so that both see the
same load: the median wall time per translation of each, and their ratio.

    python bench/translator.py [SCENARIO ...] [--rounds N]
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

from cpsdsl.lang import load
from cpsdsl.pddl import planner
from cpsdsl.pddl.compile import compile_model

ROOT = Path(__file__).resolve().parents[1]


def once(build: Path, domain: str, problem: str, warm: bool) -> float:
    """Wall seconds of one translation of the two texts, in a scratch folder as `planner.plan` makes."""
    with tempfile.TemporaryDirectory(prefix="cpsdsl-fd-") as tmp:
        d, p = Path(tmp, "domain.pddl"), Path(tmp, "problem.pddl")
        d.write_text(domain)
        p.write_text(problem)
        planner.WARM = warm
        start = time.perf_counter()
        done = planner._translate(build, [str(d), str(p)], tmp, planner.DEFAULT_TIMEOUT_S)
        wall = time.perf_counter() - start
        assert done.returncode == 0, done.stdout[-300:]
    return wall


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("scenarios", nargs="*", default=["heavy_cover", "light_cover", "burner"])
    ap.add_argument("--rounds", type=int, default=10)
    a = ap.parse_args()
    build = planner._components(planner.fast_downward_script())
    assert build is not None
    once(build, planner._PROBE_DOMAIN, planner._PROBE_PROBLEM, True)  # the server's start, once a process
    for name in a.scenarios:
        domain, problem = compile_model(load(str(ROOT / "scenarios" / f"{name}.cps")), None)
        walls: dict[bool, list[float]] = {True: [], False: []}
        for _ in range(a.rounds):
            for warm in (False, True):
                walls[warm].append(once(build, domain, problem, warm))
        cold, warm = statistics.median(walls[False]), statistics.median(walls[True])
        print(f"{name}: translator wall per plan, median of {a.rounds}: own process {cold * 1e3:.0f} ms, "
              f"warm {warm * 1e3:.0f} ms, ratio {cold / warm:.1f}x; os.getloadavg {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
