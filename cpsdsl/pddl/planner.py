"""Fast Downward behind one function: PDDL text in, a plan (or a clear error) out.

The planner is the real one shipped by the `up-fast-downward` wheel, run as a
subprocess in a scratch directory (it writes `output.sas` and `sas_plan` in
its working directory).  Errors are named so callers can tell "no plan exists"
from "the planner ran out of time" from "the planner is not installed".
"""

from __future__ import annotations

import importlib.util
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

DEFAULT_SEARCH = "astar(lmcut())"  # optimal, respects action costs; the scenarios are small
DEFAULT_TIMEOUT_S = 60.0

# Fast Downward driver exit codes (driver/returncodes.py of Fast Downward)
_UNSOLVABLE = {10, 11, 12}
_OUT_OF_TIME = {23}
_OUT_OF_MEMORY = {22, 24}


class PlannerError(Exception):
    """The planner could not produce a plan; `kind` says why."""

    def __init__(self, kind: str, message: str):
        super().__init__(message)
        self.kind = kind  # "unsolvable" | "timeout" | "missing" | "error"


@dataclass(frozen=True)
class Step:
    name: str
    args: tuple[str, ...]

    def __str__(self) -> str:
        return f"{self.name}({', '.join(self.args)})"


@dataclass(frozen=True)
class Plan:
    steps: tuple[Step, ...]
    cost: float
    wall_s: float


def fast_downward_script() -> Path:
    """Where `fast-downward.py` is installed; PlannerError('missing') if nowhere."""
    spec = importlib.util.find_spec("up_fast_downward")
    if spec is None or not spec.submodule_search_locations:
        raise PlannerError("missing", "Fast Downward is not installed: pip install up-fast-downward")
    script = Path(spec.submodule_search_locations[0]) / "downward" / "fast-downward.py"
    if not script.is_file():
        raise PlannerError("missing", f"Fast Downward driver not found at {script}")
    return script


def parse_plan(text: str) -> tuple[tuple[Step, ...], float]:
    """Steps and cost of a `sas_plan` file: `(name a b)` lines and a `; cost = N` comment."""
    steps, cost = [], 0.0
    for line in text.splitlines():
        line = line.strip()
        if line.startswith("(") and line.endswith(")"):
            words = line[1:-1].split()
            steps.append(Step(words[0], tuple(words[1:])))
        elif line.startswith("; cost ="):
            cost = float(line.split("=")[1].split()[0])
    return tuple(steps), cost


def plan(domain: str, problem: str, search: str = DEFAULT_SEARCH, timeout_s: float = DEFAULT_TIMEOUT_S) -> Plan:
    """Solve `problem` in `domain` (PDDL texts) with Fast Downward."""
    script = fast_downward_script()
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="cpsdsl-fd-") as tmp:
        d, p = Path(tmp, "domain.pddl"), Path(tmp, "problem.pddl")
        d.write_text(domain)
        p.write_text(problem)
        cmd = [sys.executable, str(script), "--plan-file", "sas_plan", str(d), str(p), "--search", search]
        try:
            proc = subprocess.run(cmd, cwd=tmp, capture_output=True, text=True, timeout=timeout_s)
        except subprocess.TimeoutExpired:
            raise PlannerError("timeout", f"Fast Downward found no plan within {timeout_s:g} s") from None
        wall = time.perf_counter() - start
        if proc.returncode in _UNSOLVABLE:
            raise PlannerError("unsolvable", "the problem has no plan in this domain")
        if proc.returncode in _OUT_OF_TIME:
            raise PlannerError("timeout", "Fast Downward ran out of time")
        if proc.returncode in _OUT_OF_MEMORY:
            raise PlannerError("error", "Fast Downward ran out of memory")
        plan_file = Path(tmp, "sas_plan")
        if proc.returncode != 0 or not plan_file.is_file():
            tail = (proc.stderr or proc.stdout).strip().splitlines()[-5:]
            raise PlannerError("error", f"Fast Downward failed (exit {proc.returncode}): " + " | ".join(tail))
        steps, cost = parse_plan(plan_file.read_text())
    return Plan(steps, cost, wall)
