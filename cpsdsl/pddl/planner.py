"""Fast Downward behind one function: PDDL text in, a plan (or a clear error) out.

The planner is the real one shipped by the `up-fast-downward` wheel, run as a
subprocess in a scratch directory (it writes `output.sas` and `sas_plan` in
its working directory).  Errors are named so callers can tell "no plan exists"
from "the planner ran out of time" from "the planner is not installed".
"""

from __future__ import annotations

import importlib.util
import re
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from . import ir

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


_STEP = re.compile(r"\(\s*([a-z][a-z0-9_\-]*)((?:\s+[a-z][a-z0-9_\-]*)*)\s*\)")
_COST = re.compile(r";\s*cost\s*=\s*([0-9]+(?:\.[0-9]+)?)\b.*")
_COST_WORD = re.compile(r";\s*cost\b")  # a cost line that is not `; cost = N` is no comment


def parse_plan(text: str) -> tuple[tuple[Step, ...], float]:
    """Steps and cost of a `sas_plan` file: `(name a b)` lines and a `; cost = N` comment.

    Anything else is the planner misbehaving, not a plan to act on:
    PlannerError('error') naming the line, never a half-read plan."""
    steps, cost = [], 0.0
    for n, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip().lower()
        step, total = _STEP.fullmatch(line), _COST.fullmatch(line)
        if step:
            steps.append(Step(step.group(1), tuple(step.group(2).split())))
        elif total:
            cost = float(total.group(1))
        elif line and (not line.startswith(";") or _COST_WORD.match(line)):
            raise PlannerError("error", f"the planner's plan is malformed at line {n}: {raw.strip()[:80]!r}")
    return tuple(steps), cost


def check_plan(p: Plan, domain: ir.DomainIR, problem: ir.ProblemIR) -> Plan:
    """`p` if every step is an action of `domain`, with its arity, on objects the problem
    declares; PlannerError('error') otherwise, so a bad plan is never executed."""
    arity = {a.name: len(a.params) for a in domain.actions}
    objects = {name for name, _ in problem.objects} | {name for name, _ in domain.constants}
    for i, step in enumerate(p.steps, start=1):
        if step.name not in arity:
            raise PlannerError("error", f"step {i} of the planner's plan is `{step}`: the domain has no action `{step.name}`")
        if len(step.args) != arity[step.name]:
            raise PlannerError("error", f"step {i} of the planner's plan is `{step}`: `{step.name}` takes "
                                        f"{arity[step.name]} argument(s), not {len(step.args)}")
        unknown = [a for a in step.args if a not in objects]
        if unknown:
            raise PlannerError("error", f"step {i} of the planner's plan is `{step}`: no object `{unknown[0]}`")
    return p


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
