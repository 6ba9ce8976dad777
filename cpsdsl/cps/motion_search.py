"""The motion search (issue 23): a new controller when no variant of a known one works.

The paper's second limitation: every discovery is a known controller with other
numbers.  Once an informed incubation has exhausted its variants, this part
shapes a `motion` action of the domain (a skill with waypoints in the target's
frame, `catalog.SKILLS`) from the saved failure state: each rollout runs the
motion on the failing action's arguments, and is scored by the failing action's
missing effects' margins (`World.scores`: the smallest margin, >= 0 exactly when
every missing effect holds).  CMA-ES (the `cma` package) proposes one generation
of MOTION_POPSIZE settings at a time, independent rollouts from the same restored
state (a parallel backend may run them together), in the declared bounds scaled
to [0, 1] and starting at their middle; "random" draws uniformly instead, to
measure what CMA-ES buys, and "gp" is Bayesian optimisation (`_gp_batch`).  Both are seeded by the AEP, drawn from the run's seed,
and stateless: each generation is computed again from the rollouts tried so far,
so a search is a pure function of its history.  A search ends at an accepted
rollout (every missing effect met, and the strategy's usual novelty condition),
at MOTION_ROLLOUTS rollouts or MOTION_SIM_S simulated seconds, when CMA-ES
stops by itself, or after a first generation in which every rollout was a
controller failure (a target out of the hand's reach: no setting of the
stroke gets there, and the family's next member, a motion with a tool, may),
or, after margins the informed `flat` part found flat, a first generation that moved none of them
toward true either (`held_margins` against round 1's margins);
`ended` says which, for the trace.  An accepted motion that does not meet the missing
effects in the episode that forces it is rejected in the history (`unreproduced`) and
its search resumes (`Agent._unreproduced`): physics may put a motion found at the edge
of success on the other side of it from another history of the same saved state.
"""

from __future__ import annotations

import itertools

import numpy as np

from ..model import Fact
from .executor import parse_literal
from .incubate import AEP, Incubation, held_margins
from .kb import KnowledgeBase

MOTION_SKILLS = ("motion", "motion_with")  # the family: motion_with makes the stroke with an instrument held
INSTRUMENT = "instrument"  # motion_with's role for the tool: any present object of its type, not only the failing step's
OPTIMIZERS = ("cma", "random", "gp")
MOTION_POPSIZE = 8  # rollouts of one generation, all from the same failure state
MOTION_ROLLOUTS = 96  # rollouts one search may spend
MOTION_SIM_S = 1500.0  # simulated seconds one search may spend
MOTION_SIGMA = 0.3  # CMA-ES's initial step, as a fraction of each parameter's range
GP_LENGTH = 0.25  # the GP's length scale per parameter, as a fraction of its range (times sqrt(dimensions))
GP_KAPPA = 2.0  # upper confidence bound: mean + kappa * standard deviation
GP_POOL = 1024  # candidate settings a generation picks from: uniform draws, and a quarter near the best so far
NO_SCORE = -1.0  # the score of an effect whose margin nothing measures, while it does not hold


def motion_aeps(inc: Incubation, kb: KnowledgeBase, objects: dict[str, str], rng) -> list[AEP]:
    """One search per action of the motion family in the domain and binding of its parameters to the
    failing action's arguments (by type; an instrument to any present object of its type, sorted),
    over its numeric parameters with a range; none when a missing effect is no atom a margin can be
    measured on (a controller failure)."""
    model = kb.model
    known = {p.name for p in model.predicates}
    if not inc.failure.missing or any(parse_literal(m).predicate not in known for m in inc.failure.missing):
        return []
    out = []
    for action in model.actions:
        if action.controller.skill not in MOTION_SKILLS:
            continue
        params = tuple(s.name for s in action.controller.params if s.kind != "discrete" and s.upper > s.lower)
        tools = {param for role, param in action.controller.roles if role == INSTRUMENT}
        choices = [[a for a in (sorted(objects) if p.name in tools else inc.failure.args)
                    if model.is_subtype(objects.get(a, ""), p.type)] for p in action.params]
        for combo in itertools.product(*choices):
            if params:
                out.append(AEP(action.name, combo, params, "motion", inc.failed_at,
                               motion=int(rng.integers(1, 2 ** 31 - 1)), goal=inc.failure.missing))
    return out


def has_motion(kb: KnowledgeBase) -> bool:
    """Does the domain declare a motion to shape?  Without one the stage is left out (traces unchanged)."""
    return any(a.controller.skill in MOTION_SKILLS for a in kb.model.actions)


def score(margins: list[dict], after: frozenset) -> float:
    """The smallest margin of the missing effects (a trace's `margins`): >= 0 exactly when they
    all hold.  An effect nothing measures counts 0 if it holds, NO_SCORE if not."""
    out = []
    for m in margins:
        if m["margin"] is not None:
            out.append(m["margin"])
        else:
            lit = parse_literal(m["effect"])
            out.append(0.0 if (Fact(lit.predicate, lit.args) in after) == lit.positive else NO_SCORE)
    return min(out) if out else NO_SCORE


def achieved(goal: tuple[str, ...], change) -> bool:
    """The rollout's observed `change` (`executor.Change`) brought about every missing effect."""
    return all(Fact(lit.predicate, lit.args) in (change.added if lit.positive else change.deleted)
               for lit in map(parse_literal, goal))


def unreproduced(tried, value: tuple, seen) -> list:
    """`tried` with the accepted rollout of `value` no longer accepted and its outcome `seen` (what
    it did where it did not reproduce): the search's history as if it had been rejected there."""
    return [(v, seen, False) if accepted and v == value else (v, o, accepted) for v, o, accepted in tried]


def generation(aep: AEP, specs, tried, optimizer: str) -> list[tuple]:
    """The next generation of settings (tuples in the specs' units), [] once the search has ended."""
    if ended(aep, specs, tried, optimizer):
        return []
    lows = np.array([s.lower for s in specs])
    spans = np.array([s.upper - s.lower for s in specs])
    if optimizer == "random" or (optimizer == "cma" and aep.held and len(tried) < MOTION_POPSIZE):
        # random: a new generation after those tried; the flat probe: the rest of its one generation
        rows = len(tried) + MOTION_POPSIZE if optimizer == "random" else MOTION_POPSIZE
        xs = np.random.default_rng(aep.motion).random((rows, len(specs)))[len(tried):]
    elif optimizer == "gp":
        xs = _gp_batch(aep, (np.array([v for v, _, _ in tried], float).reshape(len(tried), len(specs)) - lows) / spans,
                       np.array([o.score for _, o, _ in tried]))
    else:
        # the rest of a generation a search resumed within (`unreproduced`) left part-tried
        xs = np.clip(np.array(_cma(aep, specs, tried).ask()), 0.0, 1.0)[len(tried) % MOTION_POPSIZE:]
    return [tuple(round(float(lo + sp * x), 6) for lo, sp, x in zip(lows, spans, row)) for row in xs]


def _cma(aep: AEP, specs, tried):
    """CMA-ES told every full generation tried so far (asking again gives the same settings: seeded).
    After flat margins (`aep.held`) the first generation was uniform draws, a probe that needs no
    CMA-ES (whose import alone costs seconds where rollouts cost milliseconds); CMA-ES then starts
    at the probe's best setting and is told only its own generations."""
    import cma

    start = [0.5] * len(specs)
    if aep.held:
        probe, tried = tried[:MOTION_POPSIZE], tried[MOTION_POPSIZE:]
        best = max(probe, key=lambda t: t[1].score)[0]
        start = [float((v - s.lower) / (s.upper - s.lower)) for v, s in zip(best, specs)]
    es = cma.CMAEvolutionStrategy(start, MOTION_SIGMA, {"seed": aep.motion, "popsize": MOTION_POPSIZE,
                                                      "bounds": [0.0, 1.0], "verbose": -9,
                                                      # a plateau (no rollout touched anything yet) is no
                                                      # convergence: only the budgets end such a search
                                                      "tolflatfitness": 10 ** 6, "tolfun": 0, "tolfunhist": 0,
                                                      "tolstagnation": 10 ** 6})
    for k in range(0, len(tried) - len(tried) % MOTION_POPSIZE, MOTION_POPSIZE):
        asked = es.ask()
        es.tell(asked, [-outcome.score for _, outcome, _ in tried[k:k + MOTION_POPSIZE]])
    return es


def _gp_batch(aep: AEP, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Bayesian optimisation, one generation at a time (numpy only): the first generation uniform
    draws, then MOTION_POPSIZE picks from a seeded pool of candidates, each the one maximising a
    Gaussian process's upper confidence bound on the scores so far, the GP then told its own mean
    there (the "kriging believer"), so a generation spreads out instead of repeating one point.
    Deterministic: the pool is drawn from the search's seed and the number of rollouts tried."""
    n = x.shape[1]
    rng = np.random.default_rng([aep.motion, len(x)])
    if len(x) == 0:
        return rng.random((MOTION_POPSIZE, n))
    best = x[int(np.argmax(y))]
    pool = np.vstack([rng.random((GP_POOL - GP_POOL // 4, n)),
                      np.clip(best + rng.normal(0.0, 0.1, (GP_POOL // 4, n)), 0.0, 1.0)])
    length = GP_LENGTH * np.sqrt(n)
    spread = float(y.std()) or 1.0
    ys = list((y - y.mean()) / spread)
    xs = list(x)
    out = []
    for _ in range(MOTION_POPSIZE):
        seen = np.array(xs)
        gram = rbf(seen, seen, length) + 1e-6 * np.eye(len(seen))
        cross = rbf(pool, seen, length)
        mean = cross @ np.linalg.solve(gram, np.array(ys))
        var = np.clip(1.0 - np.einsum("ij,ji->i", cross, np.linalg.solve(gram, cross.T)), 0.0, None)
        i = int(np.argmax(mean + GP_KAPPA * np.sqrt(var)))
        out.append(pool[i])
        xs.append(pool[i])
        ys.append(float(mean[i]))
        pool = np.delete(pool, i, axis=0)
    return np.array(out)


def rbf(a: np.ndarray, b: np.ndarray, length: float) -> np.ndarray:
    """The squared-exponential kernel between the rows of `a` and of `b` (settings scaled to [0, 1])."""
    d2 = ((a[:, None, :] - b[None, :, :]) ** 2).sum(-1)
    return np.exp(-d2 / (2 * length ** 2))


def ended(aep: AEP, specs, tried, optimizer: str) -> str:
    """Why the search is over ('' while it goes on)."""
    best = max((o.score for _, o, _ in tried), default=None)
    best_text = "" if best is None else f"; best score {best:.4f} (the smallest margin of {', '.join(aep.goal)})"
    if any(accepted for _, _, accepted in tried):
        return f"a motion met every missing effect after {len(tried)} rollouts"
    if len(tried) >= MOTION_POPSIZE and not any(o.ok for _, o, _ in tried):
        return (f"the controller failed in each of the first {len(tried)} rollouts (nothing the motion can do "
                f"from here: a target out of reach, a tool that will not stay held)")
    flat = bool(aep.held) and held_margins([o for _, o, _ in tried], len(aep.goal), aep.held) is not None
    if flat and len(tried) >= MOTION_POPSIZE:
        return (f"margins flat: the first {len(tried)} rollouts moved no missing effect toward true either "
                f"(round 1 and the orthogonal array left them where they were)")
    if len(tried) >= MOTION_ROLLOUTS:
        return f"rollout budget ({MOTION_ROLLOUTS}) spent{best_text}"
    spent = sum(o.sim_s for _, o, _ in tried)
    if spent >= MOTION_SIM_S:
        return f"simulated-time budget ({MOTION_SIM_S:g} s) spent after {len(tried)} rollouts{best_text}"
    if optimizer == "cma" and tried and len(tried) % MOTION_POPSIZE == 0:
        stop = _cma(aep, specs, tried).stop()
        if stop:
            return f"CMA-ES converged ({', '.join(sorted(stop))}) after {len(tried)} rollouts{best_text}"
    return ""
