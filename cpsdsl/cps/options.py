"""A run's options, the names they choose among (strategies, grids, acceptance rules), and
the rules every option is held to.

Kept apart from the agent and the incubation so that reading them costs nothing:
the CLI builds its parser (`--help`, `--version`, every bad argument) and a bench
records its settings from this module alone, without numpy or the grounding
evaluator.  The registries are `incubate`'s and are re-exported there.

The rules are here once: `Options` checks each field as it is set, and the
CLI's argument types and the API's choices call the same functions, so the API
and the CLI accept and refuse the same values.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

from ..diagnostics import InputError
from ..pddl.planner import DEFAULT_PLANNER, PlannerError, split_name

IPS_SIGMA = 3.0  # ORIGINAL.md: half-normal with sigma = 3 plan steps from the failure end
ACCEPT_RULES = ("novel", "paper", "code")
GRIDS = ("paper", "code")
KNOWLEDGE_FORMS = ("context", "costs")  # context: learned preconditions and facts, costs break ties; costs: the paper's
INFORMED_PARTS = ("explore", "credit", "probe", "prune", "lookahead", "refine", "joint", "context", "motion", "rest",
                  "flat")  # each one can be switched off: an ablation

# name -> "module:class"; a class reads its variant from `options.strategy` (the informed ablations)
STRATEGIES: dict[str, str] = {
    "paper": "cpsdsl.cps.incubate:PaperStrategy",
    "informed": "cpsdsl.cps.informed:InformedStrategy",
    **{f"informed-no-{part}": "cpsdsl.cps.informed:InformedStrategy" for part in INFORMED_PARTS},
    "informed-motion-random": "cpsdsl.cps.informed:InformedStrategy",  # motion search by random search, not CMA-ES
    "informed-motion-gp": "cpsdsl.cps.informed:InformedStrategy",  # motion search by Bayesian optimisation (a GP)
    "informed-ordered": "cpsdsl.cps.informed:InformedStrategy",  # + the `order` part: finer searches by margin progress
}

# Sizes past which a plan of work is refused before it starts.  Δn: a grid of Δn + 1 values
# per parameter and AEP; past 1000 neighbours differ by less than 0.1% of the range, finer
# than a controller resolves and near the four decimals a learned action's name keeps of its
# value (provenance.format_value), while one AEP alone would run for days in physics.
MAX_DELTA = 1000
MAX_SWEEP_POINTS = 10_000  # values are rounded to 6 decimals: more points mostly repeat values
MAX_TRIALS = 100_000  # trials of one bench: each is a run directory, a day of work per core at a second each
MAX_JOBS = 32  # rollout workers of one run: each holds a world of its own (a PyBullet worker about 230 MB), so more than the cores is waste and 256 would need 60 GB


def natural(value) -> int:
    """An int of 0 or more (a seed, an index)."""
    value = _integer(value)
    if value < 0:
        raise ValueError("must be 0 or more")
    return value


def positive_int(value, limit: int | None = None) -> int:
    """An int of at least 1 (and at most `limit`)."""
    value = _integer(value)
    if value < 1:
        raise ValueError("must be at least 1")
    if limit is not None and value > limit:
        raise ValueError(f"must be at most {limit}")
    return value


def positive_float(value) -> float:
    """A finite number more than 0 (a budget, a time-out, σ): NaN and infinity bound nothing."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"expected a number, not {type(value).__name__}")
    value = float(value)
    if not value > 0 or math.isinf(value):
        raise ValueError("must be a number more than 0")
    return value


def delta(value) -> int:
    """Δn, refused past MAX_DELTA with the size of the grid it would plan."""
    value = positive_int(value)
    if value > MAX_DELTA:
        raise ValueError(f"must be at most {MAX_DELTA}: Δn {value} plans {value + 1:,} variants of each parameter "
                         f"in every AEP (hint: the paper uses Δn 3 to 7; bound a run's work with --max-sim-s, "
                         f"--max-variants or --max-wall-s)")
    return value


def sweep_points(value) -> int:
    """A sweep's number of values, refused past MAX_SWEEP_POINTS with the size it would plan."""
    value = positive_int(value)
    if value > MAX_SWEEP_POINTS:
        raise ValueError(f"must be at most {MAX_SWEEP_POINTS:,}: {value:,} points would run {value:,} variants "
                         f"(hint: values are rounded to 6 decimals, so more points mostly repeat "
                         f"values; a few hundred show where success lies)")
    return value


def jobs(value) -> int:
    """Rollout processes of one run (`--jobs`), 1 to MAX_JOBS."""
    return positive_int(value, MAX_JOBS)


def bench_size(trials: int, scenarios: int, deltas: int, strategies: int) -> int:
    """The number of trials a bench plans, refused past MAX_TRIALS before any is planned."""
    size = trials * scenarios * deltas * strategies
    if size > MAX_TRIALS:
        raise ValueError(f"{trials:,} trials × {scenarios} scenario(s) × {deltas} Δn × {strategies} strateg"
                         f"{'y' if strategies == 1 else 'ies'} plans {size:,} trials, more than the limit of "
                         f"{MAX_TRIALS:,} (hint: a bench of fewer trials, resumed with --resume and more "
                         f"--trials when it is not enough)")
    return size


def choice(what: str, value, known) -> str:
    """`value` if it is one of `known`, else ValueError naming them."""
    if not isinstance(value, str) or value not in known:
        raise ValueError(f"unknown {what} `{value}` (one of: {', '.join(sorted(known))})")
    return value


def planner(value) -> str:
    """A planner name as `pddl.planner.resolve` reads it (whether it is installed is its business)."""
    if not isinstance(value, str):
        raise TypeError(f"expected a planner name, not {type(value).__name__}")
    try:
        split_name(value)
    except PlannerError as e:
        raise ValueError(str(e)) from None
    return value


def flag(value) -> bool:
    if not isinstance(value, bool):
        raise TypeError(f"expected True or False, not {type(value).__name__}")
    return value


def _integer(value) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError(f"expected an int, not {type(value).__name__}")
    return int(value)


def _optional(rule):
    return lambda value: None if value is None else rule(value)


# field -> its rule: the value (normalised), or ValueError/TypeError saying what is wrong
RULES = {
    "seed": natural,
    "strategy": lambda v: choice("strategy", v, STRATEGIES),
    "delta": delta,
    "grid": lambda v: choice("grid", v, GRIDS),
    "accept": lambda v: choice("accept", v, ACCEPT_RULES),
    "sigma": positive_float,
    "max_episodes": positive_int,
    "max_sim_s": positive_float,
    "max_variants": _optional(positive_int),
    "max_wall_s": _optional(positive_float),
    "run_through": flag,
    "incubate": flag,
    "planner_timeout_s": positive_float,
    "planner": planner,
    "validate": flag,
    "knowledge_form": lambda v: choice("knowledge_form", v, KNOWLEDGE_FORMS),
    "jobs": jobs,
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
    max_variants: int | None = None  # babbled variants of the whole run; None: no bound but the others
    max_wall_s: float | None = None  # wall-clock seconds; a run it ends depends on the machine's speed
    run_through: bool = False
    incubate: bool = True  # False: stop after the first failed episode
    planner_timeout_s: float = 60.0
    planner: str = DEFAULT_PLANNER  # a name of `pddl.planner.PLANNERS`; it must read action costs
    validate: bool = False  # Unified Planning's validator checks every plan before it runs
    knowledge_form: str = "context"  # a name of KNOWLEDGE_FORMS: what domain.learned.pddl carries (cps/lessons.py)
    jobs: int = 1  # processes that run an incubation's rollouts (cps/pool.py); any N gives the same run

    def __setattr__(self, name: str, value) -> None:
        """Refuse what the CLI refuses, as the field is set (on construction or after), before a
        run starts: not a ZeroDivisionError within it."""
        if name not in RULES:
            raise AttributeError(f"Options has no field `{name}` (it has: {', '.join(RULES)})")
        try:
            value = RULES[name](value)
        except ValueError as e:
            raise InputError(f"Options({name}={value!r}): {e}") from None
        except TypeError as e:
            raise TypeError(f"Options({name}={value!r}): {e}") from None
        super().__setattr__(name, value)
