"""The ground-truth map of where success lies: one plan action, one parameter, many values.

`cpsdsl sweep` plans and executes once, keeps the world state saved before the
chosen action, and runs that action from there for evenly spaced values of
one controller parameter -- the same failure context and the same judge that
incubation uses, without learning anything.  Used to document scenarios.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..model import Model
from .agent import Agent, Options
from .executor import fact_text
from .options import sweep_points
from ..rundir.write import Trace


@dataclass(frozen=True)
class SweepRow:
    value: float | str
    effects_met: bool
    missing: tuple[str, ...]
    side_adds: tuple[str, ...]
    side_deletes: tuple[str, ...]
    controller: str
    sim_s: float
    margins: tuple[dict, ...] = ()  # each missing effect's margin (`executor.scored`): how far from met


@dataclass(frozen=True)
class SweepResult:
    step: str
    param: str
    failed_step: str | None  # the plan's first failed action in this world, if any
    rows: tuple[SweepRow, ...]


def sweep(model: Model, novelty: str | None, action: str, param: str, points: int, world,
          occurrence: int = 0) -> SweepResult:
    """Run the `occurrence`-th plan step named `action` across `points` values of `param`
    (ValueError past MAX_SWEEP_POINTS, before anything runs)."""
    points = sweep_points(points)
    agent = Agent(model, world, Options(run_through=True, incubate=False), Trace(None))
    state = agent.reset_world()
    plan, _ = agent.plan_episode(state)
    positions = [i for i, s in enumerate(plan.steps) if s.name == action]
    if not positions:
        names = ", ".join(dict.fromkeys(s.name for s in plan.steps))
        raise ValueError(f"the plan has no step `{action}` (it has: {names})")
    if not 0 <= occurrence < len(positions):
        raise ValueError(f"the plan has {len(positions)} `{action}` step(s): --occurrence is 0 to {len(positions) - 1}, "
                         f"not {occurrence}")
    run = agent.execute_plan(plan, state, 1)
    failed_at, tokens = run.failed_at, run.tokens
    pos = positions[occurrence]
    step = plan.steps[pos]
    k = agent.kb[step.name]
    spec = agent.kb.base_action(k).controller.spec(param)
    values = list(spec.choices) if spec.kind == "discrete" else [round(float(v), 6) for v in
                                                                 np.linspace(spec.lower, spec.upper, points)]
    rows = []
    for value in values:
        before = agent.restore_world(tokens[pos])
        variant = replace(k, settings=tuple({**k.setting(), param: value}.items()))
        result, _, verdict = agent.run_action(variant, step.args, before)
        rows.append(SweepRow(value, not verdict.missing, verdict.missing,
                             tuple(sorted(map(fact_text, verdict.unexpected.added))),
                             tuple(sorted(map(fact_text, verdict.unexpected.deleted))),
                             verdict.message, result.sim_s, tuple(agent.margins(verdict.missing))))
    failed = str(plan.steps[failed_at]) if failed_at is not None else None
    return SweepResult(str(step), param, failed, tuple(rows))
