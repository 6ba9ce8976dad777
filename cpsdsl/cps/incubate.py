"""Passive and active incubation: which actions to babble, with which settings,
and which outcomes to keep (Algorithms 2 and 3 of Gizzi et al.).

Pure functions of the plan, the knowledge base, observed atoms and a seeded
`numpy.random.Generator`; the agent runs what they propose in the world.
Strategies live in a small registry so better ones can be added later.
"""

from __future__ import annotations

import itertools
import importlib
from dataclasses import dataclass, field
from typing import Callable, Iterator, Protocol

import numpy as np

from ..model import LOCATION_TYPE, Fact, Literal, Model, Param, ParamSpec
from .executor import Change, ground_literals, literal_text
from .kb import KAction, KnowledgeBase

from .options import ACCEPT_RULES, GRIDS, INFORMED_PARTS, IPS_SIGMA, STRATEGIES  # noqa: F401  (the registries' home)


@dataclass(frozen=True)
class AEP:
    """An action-entity-parameter candidate c(a, E_a, p), and where to run it."""

    action: str  # a KAction name
    args: tuple[str, ...]
    params: tuple[str, ...]  # the focus parameter, after any already varied on top of it
    mode: str  # "focused" | "defocused" | "motion"
    position: int  # index of the plan step whose saved state is the failure context
    sweep: int = 0  # a later pass over the same action, arguments and parameter (a finer search)
    joint: bool = False  # the last two parameters are searched together, a value being a pair
    probe: bool = False  # one value only, the one furthest from the current setting (before the grid)
    motion: int = 0  # a motion search (`motion_search`): its seed; a value sets every parameter of `params`
    goal: tuple[str, ...] = ()  # a motion search's target: the failing action's missing effects
    array: bool = False  # an orthogonal array over the Δn grid: a value sets every parameter of `params`
    held: tuple = ()  # a motion search after flat margins: the margins round 1 held (it ends unless one moves)

    @property
    def many(self) -> bool:
        """A value is a tuple, one per parameter of the focus."""
        return self.joint or self.array or bool(self.motion)

    @property
    def key(self) -> tuple:
        """What an incubation babbles at most once."""
        return self.action, self.args, self.params, self.sweep, self.joint, self.probe, self.motion, self.array

    @property
    def focus(self) -> tuple[str, ...]:
        """The parameters this AEP sets: the last one, the last two searched jointly, or all of them."""
        return self.params if self.motion or self.array else self.params[-2:] if self.joint else self.params[-1:]

    @property
    def target(self) -> tuple:
        """The action, arguments and parameters, whichever pass: what its values are tried on."""
        return self.action, self.args, self.params

    def __str__(self) -> str:
        return (f"{self.action}({', '.join(self.args)})[{'×'.join(self.focus)}]"
                + (f"#{self.sweep}" if self.sweep else "") + ("#probe" if self.probe else "")
                + ("#array" if self.array else ""))


@dataclass(frozen=True)
class Outcome:
    """What a variant did from the failure context, as a search compares outcomes: the controller's
    success and the atoms after.  The score (the missing effects' smallest margin) and the simulated
    seconds ride along without taking part in the comparison."""

    ok: bool
    after: frozenset
    score: float = field(default=0.0, compare=False)
    sim_s: float = field(default=0.0, compare=False)
    margins: tuple = field(default=(), compare=False)  # each missing effect's margin (None: nothing measures it)


@dataclass(frozen=True)
class Failure:
    """A diagnosed failure: the failing action, as its base action on its base
    arguments (so every variant of `push` on the cover is the same action), and
    the effects it promised that were not observed."""

    action: str
    args: tuple[str, ...]
    missing: tuple[str, ...]

    def __str__(self) -> str:
        return f"{self.action}({', '.join(self.args)}) missing {', '.join(self.missing) or 'the goal'}"


def diagnose(kb: KnowledgeBase, step, missing: tuple[str, ...]) -> Failure | None:
    """The failure of a failed step, judged on what its base action promises.

    None when the step is a learned variant that achieved all of its parent's
    effects and missed only the extra effects it was learned with: the variant did
    not reproduce its discovery, which is no new failure of the world."""
    name, args = kb.base_call(step)
    base = kb.model.action(name)
    promised = {literal_text(e) for e in ground_literals(base.eff, tuple(p.name for p in base.params), args)}
    own = tuple(m for m in missing if m in promised)
    if kb[step.name].learned and missing and not own:
        return None
    return Failure(name, args, own or missing)


@dataclass
class Incubation:
    """The incubation of one failure (Algorithm 1's inner loop, kept per failure).

    Its schedule (focused, defocused, further rounds), the AEPs it has already
    babbled and its Ψ are its own, so a second failure starts afresh while what
    the first one learned stays in K, and a failure that comes back resumes."""

    id: int
    failure: Failure
    plan: list = field(default_factory=list)  # the latest failed plan of this failure
    failed_at: int = 0
    tokens: list = field(default_factory=list)  # world states before each step of that plan
    episode: int = 0  # the episode of that plan
    mode: str | None = None
    round: int = 1
    stage: int = 0  # the strategy's own place in its schedule within a round
    queue: list = field(default_factory=list)
    contexts: list = field(default_factory=list)  # the tokens the queued AEPs' positions refer to
    context_episode: int = 0  # the episode they were saved in
    trail: list = field(default_factory=list)  # (atoms before, atoms after) of each executed step of that plan
    explored: set = field(default_factory=set)  # AEP keys already babbled here
    tried: dict = field(default_factory=dict)  # AEP target -> [(value, outcome, accepted)] of every pass
    untried: list[str] = field(default_factory=list)  # Ψ: its learned actions not yet executed in a plan
    resolved: bool = False  # an episode got past the failing action
    stopped: str = ""  # why the strategy ended its search early ('' while it has not)
    beyond: int | None = None  # a later failure was blamed on a discovery of this one: past which step of
    # `plan` a new discovery's look-ahead must get (informed's `rest` part; None: never blamed)


# --------------------------------------------------------------------------
# Algorithm 2: AEP generation


def ips_order(n: int, sigma: float, rng: np.random.Generator) -> list[int]:
    """An ordering of positions 0..n-1 of the reversed prefix (0 = a_f) drawn without
    replacement from a half-normal: steps near the failure come first, most often."""
    remaining = list(range(n))
    order = []
    while remaining:
        i = int(abs(rng.normal(0.0, sigma)))
        if i < len(remaining):
            order.append(remaining.pop(i))
    return order


def prefix_order(failed_at: int, sigma: float, rng: np.random.Generator) -> list[int]:
    """Plan positions of π[0:a_f] (a_f included) in IPS order."""
    reversed_prefix = list(range(failed_at, -1, -1))
    return [reversed_prefix[i] for i in ips_order(len(reversed_prefix), sigma, rng)]


def focused_aeps(plan, failed_at: int, kb: KnowledgeBase, sigma: float, rng, round_: int = 1,
                 order: list[int] | None = None) -> list[AEP]:
    """The failed plan's own actions and arguments, each parameter as the focus.

    Round 1 varies the actions of the original domain; later rounds vary a further
    parameter of learned variants (the paper's two-parameter `push` discovery).
    `order` is the plan positions to babble, in order (default: IPS over the prefix)."""
    out = []
    for pos in prefix_order(failed_at, sigma, rng) if order is None else order:
        step = plan[pos]
        k = kb[step.name]
        for params in _focus_params(kb, k, round_, rng):
            out.append(AEP(k.name, step.args, params, "focused", pos))
    return out


def _focus_params(kb: KnowledgeBase, k: KAction, round_: int, rng) -> list[tuple[str, ...]]:
    specs = kb.base_action(k).controller.params
    if not specs or (k.learned != (round_ > 1)):
        return []
    varied = k.provenance.params if k.learned else ()
    free = [s.name for s in specs if s.name not in varied]
    return [varied + (free[i],) if k.learned else (free[i],) for i in rng.permutation(len(free))]


def defocused_aeps(plan, failed_at: int, kb: KnowledgeBase, state: frozenset[Fact], objects: dict[str, str],
                   sigma: float, rng, order: list[int] | None = None) -> list[AEP]:
    """The prefix's parameterisable actions applied to every type-compatible entity
    that is not one of the plan's arguments.

    A learned variant in the plan contributes its base action (the controller it
    varies), so a plan full of variants still has every skill babbled.  `objects`
    are the objects the agent observes (name -> type).  A binding is kept only where
    the action's preconditions hold in the failure context, which is how location
    parameters get their value; a learned action whose preconditions did not hold
    where it was found could never be planned."""
    model = kb.model
    plan_args = {a for step in plan for a in kb.base_call(step)[1]}
    out, seen = [], set()
    for pos in prefix_order(failed_at, sigma, rng) if order is None else order:
        k = kb[kb.base_action(kb[plan[pos].name]).name]
        if not kb.base_action(k).controller.params:
            continue
        choices = []
        for p in k.params:
            of_type = [o for o, t in objects.items() if model.is_subtype(t, p.type)]
            choices.append(of_type if p.type == LOCATION_TYPE else [o for o in of_type if o not in plan_args])
        bindings = []
        for combo in itertools.product(*choices):
            if (k.name, combo) in seen or not any(objects[a] != LOCATION_TYPE for a in combo):
                continue
            pre = ground_literals(k.pre, tuple(p.name for p in k.params), combo)
            if all((Fact(lit.predicate, lit.args) in state) == lit.positive for lit in pre):
                bindings.append(combo)
        for i in rng.permutation(len(bindings)):
            combo = bindings[i]
            seen.add((k.name, combo))
            for params in _focus_params(kb, k, 1, rng):
                out.append(AEP(k.name, combo, params, "defocused", pos))
    return out


def joint_aeps(plan, positions: list[int], kb: KnowledgeBase, inc: "Incubation") -> list[AEP]:
    """Pairs of numeric parameters of the actions at `positions`, to be searched together:
    for a success that needs two settings changed at once, which no search along one
    parameter through the current setting can reach.  A pair is left out once either of
    its parameters alone gave an accepted variant here (further rounds build on that)."""
    out = []
    for pos in positions:
        step = plan[pos]
        k = kb[step.name]
        if k.learned:
            continue
        numeric = [s.name for s in kb.base_action(k).controller.params if s.kind != "discrete"]
        for pair in itertools.combinations(numeric, 2):
            if any(accepted for p in pair for _, _, accepted in inc.tried.get((k.name, step.args, (p,)), [])):
                continue
            out.append(AEP(k.name, step.args, pair, "focused", pos, joint=True))
    return out


# --------------------------------------------------------------------------
# Algorithm 3: parameter variants


def variant_values(spec: ParamSpec, delta: int, grid: str, current, rng: np.random.Generator) -> list:
    """Values of one parameter to try, the current setting excluded.

    paper: lower + i * (upper - lower) / Δn for i = 0..Δn (Δn + 1 points);
    code:  Δn evenly spaced points including both bounds (the authors' linspace).
    Discrete: every choice when there are fewer than Δn, else Δn drawn at random."""
    if spec.kind == "discrete":
        choices = [c for c in spec.choices if c != current]
        if len(spec.choices) < delta:
            return choices
        picked = rng.choice(len(spec.choices), size=delta, replace=False)
        return [spec.choices[i] for i in sorted(picked) if spec.choices[i] != current]
    if grid == "paper":
        values = paper_grid(spec, delta)
    else:
        values = [round(float(v), 6) for v in np.linspace(spec.lower, spec.upper, delta)]
    return [v for v in values if not np.isclose(v, current)]


def paper_grid(spec: ParamSpec, delta: int) -> list[float]:
    """The paper's Δn grid of a numeric parameter: lower + i * (upper - lower) / Δn, i = 0..Δn."""
    return [round(float(spec.lower + i * (spec.upper - spec.lower) / delta), 6) for i in range(delta + 1)]


# --------------------------------------------------------------------------
# Evaluation: inheritance and novelty conditions


def inheritance(missing: tuple[str, ...], change: Change, args: tuple[str, ...]) -> bool:
    """Focused: the parent's effects all observed, and no unexpected *loss* on the
    action's arguments (a push that knocks the cover out of reach is rejected;
    derived gains such as `prepped` after a shake are not losses)."""
    return not missing and not change.touches(set(args)).deleted


def novelty(rule: str, missing: tuple[str, ...], change: Change) -> bool:
    """Defocused acceptance, by rule:
    novel  -- at least one novel effect (the parent's effects met or not), the default;
    paper  -- ψ_c ⊂ ψ_ĉ: the parent's effects met and at least one novel effect;
    code   -- the authors' code: the parent's effects NOT met and a novel effect appeared."""
    novel = bool(change)
    if rule == "novel":
        return novel
    if rule == "paper":
        return novel and not missing
    if rule == "code":
        return novel and bool(missing)
    raise ValueError(rule)


def lift_effects(k: KAction, args: tuple[str, ...], expected: tuple[Literal, ...], observed: frozenset[Fact],
                 change: Change, model: Model, objects: dict[str, str]) -> tuple[tuple[Param, ...], tuple[Literal, ...], bool]:
    """A defocused variant's parameters and effects: exactly what was observed, typed soundly.

    Parent effects that held, plus every novel change.  Atoms over the action's own
    arguments are lifted to its parameters, and each lifted parameter takes the type
    of the entity it was observed on (never the parent's broader type: pressing a
    button says nothing about pushing a cup), checked against every predicate that
    uses it.  The third value says the variant must be specialised to its binding:
    some effect names another entity, an argument repeats, or no sound typing exists."""
    names = tuple(p.name for p in k.params)
    to_param = {a: n for n, a in zip(names, args)}
    params = tuple(Param(p.name, objects.get(a, p.type)) for p, a in zip(k.params, args))
    specialise = len(set(args)) < len(args)
    effects = []
    held = [e for e in expected if (Fact(e.predicate, e.args) in observed) == e.positive]
    novel = [Literal(f.predicate, f.args, True) for f in sorted(change.added, key=_key)]
    novel += [Literal(f.predicate, f.args, False) for f in sorted(change.deleted, key=_key)]
    for lit in held + novel:
        if any(a not in to_param for a in lit.args):
            specialise = True
        effects.append(Literal(lit.predicate, tuple(to_param.get(a, a) for a in lit.args), lit.positive))
    typed = {p.name: p.type for p in params}
    for lit in [*k.pre, *effects]:
        for a, slot in zip(lit.args, model.predicate(lit.predicate).params):
            if a in typed and not model.is_subtype(typed[a], slot.type):
                specialise = True
    return params, tuple(dict.fromkeys(effects)), specialise


def _key(f: Fact):
    return (f.predicate, f.args)


# --------------------------------------------------------------------------
# Margins: did anything move a missing effect toward true?

FLAT_TOL = 1e-3  # margins (m, rad, fractions) closer than this are "unchanged": 1 mm, 0.06 degrees
FLAT_SHARE = 0.1  # progress under this share of the way to true is "moved a little, then held"


def held_margins(outcomes: list, n: int, reference: tuple = ()) -> tuple | None:
    """The margins every one of `outcomes` held, effect by effect (None where nothing measures an
    effect), or None when some outcome moved one of the `n` missing effects toward true.

    Relative, not absolute: an outcome moved effect i when its margin rose above the reference
    (`reference[i]`, else the median over `outcomes`: what most variants left, the failure's own
    margin where the parameters do nothing) by more than FLAT_SHARE of the reference's distance
    from true, and by more than FLAT_TOL.  A chained door that a strong grip wiggles 0.015 rad of
    its 0.30 to open has held; a cover pushed 2 cm of the 5 it must go has moved.  Moving away
    from true is no progress.  An effect nothing measures has held while it stays missing.  A
    variant whose controller failed did not act (far_switch's press, out of reach every time): it
    is no evidence, and with no other there is nothing to say."""
    outcomes = [o for o in outcomes if o.ok]
    if not outcomes or any(len(o.margins) != n for o in outcomes):
        return None
    out: list[float | None] = []
    for i in range(n):
        values = [o.margins[i] for o in outcomes if o.margins[i] is not None]
        if not values:
            out.append(None)
            continue
        ref = reference[i] if reference and reference[i] is not None else float(np.median(values))
        if max(values) - ref > max(FLAT_TOL, FLAT_SHARE * abs(ref)):
            return None
        out.append(round(ref, 6))
    return tuple(out)


# --------------------------------------------------------------------------
# Contexts: what an action's own arguments looked like where it ran


def context_of(state: frozenset[Fact], k: KAction, args: tuple[str, ...], model: Model) -> frozenset[Literal]:
    """The atoms of `state` over the step's arguments only, lifted to `k`'s parameters,
    each a literal `k` could require (every argument's type fits the predicate's slot).
    An argument that repeats lifts to nothing: its atoms cannot be told apart."""
    if len(set(args)) < len(args):
        return frozenset()
    to_param = dict(zip(args, k.params))
    out = set()
    for f in state:
        if not f.args or any(a not in to_param for a in f.args):
            continue
        slots = model.predicate(f.predicate).params
        if all(model.is_subtype(to_param[a].type, slot.type) for a, slot in zip(f.args, slots)):
            out.add(Literal(f.predicate, tuple(to_param[a].name for a in f.args)))
    return frozenset(out)


def distinguishing(where: list[frozenset[Literal]], elsewhere: list[frozenset[Literal]]) -> tuple[Literal, ...]:
    """Literals that hold in every context of `where` and in none of `elsewhere` (as they
    are), or in every one of `elsewhere` and none of `where` (negated): what tells the
    two kinds of context apart.  Nothing when either kind was never seen."""
    if not where or not elsewhere:
        return ()
    here, there = frozenset.intersection(*where), frozenset.intersection(*elsewhere)
    found = [lit for lit in here if not any(lit in c for c in elsewhere)]
    found += [Literal(lit.predicate, lit.args, False) for lit in there if not any(lit in c for c in where)]
    return tuple(sorted(found, key=lambda lit: (lit.predicate, lit.args, lit.positive)))


# --------------------------------------------------------------------------
# Strategies (a plain registry, as pyperplan registers its searches)


class Strategy(Protocol):
    """How an incubation babbles: everything of it that is a choice, and nothing else.

    The agent loop runs what a strategy decides and holds no strategy-specific
    logic: it executes variants from the failure context, judges them, grows K
    and traces every step.  A new strategy is one class here (or in its own
    module) and one line in STRATEGIES; `--strategy` and the bench's list come
    from the registry."""

    name: str

    @classmethod
    def from_options(cls, options) -> "Strategy":
        """Built from the run's options (`cps.agent.Options`: sigma, delta, grid, accept, ...)."""

    keep_exploring: bool  # after a failure, babble AEP after AEP until a variant is promoted (else one AEP)
    judges_rest: bool  # a later failure may be blamed on an earlier discovery, whose incubation then resumes

    def schedule(self, inc: Incubation, kb: KnowledgeBase, failure_state, objects: dict[str, str],
                 rng: np.random.Generator) -> Iterator[list[AEP]]:
        """Candidate lists for `inc`, in order; the agent stops at the first one with AEPs it has
        not babbled yet.  A list belongs to `inc.mode` / `inc.round` as the strategy sets them.
        `failure_state()` restores the failure context and returns its atoms."""

    def variants(self, aep: AEP, spec: ParamSpec, current, tried: list[tuple], rng: np.random.Generator) -> list:
        """Values of the focus parameter to try first; `tried` is (value, outcome, accepted) of
        every value this incubation already tried on the AEP's target (an `Outcome`)."""

    def refine(self, aep: AEP, spec: ParamSpec, current, tried: list[tuple], rng: np.random.Generator) -> list:
        """Further values once those are tried (`tried` as for `variants`, this pass's values
        included).  [] ends the AEP."""

    def accept(self, aep: AEP, verdict) -> bool:
        """Whether a variant's outcome (`executor.Verdict`) is kept in K."""

    def promote(self, inc: Incubation, found: "Discovery") -> bool:
        """Whether a learned action goes to Ψ: the next episodes force it into a plan."""

    def ended(self, aep: AEP, spec, tried: list[tuple]) -> str:
        """Why the AEP's search ended, for the trace; '' when there is nothing to say."""

    def conditions(self, variant: KAction, worked: list[frozenset], parent_worked: list[frozenset],
                   parent_failed: list[frozenset]) -> tuple[Literal, ...]:
        """Preconditions to add to a focused variant that carried out what its parent failed
        to: the contexts (`context_of`) where the variant worked, where its parent worked
        and where its parent failed in this run."""


@dataclass(frozen=True)
class LookAhead:
    """The rest of the failed plan run on from a discovery's outcome: where it failed
    (None: it got through) and the effects missing there."""

    failed_at: int | None
    missing: tuple[str, ...]


@dataclass(frozen=True)
class Discovery:
    """An accepted variant just added to K, as its strategy sees it when deciding on Ψ."""

    aep: AEP
    name: str
    after: frozenset  # the atoms its execution left, from the failure context
    look_ahead: Callable[[], LookAhead]  # continue the failed plan from there (counted in TAC)


@dataclass(frozen=True)
class PaperStrategy:
    """Gizzi et al.: IPS focused incubation, then defocused, then further rounds of
    focused incubation on learned variants; the inheritance condition for focused
    candidates, the novelty condition (`accept` rule) for defocused ones; every
    accepted variant is tried in a plan."""

    sigma: float = IPS_SIGMA
    delta: int = 3
    grid: str = "paper"
    accept_rule: str = "novel"
    name = "paper"
    keep_exploring = False
    judges_rest = False  # every accepted variant is tried, whatever happens after it

    @classmethod
    def from_options(cls, options) -> "PaperStrategy":
        return cls(options.sigma, options.delta, options.grid, options.accept)

    def schedule(self, inc, kb, failure_state, objects, rng):
        plan, failed_at = inc.plan, inc.failed_at
        for _ in range(3):  # focused, defocused, one further round: a non-empty list, or none exists
            if inc.mode is None:
                inc.mode = "focused"
                yield focused_aeps(plan, failed_at, kb, self.sigma, rng, inc.round)
            elif inc.mode == "focused" and inc.round == 1:
                inc.mode = "defocused"
                yield defocused_aeps(plan, failed_at, kb, failure_state(), objects, self.sigma, rng)
            else:
                inc.mode, inc.round = "focused", inc.round + 1
                yield focused_aeps(plan, failed_at, kb, self.sigma, rng, inc.round)

    def variants(self, aep: AEP, spec: ParamSpec, current, tried, rng):
        return variant_values(spec, self.delta, self.grid, current, rng)

    def refine(self, aep: AEP, spec: ParamSpec, current, tried, rng):
        return []

    def accept(self, aep: AEP, verdict) -> bool:
        if not verdict.controller_ok:
            return False
        if aep.mode == "focused":
            return inheritance(verdict.missing, verdict.unexpected, aep.args)
        return novelty(self.accept_rule, verdict.missing, verdict.unexpected)

    def promote(self, inc: Incubation, found: Discovery) -> bool:
        return True

    def ended(self, aep: AEP, spec, tried) -> str:
        return ""  # a grid ends where it ends

    def conditions(self, variant, worked, parent_worked, parent_failed):
        return ()  # the paper learns a variant's effects, never when it applies


def strategy(options) -> Strategy:
    """The strategy `options.strategy` names, built from the run's options."""
    module, cls = STRATEGIES[options.strategy].split(":")
    return getattr(importlib.import_module(module), cls).from_options(options)
