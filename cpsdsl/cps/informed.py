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
           deleted a precondition of a_f that did not hold when a_f ran; then a_f,
           then the rest in IPS order.  With nobody to blame (every effect as expected, a hidden rule),
           a_f's own parameters are babbled, then defocused candidates early,
           the entities with latent state first (see `latent_types`).
probe      breadth before depth: before any AEP's grid, each AEP of the list tries
           the one grid value furthest from the current setting (a bound), then the
           grids follow without it.  It only reorders the values the grid would try
           anyway, so it never adds a variant execution; it finds a success sooner
           when the default fails because it is too far from the working region and
           one parameter of several matters (every experiment of the paper).  With
           k AEPs of which one works at its bound, a success takes (k + 1) / 2 variant
           executions on average, not (k + 1) / 2 grids.
prune      a focused variant whose outcome from the failure context equals the
           parent's recorded outcome there cannot change the plan's course: it
           stays in M as tried and is not forced into an episode.
lookahead  before promoting, run the rest of the failed plan on from the
           variant's outcome (in simulation, counted in TAC); promote only a
           variant that gets past a_f or changes how the plan fails.
refine     a convergent search.  Within an AEP, after the Δn grid, bisect every
           interval whose two end values gave different outcomes (a boundary between
           behaviours).  Once round 1 is exhausted, DENSE_PASSES finer passes over the
           first positions (a_f and the steps to blame) halve the grid spacing each
           time, bisecting again.  It stops at an accepted variant, at intervals
           narrower than MIN_STEP_FRACTION of the range, or after REFINE_BUDGET
           values on one target.  Guarantee: a success region of width w on which
           the outcome is constant is hit once the spacing is below w.  Densifying
           reaches that after ceil(log2(grid spacing / w)) passes, so with three
           passes any region wider than an eighth of the Δn grid's spacing is
           found.  A region that borders a behaviour the grid saw is found down to
           MIN_STEP_FRACTION of the range, since every bisection halves an interval
           that holds one of its boundaries.
joint      two parameters together, once the search along single parameters is
           exhausted: for each pair of numeric parameters of a_f and the blamed steps
           (neither of which alone gave an accepted variant), a Gaussian-process
           search over the pair (`joint_search`), at most JOINT_BUDGET values a pair.
context    a focused variant that carried out what its parent failed to gains the
           preconditions that tell its contexts from its parent's: the atoms over its
           arguments that held wherever it worked and its parent failed, and nowhere its
           parent worked (or the reverse, negated), so a planner keeps the parent where
           the parent works (the paper's "context-dependent use of discovered variants").
motion     a new controller, once every stage above is exhausted: a search (CMA-ES, or random
           search for `informed-motion-random`, Bayesian optimisation for `informed-motion-gp`) over the parameters of each `motion` action of
           the domain on the failing action's arguments, from the failure state, scored by the
           missing effects' margins (`motion_search`).  A rollout that meets every missing effect
           and passes the novelty condition becomes a learned action with what it was seen to do.
rest       a discovery judged by the whole rest of the plan: when a later step of a plan fails and,
           run again from the same state with an earlier discovery left out, that step would have
           worked (`Agent._blame`, a `blame` record in the trace), the failure is blamed on the
           discovery.  The incubation that found it resumes where it stopped (its variants, finer
           passes, joint and motion searches still to come), and from then on a new discovery of
           it goes to Ψ only if its look-ahead (the rest of its plan, run on from the candidate's
           outcome) gets past the step that failed.  Without it a discovery that fixes its step
           and ruins a later one is kept, and the later failure is babbled on its own.
flat       stop where nothing can work (issue 25; `informed-no-flat` searches on): once round 1
           has tried every parameter of the prefix over its whole range (the Δn grid, bounds
           included) and defocused, and no variant moved any missing effect's margin
           (`World.scores`) toward true (`held_margins`: by more than FLAT_SHARE of the way,
           relative, so a chained door's wiggle is no progress), a strength-2 orthogonal array
           (`orthogonal_array`, OA(16, 5, 4, 2)) sets every numeric parameter of a_f and the
           blamed steps at once, on four levels of each range: every pair of parameters meets
           every pair of levels in 16 variants, so a window that needs two settings at once and
           shows no slope along either alone (wedged_cover's) is hit where a grid point lies in
           it.  If the array held the margins too, the finer passes and the joint search are
           skipped (they search the same parameters more densely, and a landscape flat along
           every parameter and every pair gives them no slope to follow), the incubation says so
           (`search_end`, and the run's end reason), and the motion stage, where the domain has
           one and a margin measures every missing effect, ends after its first generation (a
           uniform probe) unless a rollout of it moves a margin: a new controller that can reach
           the effect shows it there (README, "Strategies").

order      (`informed-ordered` only: an addition, measured in docs/results.md) the finer passes and
           the joint search take their targets in order of margin progress (`progress`): the
           parameter, or pair, whose values came closest to the missing effects first.

The agent loop is unchanged: it asks the strategy (`incubate.Strategy`) and
runs what it decides.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ..model import Fact, ParamSpec
from .executor import Change, ground_literals
from .incubate import (AEP, INFORMED_PARTS, Discovery, Incubation, LookAhead, PaperStrategy, defocused_aeps,
                       distinguishing, focused_aeps, held_margins, joint_aeps, novelty, paper_grid, prefix_order,
                       variant_values)
from .kb import KnowledgeBase
from . import motion_search

REFINE_BUDGET = 32  # values one incubation tries on one action, arguments and parameter, every pass included
DENSE_PASSES = 3  # finer passes over the first positions once round 1 is exhausted: spacing / 2, / 4, / 8
MIN_STEP_FRACTION = 1 / 256  # bisection stops below this fraction of the parameter's range
JOINT_BUDGET = 48  # values of one pair of parameters the joint search tries
JOINT_LATTICE = 17  # candidate values per parameter (the range in 16 steps): 289 pairs
JOINT_LENGTH = 0.2  # the GP's length scale, as a fraction of each parameter's range
JOINT_KAPPA = 2.0  # upper confidence bound: mean + kappa * standard deviation
ARRAY_LEVELS = 4  # levels of each parameter in the orthogonal array: the paper's Δn = 3 grid, bounds included


@dataclass(frozen=True)
class InformedStrategy(PaperStrategy):
    """The paper's σ, Δn, grid and acceptance rule, and the parts switched on."""

    parts: frozenset = field(default_factory=lambda: frozenset(INFORMED_PARTS))
    name: str = "informed"
    optimizer: str = "cma"  # the motion search's (`motion_search.OPTIMIZERS`)

    @classmethod
    def from_options(cls, options) -> "InformedStrategy":
        off = options.strategy.removeprefix("informed-no-") if options.strategy.startswith("informed-no-") else None
        optimizer = options.strategy.removeprefix("informed-motion-") if options.strategy.startswith(
            "informed-motion-") else "cma"
        extra = {"order"} if options.strategy == "informed-ordered" else set()
        return cls(options.sigma, options.delta, options.grid, options.accept,
                   frozenset(p for p in INFORMED_PARTS if p != off) | extra, options.strategy, optimizer)

    @property
    def keep_exploring(self) -> bool:
        return "explore" in self.parts

    @property
    def judges_rest(self) -> bool:
        return "rest" in self.parts

    # ---- the schedule: credit assignment, then finer passes ------------------------------------
    def schedule(self, inc: Incubation, kb: KnowledgeBase, failure_state, objects, rng):
        plan, failed_at = inc.plan, inc.failed_at
        if "credit" in self.parts:
            blamed = blame(inc, kb)
            first = [*blamed, failed_at]
            rest = [p for p in prefix_order(failed_at, self.sigma, rng) if p not in first]
            every = first + rest
            round1 = ([("focused", first), ("focused", rest), ("defocused", every)] if blamed
                      else [("focused", first), ("defocused", every), ("focused", rest)])
        else:
            first = every = None  # IPS order, as the paper
            round1 = [("focused", None), ("defocused", None)]
        array = [("array", first or [failed_at])] if "flat" in self.parts else []
        dense = [("dense", first or [failed_at])] * DENSE_PASSES if "refine" in self.parts else []
        joint = [("joint", first or [failed_at])] if "joint" in self.parts else []
        motion = [("motion", None)] if "motion" in self.parts and motion_search.has_motion(kb) else []
        stages = round1 + array + dense + joint + motion
        made = 0
        # a list per stage, then one of the next round; the array counts only where it ran (AEP.key ends
        # in `array`), so a run whose margins moved makes the same lists as informed-no-flat
        while made < len(stages) + 1 - (bool(array) and not any(key[-1] for key in inc.explored)):
            if inc.round == 1 and inc.stage < len(stages) and stages[inc.stage][0] == "array":
                kind, order = stages[inc.stage]
                inc.stage += 1
                aeps = array_aeps(plan, order, kb) if held(inc) is not None else []
                if aeps:  # after a flat round 1 (`flat`)
                    made += 1
                    inc.mode = "focused"
                    yield aeps
                continue
            made += 1
            if inc.round == 1 and inc.stage < len(stages):
                kind, order = stages[inc.stage]
                inc.stage += 1
                if inc.stage == len(round1 + array) + 1 and "flat" in self.parts:
                    inc.stopped = flat(inc)  # judged once, after round 1 and the array: later outcomes move the median
                if inc.stopped and kind in ("dense", "joint"):
                    yield []
                elif kind == "defocused":
                    inc.mode = "defocused"
                    aeps = defocused_aeps(plan, failed_at, kb, failure_state(), objects, self.sigma, rng, order=order)
                    latent = latent_types(kb)
                    yield self._probed(sorted(aeps, key=lambda a: -sum(objects.get(x) in latent for x in a.args)))
                elif kind == "joint":
                    inc.mode = "focused"
                    yield self._ordered(joint_aeps(plan, order, kb, inc), inc)
                elif kind == "motion":
                    inc.mode = "motion"
                    aeps = motion_search.motion_aeps(inc, kb, objects, rng)
                    margins = held(inc) if "flat" in self.parts and inc.stopped else None
                    gated = margins is not None and None not in margins  # an unmeasured effect is no evidence
                    yield [replace(a, held=margins) for a in aeps] if gated else aeps
                elif kind == "dense":
                    inc.mode = "focused"
                    aeps = focused_aeps(plan, failed_at, kb, self.sigma, rng, 1, order=order)
                    yield self._ordered([replace(a, sweep=inc.stage - len(round1 + array)) for a in aeps], inc)
                else:
                    inc.mode = "focused"
                    yield self._probed(focused_aeps(plan, failed_at, kb, self.sigma, rng, 1, order=order))
            else:
                inc.mode, inc.round = "focused", inc.round + 1
                yield self._probed(focused_aeps(plan, failed_at, kb, self.sigma, rng, inc.round, order=every))

    def _ordered(self, aeps: list, inc: Incubation) -> list:
        """With `order` (`informed-ordered`), the AEPs whose parameters came closest to the missing
        effects so far first (`progress`); the list's own order breaks ties."""
        return sorted(aeps, key=lambda a: -progress(a, inc)) if "order" in self.parts else aeps

    def _probed(self, aeps: list) -> list:
        """Breadth before depth: each AEP's probe, then the AEPs' grids (see `probe`)."""
        return [*(replace(a, probe=True) for a in aeps), *aeps] if "probe" in self.parts else aeps

    # ---- values: a convergent search ------------------------------------------------------------
    def variants(self, aep, spec: ParamSpec, current, tried, rng):
        if aep.motion:
            return motion_search.generation(aep, spec, tried, self.optimizer)
        if aep.joint:
            return joint_search(spec, current, tried)
        if aep.array:
            return array_values(spec, current, tried)
        if aep.probe:
            return furthest(spec, current, self.delta, self.grid)
        if not aep.sweep:
            seen = {v for v, _, _ in tried}  # a probe's value is not run twice
            return [v for v in super().variants(aep, spec, current, tried, rng) if v not in seen]
        if not _searching(tried):
            return []
        if spec.kind == "discrete":
            seen = {v for v, _, _ in tried}
            return [c for c in spec.choices if c not in seen and c != current][:REFINE_BUDGET - len(tried)]
        return densify(spec, current, tried, REFINE_BUDGET - len(tried))

    def refine(self, aep, spec: ParamSpec, current, tried, rng):
        if aep.motion:
            return motion_search.generation(aep, spec, tried, self.optimizer)
        if aep.joint:
            return joint_search(spec, current, tried)
        if aep.probe or aep.array or "refine" not in self.parts or spec.kind == "discrete" or not _searching(tried):
            return []
        return bisect(spec, current, tried, REFINE_BUDGET - len(tried))

    def accept(self, aep, verdict) -> bool:
        """A motion rollout is kept once it brought about every missing effect of the failing action,
        and then by the novelty condition (it is judged against the motion action's own effects)."""
        if aep.motion:
            return (verdict.controller_ok and motion_search.achieved(aep.goal, verdict.unexpected)
                    and novelty(self.accept_rule, verdict.missing, verdict.unexpected))
        return super().accept(aep, verdict)

    def ended(self, aep, spec, tried) -> str:
        return motion_search.ended(aep, spec, tried, self.optimizer) if aep.motion else ""

    # ---- Ψ: pruning and look-ahead ----------------------------------------------------------------
    def promote(self, inc: Incubation, found: Discovery) -> bool:
        c = found.aep
        if "prune" in self.parts and c.mode == "focused" and c.position < len(inc.trail):
            if found.after == inc.trail[c.position][1]:
                return False  # the same atoms as the parent left there: the plan's course cannot change
        if inc.beyond is not None:  # a later failure was blamed on this incubation's discoveries (`rest`)
            ahead = found.look_ahead()
            return ahead.failed_at is None or ahead.failed_at > inc.beyond
        if "lookahead" in self.parts:
            return gets_further(found.look_ahead(), inc)
        return True


    def conditions(self, variant, worked, parent_worked, parent_failed):
        if "context" not in self.parts:
            return ()
        return tuple(lit for lit in distinguishing(worked + parent_failed, parent_worked) if lit not in variant.pre)


def held(inc: Incubation) -> tuple | None:
    """The margins every variant tried in `inc` held (`held_margins`), None if one moved."""
    return held_margins([o for tried in inc.tried.values() for _, o, _ in tried], len(inc.failure.missing))


def flat(inc: Incubation) -> str:
    """Why nothing tried in `inc` moved a missing effect toward true ('' if something did).
    Only a round 1 with variants says anything."""
    margins = held(inc)
    if margins is None:
        return ""
    spans = [f"{effect} at {m:.4f}" if m is not None else f"{effect} (no margin)"
             for effect, m in zip(inc.failure.missing, margins)]
    tried = sum(len(t) for t in inc.tried.values())
    return (f"margins flat: {tried} variants (every parameter over its whole range, every pair on an orthogonal "
            f"array) left {', '.join(spans)}; finer passes and joint searches skipped")


def orthogonal_array() -> list[tuple[int, ...]]:
    """OA(16, 5, 4, 2), Bush's construction over GF(4): row (a, b) is (b, a + t·b for t in GF(4)).
    Any two columns show each of the 16 pairs of levels exactly once (strength 2): rows (a, b) and
    (a', b') equal in columns t and t' give (t − t')·(b − b') = 0, so b = b' and then a = a' (and
    with column b, the same); 16 rows, 16 pairs, each pair once."""
    def mul(x: int, y: int) -> int:  # GF(4) = GF(2)[z] / (z² + z + 1); addition is XOR
        product = (x if y & 1 else 0) ^ ((x << 1) if y & 2 else 0)
        return product ^ 0b111 if product & 0b100 else product
    q = range(ARRAY_LEVELS)
    return [(b, *(a ^ mul(t, b) for t in q)) for a in q for b in q]


def array_aeps(plan, positions: list[int], kb: KnowledgeBase) -> list[AEP]:
    """One orthogonal array per action at `positions` with two to five numeric parameters (one
    alone, round 1 covered; past five, the array has no columns: the first five are set)."""
    out = []
    for pos in positions:
        step = plan[pos]
        k = kb[step.name]
        numeric = [s.name for s in kb.base_action(k).controller.params if s.kind != "discrete" and s.upper > s.lower]
        if not k.learned and len(numeric) >= 2:
            out.append(AEP(k.name, step.args, tuple(numeric[:ARRAY_LEVELS + 1]), "focused", pos, array=True))
    return out


def array_values(specs: tuple[ParamSpec, ...], current: tuple, tried) -> list:
    """The array's rows as settings: level i of a parameter is lower + i·(upper − lower) / 3 (the
    paper's Δn = 3 grid); a row equal to the current setting or already tried is left out."""
    levels = [paper_grid(s, ARRAY_LEVELS - 1) for s in specs]
    seen = {tuple(v) for v, _, _ in tried} | {tuple(current)}
    rows = [tuple(levels[j][row[j]] for j in range(len(specs))) for row in orthogonal_array()]
    return [r for r in dict.fromkeys(rows) if r not in seen]


def progress(aep: AEP, inc: Incubation) -> float:
    """The best score (the missing effects' smallest margin) any value of the AEP's parameters
    reached alone in `inc`: one parameter's for a finer pass, the better of a pair's."""
    scores = [o.score for p in aep.focus for _, o, _ in inc.tried.get((aep.action, aep.args, (p,)), [])]
    return max(scores, default=float("-inf"))


def _searching(tried) -> bool:
    """Nothing accepted on this target yet, and budget left."""
    return len(tried) < REFINE_BUDGET and not any(accepted for _, _, accepted in tried)


def gets_further(ahead: LookAhead, inc: Incubation) -> bool:
    """Past a_f, or failing otherwise than the failed plan did."""
    if ahead.failed_at is None or ahead.failed_at > inc.failed_at:
        return True
    return ahead.failed_at != inc.failed_at or set(ahead.missing) != set(inc.failure.missing)


def blame(inc: Incubation, kb: KnowledgeBase) -> list[int]:
    """Plan positions before a_f whose observed change broke a precondition of a_f that did
    not hold when a_f ran (deleted it, or added what it requires absent), latest first.

    Unexpected changes to a_f's arguments alone are not blamed: in a 7-step kitchen plan
    nearly every step changes the cup (moving it, `prepped` after a shake), so blaming them
    would put most of the prefix first and keep a hidden rule from defocused babbling."""
    plan, failed_at, trail = inc.plan, inc.failed_at, inc.trail
    if failed_at >= len(trail):
        return []
    step = plan[failed_at]
    k = kb[step.name]
    pre = ground_literals(k.pre, tuple(p.name for p in k.params), step.args)
    before = trail[failed_at][0]
    unmet = [lit for lit in pre if (Fact(lit.predicate, lit.args) in before) != lit.positive]
    out = []
    for j in range(failed_at - 1, -1, -1):
        b, a = trail[j]
        change = Change.between(b, a)
        broke = any((Fact(lit.predicate, lit.args) in change.deleted) if lit.positive
                    else (Fact(lit.predicate, lit.args) in change.added) for lit in unmet)
        if broke:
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


def furthest(spec: ParamSpec, current, delta: int, grid: str) -> list:
    """The one value of the Δn grid furthest from the current setting (a bound, for a numeric
    parameter; the first other choice, for a discrete one), the grid's first value on a tie."""
    if spec.kind == "discrete":
        return [c for c in spec.choices if c != current][:1]
    values = variant_values(spec, delta, grid, current, None)
    return [max(values, key=lambda v: abs(v - current))] if values else []


def _fresh(spec: ParamSpec, current, values, budget: int) -> list:
    """`values` rounded, without the current setting, at most `budget` of them."""
    out = []
    for v in values:
        v = round(float(v), 6)
        if not (isinstance(current, (int, float)) and np.isclose(v, current)) and v not in out:
            out.append(v)
    return out[:budget]


def bisect(spec: ParamSpec, current, tried, budget: int) -> list:
    """The midpoint of every interval between neighbouring tried values whose outcomes differ,
    unless the interval is already narrower than MIN_STEP_FRACTION of the range."""
    points = sorted({v: o for v, o, _ in tried}.items())
    min_step = (spec.upper - spec.lower) * MIN_STEP_FRACTION
    mids = [(va + vb) / 2 for (va, oa), (vb, ob) in zip(points, points[1:]) if oa != ob and vb - va >= 2 * min_step]
    return _fresh(spec, current, mids, budget)


def densify(spec: ParamSpec, current, tried, budget: int) -> list:
    """The midpoint of every interval between neighbouring tried values and the bounds: the
    grid spacing halved, coarse to fine, never below MIN_STEP_FRACTION of the range."""
    points = sorted({spec.lower, spec.upper, *(v for v, _, _ in tried)})
    min_step = (spec.upper - spec.lower) * MIN_STEP_FRACTION
    mids = [(a + b) / 2 for a, b in zip(points, points[1:]) if b - a >= 2 * min_step]
    return _fresh(spec, current, mids, budget)


def joint_search(specs: tuple[ParamSpec, ...], current: tuple, tried, budget: int = JOINT_BUDGET) -> list:
    """The next pair of values for two parameters searched together: one at a time, the
    point of a JOINT_LATTICE² lattice over both ranges that maximises a Gaussian process's
    upper confidence bound, where a tried pair scores 1 if its outcome differs from the
    outcome seen most often (the failure being babbled away from) and 0 if not, and the
    current setting counts as a 0 (it failed).

    Deterministic (no random draw; ties go to the first lattice point).  While every
    outcome is the same the mean is flat, so each pick is the lattice point farthest
    from all tried ones in the GP's metric: a space-filling design that covers the
    square ever more finely.  Once a pair behaves otherwise, the mean rises around it
    and the search looks there, while the variance term keeps exploring.  It stops at
    an accepted variant or after `budget` pairs.

    What that guarantees, with nothing but failures to learn from (the worst case):
    the 48 pairs of JOINT_BUDGET fall in every square success window whose side is a
    quarter of both ranges, wherever it lies (tested over 441 placements), and in 96 %
    of the placements of a window a fifth of both ranges wide."""
    if len(tried) >= budget or any(accepted for _, _, accepted in tried):
        return []
    lows = np.array([s.lower for s in specs])
    spans = np.array([s.upper - s.lower for s in specs])
    lattice = np.array(np.meshgrid(*[np.linspace(0, 1, JOINT_LATTICE)] * 2, indexing="ij")).reshape(2, -1).T
    outcomes = [o for _, o, _ in tried]
    common = max(outcomes, key=outcomes.count) if outcomes else None
    seen = [(np.asarray(current, float) - lows) / spans] + [(np.asarray(v, float) - lows) / spans for v, _, _ in tried]
    scores = np.array([0.0] + [float(o != common) for o in outcomes])
    x = np.array(seen)
    gram = motion_search.rbf(x, x, JOINT_LENGTH) + 1e-6 * np.eye(len(x))
    cross = motion_search.rbf(lattice, x, JOINT_LENGTH)
    weights = np.linalg.solve(gram, scores)
    mean = cross @ weights
    var = np.clip(1.0 - np.einsum("ij,ji->i", cross, np.linalg.solve(gram, cross.T)), 0.0, None)
    ucb = mean + JOINT_KAPPA * np.sqrt(var)
    taken = {tuple(np.round(p, 6)) for p in x}
    for i in np.argsort(-ucb, kind="stable"):
        if tuple(np.round(lattice[i], 6)) not in taken:
            return [tuple(round(float(lo + sp * u), 6) for lo, sp, u in zip(lows, spans, lattice[i]))]
    return []

