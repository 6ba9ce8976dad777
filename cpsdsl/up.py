"""A bridge to Unified Planning: a scenario's PDDL and a run's learned domain as UP `Problem`s,
and plans across in both directions (docs/api.md, "Unified Planning").

cpsdsl writes PDDL text; UP reads it with its own parser (`PDDLReader`), so what a UP
engine, UP's validator or a UP-based tool sees is exactly what Fast Downward sees, with
no second compiler to drift.  `pip install 'cpsdsl[planners]'` brings UP.
"""

from __future__ import annotations

from pathlib import Path

from .model import Model
from .pddl.planner import EXTRA, Plan, Step, up_cost, up_environment, up_steps, up_task

try:  # the module is the bridge: without UP there is nothing to bridge to (and its hints name UP's classes)
    from unified_planning.model import Problem
    from unified_planning.plans import SequentialPlan
except ImportError as e:
    raise ImportError(f"cpsdsl.up needs Unified Planning, which is not installed: {EXTRA}") from e

__all__ = ["from_plan", "learned", "problem", "to_plan", "validate"]


def problem(model: Model, novelty: str | None = None) -> Problem:
    """The UP Problem of `model` in the world of `novelty` (None: the original world): its
    compiled domain and problem, read by UP's PDDL reader."""
    from . import compile as compile_model

    return _read(*compile_model(model, novelty))


def learned(run_dir: str | Path) -> Problem:
    """The UP Problem of a finished run's knowledge: domain.learned.pddl with problem.learned.pddl
    (action costs included, as `MinimizeActionCosts`)."""
    from .io import read_input
    from .rundir.layout import LEARNED_PROBLEM
    from .pddl.read import MAX_PDDL_BYTES
    from .rundir.read import read_run

    run = read_run(run_dir)  # a finished run directory, checked (InputError otherwise)
    problem_text = read_input(run.path / LEARNED_PROBLEM, MAX_PDDL_BYTES).decode("utf-8")  # regular, capped
    return _read(run.learned_domain.text, problem_text)


def to_plan(plan: SequentialPlan, task: Problem | None = None) -> Plan:
    """A UP plan as cpsdsl's `Plan` (the steps the agent runs; with `task`, its action costs)."""
    return Plan(up_steps(plan), up_cost(plan, task), 0.0)


def from_plan(plan: Plan | tuple[Step, ...], task: Problem) -> SequentialPlan:
    """cpsdsl's plan (or its steps) as a UP SequentialPlan over `task`'s actions and objects, for
    UP's validator and tools; KeyError naming a step `task` has no action or object for."""
    from unified_planning.plans import ActionInstance

    actions = {a.name.lower(): a for a in task.actions}
    objects = {o.name.lower(): o for o in task.all_objects}
    steps = plan.steps if isinstance(plan, Plan) else plan
    try:
        return SequentialPlan([ActionInstance(actions[s.name], tuple(objects[x] for x in s.args)) for s in steps])
    except KeyError as e:
        raise KeyError(f"{e.args[0]}: not an action or object of {task.name}") from None


def validate(plan: Plan | tuple[Step, ...], task: Problem) -> bool:
    """Whether UP's sequential plan validator finds `plan` valid for `task`."""
    env = up_environment("the UP bridge")
    with env.factory.PlanValidator(problem_kind=task.kind) as check:
        return check.validate(task, from_plan(plan, task)).status.name == "VALID"


def _read(domain: str, problem_text: str) -> Problem:
    return up_task(up_environment("the UP bridge"), domain, problem_text)
