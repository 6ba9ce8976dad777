"""Hold every run directory of a bench to the learned-PDDL standard (issue 9).

    python bench/validate_runs.py DIR

For each DIR/runs/*/: the strict `pddl` package parses domain.learned.pddl and
problem.learned.pddl, cpsdsl's validator finds nothing, and Fast Downward
(astar(lmcut()), cost-optimal) plans them; for a solved trial the plan ends
with the goal's achiever.  Prints one line per failure and a tally; exit 1 if
any run directory fails.
"""

from __future__ import annotations

import json
import sys
from collections import Counter
from pathlib import Path

from pddl import parse_domain, parse_problem

from cpsdsl.pddl.planner import PlannerError, plan
from cpsdsl.pddl.read import read_file
from cpsdsl.pddl.validate import InvalidPDDL, check_domain, check_problem


def check(run: Path) -> str | None:
    """None if the run directory's learned PDDL is valid and plans; else what is wrong."""
    domain, problem = run / "domain.learned.pddl", run / "problem.learned.pddl"
    try:
        parse_domain(domain)
        parse_problem(problem)
        d = read_file(domain)
        check_domain(d)
        check_problem(read_file(problem), d)
        steps = plan(domain.read_text(), problem.read_text(), search="astar(lmcut())").steps
    except (InvalidPDDL, PlannerError, Exception) as e:  # report every kind of failure, keep going
        return f"{type(e).__name__}: {str(e).splitlines()[0] if str(e) else ''}"
    summary = json.loads((run / "summary.json").read_text())
    if summary["solved"] and not set(summary["success_actions"]) <= {s.name for s in steps}:
        return f"the learned domain does not plan the success actions {summary['success_actions']}: {steps}"
    return None


def main(out: str) -> int:
    tally: Counter = Counter()
    for run in sorted(Path(out, "runs").iterdir()):
        if not (run / "domain.learned.pddl").exists():
            continue
        problem = check(run)
        tally["valid" if problem is None else "invalid"] += 1
        if problem:
            print(f"{run.name}: {problem}")
    print(f"{tally['valid']} valid, {tally['invalid']} invalid learned domains in {out}/runs")
    return 1 if tally["invalid"] else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
