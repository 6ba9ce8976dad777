"""A run's options, and the names they choose among (strategies, grids, acceptance rules).

Kept apart from the agent and the incubation so that reading them costs nothing:
the CLI builds its parser (`--help`, `--version`, every bad argument) and a bench
records its settings from this module alone, without numpy or the grounding
evaluator.  The registries are `incubate`'s and are re-exported there.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..pddl.planner import DEFAULT_PLANNER

IPS_SIGMA = 3.0  # ORIGINAL.md: half-normal with sigma = 3 plan steps from the failure end
ACCEPT_RULES = ("novel", "paper", "code")
GRIDS = ("paper", "code")
KNOWLEDGE_FORMS = ("context", "costs")  # context: learned preconditions and facts, costs break ties; costs: the paper's
INFORMED_PARTS = ("explore", "credit", "probe", "prune", "lookahead", "refine", "joint", "context")  # each one can be switched off: an ablation

# name -> "module:class"; a class reads its variant from `options.strategy` (the informed ablations)
STRATEGIES: dict[str, str] = {
    "paper": "cpsdsl.cps.incubate:PaperStrategy",
    "informed": "cpsdsl.cps.informed:InformedStrategy",
    **{f"informed-no-{part}": "cpsdsl.cps.informed:InformedStrategy" for part in INFORMED_PARTS},
}


@dataclass
class Options:
    seed: int = 0
    strategy: str = "paper"
    delta: int = 3
    grid: str = "paper"
    accept: str = "novel"
    sigma: float = IPS_SIGMA
    max_episodes: int = 60
    max_sim_s: float = 20000.0
    run_through: bool = False
    incubate: bool = True  # False: stop after the first failed episode
    planner_timeout_s: float = 60.0
    planner: str = DEFAULT_PLANNER  # a name of `pddl.planner.PLANNERS`; it must read action costs
    validate: bool = False  # VAL checks every plan before it runs
    knowledge_form: str = "context"  # a name of KNOWLEDGE_FORMS: what domain.learned.pddl carries (cps/lessons.py)
