"""The informed incubation strategy: the paper's loop, spending episodes only where the trace says.

The paper strategy costs failed episodes for four reasons the trace shows
plainly (issue 11): one AEP per failed episode; the IPS lottery over which step
to babble; variants that change nothing at the symbolic level, each promoted to
Ψ and forced into a whole episode; and a fixed grid that misses narrow
success regions.  Each part below answers one, and each can be switched off
(`--strategy informed-no-<part>`) to measure what it buys:

explore    keep babbling in the failure context, AEP after AEP, until a variant
           is promoted (or the candidates run out); episodes are spent only to
           try a promoted variant or to reach a new failure.
credit     babble first the step to blame: the latest step whose observed change
           deleted a precondition of a_f that did not hold when a_f ran, or that
           changed a_f's arguments unexpectedly; then a_f, then the rest in IPS
           order.  With nobody to blame (every effect as expected, a hidden rule),
           a_f's own parameters are babbled, then defocused candidates early,
           the entities with latent state first (see `latent_types`).
prune      a focused variant whose outcome from the failure context equals the
           parent's recorded outcome there cannot change the plan's course: it
           stays in M as tried and is not forced into an episode.
lookahead  before promoting, run the rest of the failed plan on from the
           variant's outcome (in simulation, counted in TAC); promote only a
           variant that gets past a_f or changes how the plan fails.
refine     after the Δn grid, bisect every interval whose two end values gave
           different outcomes (a boundary between behaviours), until a variant is
           accepted, the intervals are narrower than MIN_STEP_FRACTION of the range,
           or REFINE_BUDGET values were tried.  Guarantee: a success region of width
           w >= MIN_STEP_FRACTION * range that borders a behaviour seen on the grid
           (too little on one side, too much on the other: the usual case) is found,
           since every bisection halves an interval that contains a boundary of it.
           Not guaranteed: a region whose neighbours on both sides behave alike and
           that falls between two grid values; that needs blind densification,
           which costs the whole budget on every parameter that does not matter and
           is not done.

The agent loop is unchanged: it asks the strategy (`incubate.Strategy`) and
runs what it decides.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..model import Fact, ParamSpec
from .executor import Change, ground_literals
from .incubate import (INFORMED_PARTS, IPS_SIGMA, Discovery, Incubation, LookAhead, PaperStrategy, defocused_aeps,
                       focused_aeps, prefix_order)
from .kb import KnowledgeBase

REFINE_BUDGET = 16  # values of one AEP's parameter at most, the Δn grid included
MIN_STEP_FRACTION = 1 / 256  # bisection stops below this fraction of the parameter's range


@dataclass(frozen=True)
class InformedStrategy(PaperStrategy):
    sigma: float = IPS_SIGMA
    delta: int = 3
    grid: str = "paper"
    accept_rule: str = "novel"
    parts: frozenset = field(default_factory=lambda: frozenset(INFORMED_PARTS))
    name: str = "informed"

    @classmethod
    def from_options(cls, options) -> "InformedStrategy":
        off = options.strategy.removeprefix("informed-no-") if options.strategy != "informed" else None
        return cls(options.sigma, options.delta, options.grid, options.accept,
                   frozenset(p for p in INFORMED_PARTS if p != off), options.strategy)

    @property
    def keep_exploring(self) -> bool:
        return "explore" in self.parts

    # ---- the schedule: credit assignment ----------------------------------------------------
    def schedule(self, inc: Incubation, kb: KnowledgeBase, failure_state, objects, rng):
        if "credit" not in self.parts:
            yield from super().schedule(inc, kb, failure_state, objects, rng)
            return
        plan, failed_at = inc.plan, inc.failed_at
        blamed = blame(inc, kb)
        rest = [p for p in prefix_order(failed_at, self.sigma, rng) if p not in blamed and p != failed_at]
        stages = (["focused", "defocused", "rest"] if not blamed else ["focused", "rest", "defocused"])
        first = [*blamed, failed_at] if blamed else [failed_at]
        for _ in range(4):
            if inc.mode is None:
                inc.mode, inc.stage = "focused", 0
                yield focused_aeps(plan, failed_at, kb, self.sigma, rng, inc.round, order=first)
            elif inc.round == 1 and inc.stage + 1 < len(stages):
                inc.stage += 1
                kind = stages[inc.stage]
                if kind == "defocused":
                    inc.mode = "defocused"
                    aeps = defocused_aeps(plan, failed_at, kb, failure_state(), objects, self.sigma, rng,
                                          order=[*first, *rest])
                    latent = latent_types(kb)
                    yield sorted(aeps, key=lambda a: -sum(objects.get(x) in latent for x in a.args))  # stable
                else:
                    inc.mode = "focused"
                    yield focused_aeps(plan, failed_at, kb, self.sigma, rng, inc.round, order=rest)
            else:
                inc.mode, inc.round = "focused", inc.round + 1
                yield focused_aeps(plan, failed_at, kb, self.sigma, rng, inc.round, order=[*first, *rest])

    # ---- values: a convergent search ------------------------------------------------------------
    def refine(self, spec: ParamSpec, current, tried, rng):
        if "refine" not in self.parts or any(accepted for _, _, accepted in tried) or len(tried) >= REFINE_BUDGET:
            return []
        if spec.kind == "discrete":
            seen = {v for v, _, _ in tried}
            return [c for c in spec.choices if c not in seen and c != current][:REFINE_BUDGET - len(tried)]
        return refine_values(spec, current, tried, REFINE_BUDGET - len(tried))

    # ---- Ψ: pruning and look-ahead ----------------------------------------------------------------
    def promote(self, inc: Incubation, found: Discovery) -> bool:
        c = found.aep
        if "prune" in self.parts and c.mode == "focused" and c.position < len(inc.trail):
            if found.after == inc.trail[c.position][1]:
                return False  # the same atoms as the parent left there: the plan's course cannot change
        if "lookahead" in self.parts:
            return gets_further(found.look_ahead(), inc)
        return True


def gets_further(ahead: LookAhead, inc: Incubation) -> bool:
    """Past a_f, or failing otherwise than the failed plan did."""
    if ahead.failed_at is None or ahead.failed_at > inc.failed_at:
        return True
    return ahead.failed_at != inc.failed_at or set(ahead.missing) != set(inc.failure.missing)


def blame(inc: Incubation, kb: KnowledgeBase) -> list[int]:
    """Plan positions before a_f whose observed change explains its failure, latest first:
    one that deleted (or added) a precondition of a_f that did not hold when a_f ran, or
    whose unexpected change touched a_f's arguments."""
    plan, failed_at, trail = inc.plan, inc.failed_at, inc.trail
    if failed_at >= len(trail):
        return []
    step = plan[failed_at]
    k = kb[step.name]
    pre = ground_literals(k.pre, tuple(p.name for p in k.params), step.args)
    before = trail[failed_at][0]
    unmet = [lit for lit in pre if (Fact(lit.predicate, lit.args) in before) != lit.positive]
    args = set(kb.base_call(step)[1])
    out = []
    for j in range(failed_at - 1, -1, -1):
        b, a = trail[j]
        change = Change.between(b, a)
        broke = any((Fact(lit.predicate, lit.args) in change.deleted) if lit.positive
                    else (Fact(lit.predicate, lit.args) in change.added) for lit in unmet)
        kj = kb[plan[j].name]
        expected = {Fact(e.predicate, e.args) for e in ground_literals(kj.eff, tuple(p.name for p in kj.params),
                                                                       plan[j].args)}
        unexpected = Change(change.added - expected, change.deleted - expected)
        if broke or unexpected.touches(args):
            out.append(j)
    return out


def latent_types(kb: KnowledgeBase) -> set[str]:
    """Types with state the domain never acts on: a predicate over the type that no action's
    effects change, where no action names the type (or a subtype) as a parameter of its own;
    it is only reachable through a broader type (a button's `pressed`, when actions take
    items).  A hidden rule is triggered by what the plan does not control, so entities of
    these types are babbled first."""
    model = kb.model
    changed = {e.predicate for a in model.actions for e in a.eff}
    acted_on = {p.type for a in model.actions for p in a.params}
    out = set()
    for p in model.predicates:
        if p.name in changed:
            continue
        for par in p.params:
            below = {t.name for t in model.types if model.is_subtype(t.name, par.type)}
            if not below & acted_on:
                out |= below
    return out


def refine_values(spec: ParamSpec, current, tried, budget: int) -> list:
    """The midpoint of every interval between neighbouring tried values whose outcomes differ,
    unless the interval is already narrower than MIN_STEP_FRACTION of the range."""
    points = sorted({v: o for v, o, _ in tried}.items())
    min_step = (spec.upper - spec.lower) * MIN_STEP_FRACTION
    out = []
    for (va, oa), (vb, ob) in zip(points, points[1:]):
        if oa == ob:
            continue
        mid = round((va + vb) / 2, 6)
        if vb - va >= 2 * min_step and not np.isclose(mid, current if isinstance(current, (int, float)) else np.nan):
            out.append(mid)
    return out[:budget]

