"""The one knowledge writer: what a resolved failure teaches Σ, as preconditions and facts.

The paper's learned domain says *that* a variant worked only through its lower
cost, so a planner that ignores costs (or a satisficing one) plans the failing
parent again (issue 22).  When an incubation is resolved by a focused
discovery, the parent (the failing action, on its base arguments) learns a
precondition that excludes the context it failed in, and the discovery learns
the context it worked in.  The evidence is every execution of the parent the
run saw (episode steps, babbled variants, look-aheads): the atoms before it,
its arguments, whether it did what it says.  The context is, in this order:

1. an existing predicate over the action's arguments that holds wherever the
   parent failed and nowhere it worked, or the reverse (`incubate.distinguishing`);
2. a predicate *invented* from what the camera and the joints' encoders report of
   the arguments just before the action ran (FEATURES: sizes, type, shape kind,
   colour, position, height, joint positions, and between two entity arguments the
   distance of their centres, `distance(o, w)`; never mass or friction): the simplest
   separator of the cases where the parent failed from those where it worked, one
   threshold or one equality on one feature, else a conjunction of two, e.g.
   `predicate learned_wide(o: item) := size_x(o) >= 0.11`.  What an object is (its
   size, shape, colour) comes before where it stands or how it is set: a state
   separates only more than one object, or one object in two states, since one
   object that failed where it stood is a fact about that object;
3. where nothing perceivable separates them (or the parent never worked), an
   object-level fact, `learned_resists_push(cover)`: knowledge about that object,
   not about a kind; where a separator holds of some of the objects that failed,
   it is kept for them and the others are listed by name in the same predicate
   (`learned_wide_or_resists_push`: a kind and its exceptions).

A variant the search credited that never worked where its parent fails is no
discovery: it loses its preference, so the parent is planned where it works.

An invented predicate over a joint's position is a fluent, a state the plan changes (a
drawer that an earlier step left far out): each action whose cases all changed it the same
way gets it as an effect (`fluent_effects`), so a planner knows when it holds, and the
executor judges that effect on what was perceived after the action (`fluent_facts`).

Every strategy learns this way, after its search (the agent hands over its
evidence when the run's outputs are written), so the paper strategy's episodes,
variants and acceptance stay the paper's.  `--knowledge-form costs` writes the
paper's cost-only domain instead.  The cases are kept (lessons.json), so a run
from this knowledge recomputes the lessons on all of them: a lesson a later
world contradicts is revised, not stacked, and what still holds of the evidence
is kept (`cpsdsl campaign`).  A separator is knowledge about the evidence, not a
cause: the red cover that happened to be the heavy one teaches `colored(o, red)`.
"""

from __future__ import annotations

import itertools
import json
import math
from dataclasses import dataclass, field, replace
from pathlib import Path

from ..ground import Observer, Snapshot, WorldDiverged
from ..io import read_input
from ..model import LOCATION_TYPE, Fact, GAnd, GCompare, GRel, Literal, Model, Param, Predicate, Str, Var
from ..provenance import PREDICATE_PREFIX as PREFIX
from .executor import literal_text, parse_literal
from .incubate import context_of, distinguishing

MAX_EVIDENCE_BYTES = 64 * 2**20  # lessons.json: every execution a run saw (about 1 KB each)
# Two values closer than this (m, or rad for a revolute joint) are the same to perception: PyBullet's
# boxes of one cover differ by micrometres between episodes, which must not separate anything.
RESOLUTION = 0.01


@dataclass(frozen=True)
class Feature:
    """A perceivable feature an invented predicate may compare: a measure of the language
    (with the words for above / below a threshold) or a word a relation compares with
    (`colored`, `shaped`, `typed`).  `state`: where the entity is or how it is set, not what it is."""

    key: str  # in a Case's features: a measure's name, `joint:NAME`, `color`, `shape` or `type`
    group: int  # the order of preference of what an invented predicate compares (simplest first)
    above: str = ""
    below: str = ""
    state: bool = False

    def atom(self, var: Var, op: str, value, other: Var | None = None) -> GCompare | GRel:
        """The grounding `var`'s feature OP value (op `==` for a word); `other`: the argument a
        relation between two objects (`distance@J`) is measured to."""
        if other is not None:
            return GCompare("distance", (var, other), op, value)
        if self.key in RELATION_OF:
            return GRel(RELATION_OF[self.key], (var, Str(value)))
        if self.key.startswith("joint:"):
            return GCompare("joint", (var, Str(self.key[len("joint:"):])), op, value)
        return GCompare(self.key, (var,), op, value)

    def word(self, op: str, value) -> str:
        """The word the invented predicate is named with."""
        if self.key in RELATION_OF:
            return {"color": f"looks_{value}", "type": f"a_{value}"}.get(self.key, str(value))
        return self.above if op == ">=" else self.below


RELATION_OF = {"color": "colored", "shape": "shaped", "type": "typed"}
BETWEEN = "distance@"  # a Case's feature of entity argument i: its centre's distance to argument J's (J > i)
FEATURES = {f.key: f for f in (
    Feature("size_x", 0, "wide", "narrow"), Feature("size_y", 0, "deep", "shallow"), Feature("size_z", 0, "thick", "thin"),
    Feature("type", 1), Feature("shape", 1), Feature("color", 2),
    Feature("position_x", 3, "far", "near", True), Feature("position_y", 3, "left", "right", True),
    Feature("height", 3, "high", "low", True))}


def feature(key: str) -> Feature | None:
    """FEATURES' entry, or a joint's position (`joint:NAME`, a state); None for a key no feature
    has (a lessons.json another version wrote)."""
    if key.startswith("joint:"):
        j = key[len("joint:"):]
        return Feature(key, 4, f"{j}_high", f"{j}_low", True)
    if key.startswith(BETWEEN) and key[len(BETWEEN):].isdecimal():
        return Feature(key, 3, "apart", "close", True)
    return FEATURES.get(key)


def between(looks: list[dict], i: int) -> dict[str, float]:
    """What the camera gives between entity argument `i` and each later one: the distance of their
    centres (the language's `distance(a, b)`), from their perceived positions and heights."""
    def centre(f: dict):
        xyz = [f.get(k) for k in ("position_x", "position_y", "height")]
        return xyz if all(isinstance(v, float) for v in xyz) else None

    here = centre(looks[i])
    out = {}
    for j in range(i + 1, len(looks)):
        there = centre(looks[j])
        if here is not None and there is not None:
            out[f"{BETWEEN}{j}"] = round(math.dist(here, there), 6)
    return out


@dataclass(frozen=True)
class Seen:
    """One execution of an action of Σ: the controller that ran (its KAction), on which
    step arguments, from which atoms and what was perceived of its arguments (`look`), and
    whether it did what its PDDL says without undoing an atom over its arguments (a push
    that throws the cover out of reach)."""

    action: object  # a cps.kb.KAction (a babbled variant is one too, with its own setting)
    args: tuple[str, ...]
    before: frozenset[Fact]
    ok: bool
    looked: dict = field(default_factory=dict)  # argument -> its features (`perceived`), as it was before
    after: dict = field(default_factory=dict)  # argument -> its features just after (a fluent's change)


def look(world, args) -> dict[str, dict]:
    """What perception reports of each of `args` that is an entity, now: the features of `perceived`
    (nothing if the world is no longer physical: nothing is concluded from it)."""
    try:
        snap = world.snapshot()
    except WorldDiverged:
        return {}
    return {a: perceived(snap, a) for a in args if a in snap.bodies}


@dataclass(frozen=True)
class LearnedPredicate:
    """A predicate the learner added to the domain: invented (a grounding the later run
    evaluates on its world's snapshot), object-level (`grounding` None, its `facts`), or both:
    a kind and the objects it holds of by name (the exceptions a later world taught)."""

    name: str
    params: tuple[Param, ...]
    grounding: GCompare | None = None
    facts: frozenset[tuple[str, ...]] = frozenset()

    @property
    def atoms(self) -> tuple:
        """The comparisons and relations its grounding joins with `and` (one, or a conjunction of two)."""
        return self.grounding.items if isinstance(self.grounding, GAnd) else (self.grounding,)

    def text(self) -> str:
        """The declaration in the scenario language (learned.cpsd)."""
        params = ", ".join(f"{p.name}: {p.type}" for p in self.params)
        return f"predicate {self.name}({params}) := {' and '.join(map(_atom_text, self.atoms))}"

    def holds(self, snapshot: Snapshot | None, world: Model) -> frozenset[Fact]:
        """Its ground facts in `world`: the object-level ones of its objects, or the grounding
        evaluated on `snapshot` by the grounding code every predicate is evaluated with."""
        objects = world.objects()
        listed = frozenset(Fact(self.name, args) for args in self.facts if all(a in objects for a in args))
        if self.grounding is None or snapshot is None:
            return listed
        only = replace(world, predicates=(Predicate(self.name, self.params, self.grounding),))
        return listed | Observer(only).observe(snapshot)


def _atom_text(g: GCompare | GRel) -> str:
    """One comparison or relation of an invented grounding, as the scenario language writes it."""
    args = ", ".join(a.name if isinstance(a, Var) else a.value for a in g.args)
    if isinstance(g, GRel):
        return f"{g.name}({args})"
    return f"{g.measure}({args}) {g.op} {g.value:g}"


def perceived(snap: Snapshot, name: str) -> dict[str, float | str]:
    """Every feature of an entity present in `snap`: its box's sizes, its centre's position and
    height, its joints' positions, its shape's kind, colour word and type."""
    b = snap.bodies[name]
    out: dict[str, float | str] = {f"size_{a}": round(b.hi[i] - b.lo[i], 6) for i, a in enumerate("xyz")}
    out.update(position_x=round(b.pos[0], 6), position_y=round(b.pos[1], 6), height=round(b.pos[2] - snap.table_top, 6))
    out.update({f"joint:{j}": round(q, 6) for (e, j), q in sorted(snap.joints.items()) if e == name})
    look_ = snap.looks.get(name)
    if look_ is not None:
        out.update(shape=look_.shape, color=look_.color, **({"type": look_.type} if look_.type else {}))
    return out


def same_controller(a, b) -> bool:
    """The same skill with the same setting on the same parameters (names, costs and
    learned preconditions aside): an execution of `a` is evidence about `b`."""
    return (a.base, a.settings, a.params, a.bound) == (b.base, b.settings, b.params, b.bound)


@dataclass(frozen=True)
class Case:
    """One execution of an action's own (default) controller, as lessons compare them, in this
    run or an earlier one (lessons.json): its entity arguments, the atoms over its arguments
    before it ran (lifted to its parameters), what the camera saw of each entity, the outcome."""

    entities: tuple[str, ...]
    context: frozenset[Literal]
    features: tuple[tuple[tuple[str, float | str], ...], ...]
    ok: bool
    after: tuple[tuple[tuple[str, float | str], ...], ...] = ()  # each entity's features just after it ran

    def as_json(self) -> dict:
        return {"entities": list(self.entities), "context": sorted(map(literal_text, self.context)),
                "features": [dict(f) for f in self.features], "ok": self.ok,
                **({"after": [dict(f) for f in self.after]} if self.after else {})}

    @staticmethod
    def from_json(d: dict) -> "Case":
        def features(fs):
            return tuple(tuple(sorted((str(k), v if isinstance(v, str) else float(v)) for k, v in f.items())) for f in fs)

        case = Case(tuple(d["entities"]), frozenset(map(parse_literal, d["context"])), features(d["features"]),
                    bool(d["ok"]), features(d.get("after", ())))
        n = len(case.entities)
        if len(case.features) != n or case.after and len(case.after) != n:
            raise ValueError(f"a case of {n} entities has {len(case.features)} feature sets and {len(case.after)} after")
        for i, f in enumerate(case.features + case.after):  # a relation is measured to a later entity of the case
            for key, _ in f:
                j = key[len(BETWEEN):]
                if key.startswith(BETWEEN) and not (j.isdecimal() and i % n < int(j) < n):
                    raise ValueError(f"`{key}` of entity {i % n + 1} of a case of {n} names no later entity")
        return case


def record(kb, seen: list[Seen], snapshot: Snapshot | None) -> None:
    """Add to `kb.cases` every execution of an action of Σ with its own setting (an action of the
    original domain, or a learned one: where a discovery works or fails is evidence about it too),
    with its arguments' features as they were before it (else as the run's first snapshot saw them)."""
    first = {n: perceived(snapshot, n) for n in snapshot.bodies} if snapshot is not None else {}
    for s in seen:
        own = kb.actions.get(s.action.name)
        if own is None or not same_controller(s.action, own):
            continue
        entities = tuple(a for a, p in zip(s.args, own.params) if p.type != LOCATION_TYPE)
        looks = [s.looked.get(e) or first.get(e, {}) for e in entities]
        after = tuple(tuple(sorted(s.after[e].items())) for e in entities) if all(e in s.after for e in entities) else ()
        case = Case(entities, context_of(s.before, own, s.args, kb.model),
                    tuple(tuple(sorted({**f, **between(looks, i)}.items())) for i, f in enumerate(looks)), s.ok, after)
        kb.cases.setdefault(own.name, []).append(case)


def limit(kb, name: str, args: tuple[str, ...]) -> Literal | None:
    """A learned action from an earlier run's knowledge that failed on `args` in this world is not
    planned on them again here: the precondition `not learned_resists_NAME(o)` with the fact about
    these objects (known now, before any lesson is recomputed; `teach` revises it on all the cases,
    into a kind where something perceivable tells).  The precondition, or None if it has one already
    or no entity argument."""
    k = kb[name]
    positions = [i for i, p in enumerate(k.params) if p.type != LOCATION_TYPE]
    if not k.learned or not positions:
        return None
    params = tuple(k.params[i] for i in positions)
    name_ = kb.free_name(f"{PREFIX}resists_{k.name}", params)
    old = kb.predicates.get(name_)
    facts = (old.facts if old is not None else frozenset()) | {tuple(args[i] for i in positions)}
    lit = Literal(name_, tuple(p.name for p in params), positive=False)
    kb.learn_predicate(LearnedPredicate(name_, params, None, frozenset(facts)))
    kb.facts = kb.facts | {Fact(name_, tuple(args[i] for i in positions))}
    if not kb.add_precondition(k.name, lit):
        return None
    kb.lessons += ((k.name, lit),)
    return lit


def teach(kb, seen: list[Seen], resolutions, snapshot: Snapshot | None) -> dict[str, str | None]:
    """Write into `kb` what this run and the runs its knowledge came from teach: for each parent
    of a focused discovery that resolved a failure now or carries a lesson from before, the
    preconditions of the parent and its discoveries, recomputed from all the cases (a lesson
    contradicted by new evidence is revised, not stacked), and the learned predicates they use.
    Returns the discoveries revision made twins of another, each with the name it is kept as, and
    those that turned out no discovery (they did their parent's work where it works), with None."""
    record(kb, seen, snapshot)
    for k in list(kb.actions.values()):  # a fluent's effects are recomputed with its lesson (`fluent_effects`)
        kb.set_effects(k.name, tuple(e for e in k.eff if not e.predicate.startswith(PREFIX)))
    fixed = {n for fixes in resolutions for n in fixes} | {a for a, _ in kb.lessons}
    discoveries: dict[str, list] = {}
    no_discovery: set[str] = set()
    for name in sorted(fixed):
        d = kb.actions.get(name)
        if d is not None and d.learned and d.provenance.mode == "focused" and d.parent in kb.actions:
            discoveries.setdefault(d.parent, []).append(d.name)
    for parent_name, names in sorted(discoveries.items()):
        mine = {parent_name, *names}
        for action, lit in kb.lessons:
            if action in mine:
                kb.remove_precondition(action, lit)
        for k in [k for k in kb.actions.values() if k.learned and k.parent == parent_name]:
            for lit in k.pre:
                if lit.predicate.startswith(PREFIX):  # an earlier lesson's, inherited before they were not
                    kb.remove_precondition(k.name, lit)
        kb.lessons = tuple(x for x in kb.lessons if x[0] not in mine)
        kb.drop_unused_predicates()
        parent = kb[parent_name]
        cases = kb.cases.get(parent_name, [])
        failed, worked = [c for c in cases if not c.ok], [c for c in cases if c.ok]
        where = context(kb, parent, failed, worked) if failed else None
        taught: list[tuple[str, Literal]] = []
        demoted: set[str] = set()
        if where is not None:  # else the parent never failed as itself (a later step did), or nothing tells
            lit, pred = where
            if pred is not None:
                kb.learn_predicate(pred)
            taught = [(parent_name, Literal(lit.predicate, lit.args, not lit.positive))]
            for n in names:
                if _worked_in(kb, n, lit, pred):
                    taught.append((n, lit))
                else:  # it did the parent's work where the parent works: the parent is preferred there
                    kb.demote(n)
                    demoted.add(n)
        no_discovery |= demoted
        kept = [n for n in names if n not in demoted]  # a demoted one says nothing its parent does not
        for action, x in (*taught, *_limits(kb, kept)):
            if kb.add_precondition(action, x):
                kb.lessons += ((action, x),)
    now = {n for fixes in resolutions for n in fixes}
    merged: dict[str, str | None] = dict.fromkeys(sorted(no_discovery))
    for parent_name, names in sorted(discoveries.items()):
        merged.update(_merge_twins(kb, sorted(names, key=lambda n: (n not in now, n))))
    changers = fluent_effects(kb)
    with_lessons = {a for a, _ in kb.lessons}  # a learned action's cases are evidence about its lessons alone
    kb.cases = {a: cs for a, cs in kb.cases.items() if a in with_lessons | changers or not kb[a].learned}
    return merged


def fluent(pred) -> bool:
    """Is the learned predicate a fluent: its grounding compares a state an action changes, a joint's
    position (a drawer pulled out), over one argument each?  Its truth then is not a fact of the first
    snapshot: the actions observed changing it say so in their effects (`fluent_effects`)."""
    if pred.grounding is None:
        return False
    return any(isinstance(g, GCompare) and g.measure == "joint" for g in pred.atoms) and \
        not any(isinstance(g, GCompare) and len(g.args) == 2 and isinstance(g.args[1], Var) for g in pred.atoms)


def fluent_effects(kb) -> set[str]:
    """Give each action of Σ the effects on learned fluents its executions were observed to have: an
    add where every case of it that began with the fluent false ended with it true (and one did), a
    delete the other way round; nothing where the cases disagree or none changed it (strips says no
    more).  The executor checks them as it checks every effect, on what was perceived after the action
    (`holds_on`).  Returns the actions that got one (their cases are kept: the evidence of the effect)."""
    got: set[str] = set()
    for pred in sorted((p for p in kb.predicates.values() if fluent(p)), key=lambda p: p.name):
        for name, cases in sorted(kb.cases.items()):
            k = kb.actions.get(name)
            if k is None:
                continue
            positions = [i for i, p in enumerate(k.params) if p.type != LOCATION_TYPE]
            for binding in _bindings(kb, pred, k, positions):
                changes = {(_value(pred, binding, c.features), _value(pred, binding, c.after)) for c in cases if c.after}
                for before, positive in ((False, True), (True, False)):
                    seen_ = {a for b, a in changes if b == before}
                    if seen_ == {positive}:
                        lit = Literal(pred.name, tuple(k.params[positions[i]].name for i in binding), positive)
                        kb.set_effects(k.name, k.eff + (lit,))
                        k = kb[k.name]
                        got.add(k.name)
    return got


def _bindings(kb, pred, k, positions: list[int]):
    """Each way `pred`'s parameters take entity arguments of `k` (positions among them) by type."""
    for combo in itertools.permutations(range(len(positions)), len(pred.params)):
        if all(kb.model.is_subtype(k.params[positions[i]].type, p.type) for i, p in zip(combo, pred.params)):
            yield combo


def _value(pred, binding: tuple[int, ...], features) -> bool:
    """Does the fluent `pred`, its parameters bound to the case's entities at `binding`, hold on `features`?"""
    seen = {p.name: dict(features[i]) for p, i in zip(pred.params, binding)}
    return holds_on(pred, seen)


def holds_on(pred, seen: dict[str, dict]) -> bool:
    """A fluent's grounding on what was perceived of its arguments (`seen`: parameter -> features);
    False where a feature is missing."""
    bind = {p.name: p.name for p in pred.params}
    return all(_atom_holds(g, bind, seen, {}) for g in pred.atoms)


def fluent_facts(kb, k, args: tuple[str, ...], looks: dict[str, dict]) -> frozenset[Fact]:
    """The facts of the learned fluents in `k`'s effects over `args`, on what was perceived of them
    (`looks`: argument -> features): what the executor judges those effects by."""
    binding = dict(zip((p.name for p in k.params), args))
    out = set()
    for e in k.eff:
        pred = kb.predicates.get(e.predicate)
        if pred is None or not fluent(pred):
            continue
        ground = tuple(binding.get(a, a) for a in e.args)
        if all(g in looks for g in ground) and holds_on(pred, {p.name: looks[g] for p, g in zip(pred.params, ground)}):
            out.add(Fact(e.predicate, ground))
    return frozenset(out)


def _worked_in(kb, name: str, lit: Literal, pred) -> bool:
    """Has the discovery `name` worked where `lit` holds (the context its parent fails in)?  The
    search credits every variant of the incubation that the resolving plan used, also one found
    and run on another object, where the parent works (a push of the cap before the heavy lid's):
    that one is no discovery.  It loses its preference, so where the parent works the parent is
    planned, by any planner: with the default `--emit` the learned domain leaves it out (its effects
    and context are the parent's), with `--emit all` it has the parent's cost.  True without its
    cases (knowledge from before they were kept)."""
    cases = kb.cases.get(name)
    return not cases or any(c.ok and _holds(lit, pred, kb[name], c) for c in cases)


def _holds(lit: Literal, pred, k, case: Case) -> bool:
    """Does `lit`, over `k`'s parameters, hold in `case`: an existing predicate among its atoms, a
    learned one of its entities by name or on what was perceived of them (its grounding)."""
    names = [p.name for p in k.params if p.type != LOCATION_TYPE]
    if pred is None or not set(lit.args) <= set(names):
        return (Literal(lit.predicate, lit.args) in case.context) == lit.positive
    at = [names.index(a) for a in lit.args]
    if tuple(case.entities[i] for i in at) in pred.facts:
        return lit.positive
    if pred.grounding is None:
        return not lit.positive
    seen = {a: dict(case.features[i]) for a, i in zip(lit.args, at)}
    index = dict(zip(lit.args, at))
    bind = dict(zip((p.name for p in pred.params), lit.args))
    return all(_atom_holds(g, bind, seen, index) for g in pred.atoms) == lit.positive


OPS = {">=": lambda v, t: v >= t, "<=": lambda v, t: v <= t, ">": lambda v, t: v > t, "<": lambda v, t: v < t,
       "==": lambda v, t: v == t}


def _atom_holds(g: GCompare | GRel, bind: dict[str, str], seen: dict[str, dict], index: dict[str, int]) -> bool:
    """One comparison or relation of an invented grounding (Feature.atom's forms) on the features
    perceived of the entities `bind` names (`index`: their positions among the case's entities)."""
    features = seen[bind[g.args[0].name]]
    if isinstance(g, GRel):
        key = next(k for k, r in RELATION_OF.items() if r == g.name)
        return features.get(key) == g.args[1].value
    if len(g.args) == 2 and isinstance(g.args[1], Var):  # between two arguments
        key = f"{BETWEEN}{index[bind[g.args[1].name]]}"
    else:
        key = f"joint:{g.args[1].value}" if g.measure == "joint" else g.measure
    value = features.get(key)
    return isinstance(value, float) and OPS[g.op](value, g.value)


def _limits(kb, names: list[str]):
    """(discovery, precondition) for each of `names` that failed somewhere (in a later world, say): it
    is excluded where it failed and kept where it worked, by the same rules as its parent's lesson
    (an existing predicate, an invented one, else the objects by name)."""
    for n in names:
        cases = kb.cases.get(n, [])
        failed, worked = [c for c in cases if not c.ok], [c for c in cases if c.ok]
        where = context(kb, kb[n], failed, worked, limit=True) if failed else None
        if where is None:
            continue
        lit, pred = where
        if pred is not None:
            kb.learn_predicate(pred)
        yield n, Literal(lit.predicate, lit.args, not lit.positive)


def _merge_twins(kb, names: list[str]) -> dict[str, str]:
    """Discoveries that revision made the same action (one controller, one context: an earlier
    run's and this run's find of one setting) are kept once, the first of `names`; returns each
    dropped one's kept twin."""
    kept, merged = [], {}
    for n in names:
        twin = next((k for k in kept if kb[n].same_as(kb[k])), None)
        if twin is not None:
            del kb.actions[n]
            kb.cases.setdefault(twin, []).extend(kb.cases.pop(n, []))  # one action: its evidence is the twin's
            kb.lessons = tuple(x for x in kb.lessons if x[0] != n)
            merged[n] = twin
        else:
            kept.append(n)
    return merged


def context(kb, parent, failed: list[Case], worked: list[Case], limit: bool = False):
    """The literal over `parent`'s parameters that holds where it failed and not where it worked,
    and the learned predicate it needs (None for an existing one); None if nothing can be said.

    Where no one separator holds of every failure (a later world's exception to an earlier
    lesson: a heavy cover as narrow as the light one), the lesson is revised, not lost: the
    separator of the most entities that failed is kept for them, and the others are listed
    by name in the same predicate (a kind and its exceptions), so a new entity of the kind is
    still recognised.  `limit`: the cases are a discovery's, and an invented kind is named for
    what it resists (`learned_wide_resists_push_orientation_120`: `learned_wide` is its parent's)."""
    found = distinguishing([c.context for c in failed], [c.context for c in worked])
    if found:
        return found[0], None
    positions = [i for i, p in enumerate(parent.params) if p.type != LOCATION_TYPE]
    if not positions:
        return None
    sep = separator(parent, positions, failed, worked)
    if sep is not None:
        params, grounding, word = sep
        return _learned(kb, params, grounding, word + (f"_resists_{parent.name}" if limit else ""))
    bad, good = {c.entities for c in failed}, {c.entities for c in worked}
    params = tuple(parent.params[i] for i in positions)
    listed = frozenset(bad - good)  # an entity that worked and failed: nothing about it tells the two apart
    if not listed:
        return None
    word = f"resists_{parent.name}"
    kind = _kind(parent, positions, failed, worked) if len(bad) <= MAX_KIND_ENTITIES else None
    if kind is not None and kind[1] == params:
        part, _, grounding, what = kind
        return _learned(kb, params, grounding, f"{what}_or_{word}", listed - part)
    return _learned(kb, params, None, word, listed)


MAX_KIND_ENTITIES = 8  # a kind for part of the failures is looked for among at most 2**8 subsets


def _kind(parent, positions: list[int], failed: list[Case], worked: list[Case]):
    """(the entities it covers, params, grounding, word) of the separator of the most entities the parent
    failed on (then the first in name order) from every case it worked in; None if none does."""
    bad = sorted({c.entities for c in failed})
    for size in range(len(bad) - 1, 0, -1):
        for part in itertools.combinations(bad, size):
            sep = separator(parent, positions, [c for c in failed if c.entities in part], worked)
            if sep is not None:
                return frozenset(part), *sep
    return None


def _learned(kb, params, grounding, word: str, facts: frozenset = frozenset()):
    """The literal and the learned predicate `word` names (a free name: not one of another meaning)."""
    name = kb.free_name(PREFIX + word, params, grounding)
    return Literal(name, tuple(p.name for p in params)), LearnedPredicate(name, params, grounding, facts)


def separator(parent, positions: list[int], failed: list[Case], worked: list[Case]):
    """The simplest separator of the cases where the parent failed from those where it worked, as
    (params, grounding, word) of a predicate that holds where it failed: one threshold or equality
    on one feature, else a conjunction of two (a condition on one feature excludes some of the
    worked cases, two of them all); among those of one size, what an entity is before its state
    (position, joints: only over more than one entity, or one entity in two states), then
    FEATURES' order, then the widest relative margin.  None if none does, or nothing worked."""
    if not worked:
        return None
    atoms = [a for i, pos in enumerate(positions) for a in _atoms(i, pos, failed, worked)]
    whole = frozenset(range(len(worked)))
    allowed = [(a,) for a in atoms if a[5] == whole and _believed(a, failed, worked)]
    if not allowed:
        allowed = [(a, b) for n, a in enumerate(atoms) for b in atoms[n + 1:]
                   if a[5] | b[5] == whole and _believed(a, failed, worked) and _believed(b, failed, worked)]
    if not allowed:
        return None
    best = min(allowed, key=lambda c: (max(a[0].state for a in c), max(a[0].group for a in c), -min(a[4] for a in c),
                                       [(a[1], a[0].key, a[2]) for a in c]))
    def other(a):  # the parameter a relation between two arguments is measured to, else None
        key = a[0].key
        return parent.params[positions[int(key[len(BETWEEN):])]] if key.startswith(BETWEEN) else None

    used = {parent.params[a[1]] for a in best} | {other(a) for a in best} - {None}
    params = tuple(p for p in parent.params if p in used)
    items = tuple(a[0].atom(Var(parent.params[a[1]].name), a[2], a[3], Var(other(a).name) if other(a) else None)
                  for a in best)
    return params, items[0] if len(items) == 1 else GAnd(items), "_and_".join(a[0].word(a[2], a[3]) for a in best)


def _atoms(i: int, pos: int, failed: list[Case], worked: list[Case]):
    """Each condition on one feature of argument `i` (step position `pos`) that holds in every
    failed case and excludes some worked one: (feature, pos, op, value, margin, excluded worked
    cases).  A threshold lies midway between the failed cases' extreme and the nearest worked
    value beyond it, at least RESOLUTION away (rounded, and kept only if it still separates); a
    word is the one they share."""
    bad = [dict(c.features[i]) for c in failed]
    good = [dict(c.features[i]) for c in worked]
    keys = [k for k in set.intersection(*(set(f) for f in bad + good)) if feature(k) is not None]
    for key in sorted(keys, key=lambda k: (feature(k).group, k)):
        f = feature(key)
        bv, gv = [x[key] for x in bad], [x[key] for x in good]
        if any(isinstance(v, str) for v in bv + gv):
            if len(set(bv)) == 1 and all(isinstance(v, str) for v in bv):
                out = frozenset(n for n, v in enumerate(gv) if v != bv[0])
                if out:
                    yield f, pos, "==", bv[0], 1.0, out
            continue
        for op, edge, beyond in ((">=", min(bv), [g for g in gv if g < min(bv)]),
                                 ("<=", max(bv), [g for g in gv if g > max(bv)])):
            near = max(beyond, default=None) if op == ">=" else min(beyond, default=None)
            if near is None or abs(edge - near) < RESOLUTION:
                continue
            t = round((edge + near) / 2, 4)
            holds = (lambda v, t=t, op=op: v >= t if op == ">=" else v <= t)
            out = frozenset(n for n, g in enumerate(gv) if not holds(g))
            if all(holds(v) for v in bv) and out:
                yield f, pos, op, t, abs(edge - near) / max(abs(edge), abs(near)), out


def _believed(atom, failed: list[Case], worked: list[Case]) -> bool:
    """Is a separator on this feature knowledge about a kind?  What an entity is, always; a state
    (where it stands, how its joints are set) only over more than one entity that failed, or one
    entity seen failing and working in two states."""
    if not atom[0].state:
        return True
    bad = {c.entities for c in failed}
    return len(bad) > 1 or bool(bad & {c.entities for c in worked})


def evidence_json(kb) -> dict:
    """lessons.json: the lessons written into the domain and every case they were drawn from,
    so a later run with this knowledge revises them on all the evidence."""
    return {"format": 1, "lessons": [[a, literal_text(lit)] for a, lit in kb.lessons],
            "cases": {a: [c.as_json() for c in cs] for a, cs in sorted(kb.cases.items())},
            "facts": {p.name: sorted(map(list, p.facts)) for p in kb.predicates.values() if p.facts}}


def read_evidence(path: Path) -> tuple[tuple, dict, dict]:
    """(lessons, cases, object-level facts by predicate) of a lessons.json; ValueError if it is not one."""
    d = json.loads(read_input(path, MAX_EVIDENCE_BYTES).decode("utf-8"))  # a regular file, capped (OSError)
    try:
        lessons = tuple((str(a), parse_literal(str(t))) for a, t in d["lessons"])
        cases = {str(a): [Case.from_json(c) for c in cs] for a, cs in d["cases"].items()}
        facts = {str(p): frozenset(tuple(map(str, args)) for args in fs) for p, fs in d.get("facts", {}).items()}
    except (KeyError, TypeError, ValueError, AttributeError) as e:
        raise ValueError(f"not a lessons file ({type(e).__name__}: {e})") from None
    return lessons, cases, facts


def module_text(kb) -> str | None:
    """learned.cpsd: the invented predicates in the scenario language (a module `use` can load,
    with `--path RUN_DIR`), the object-level lessons as comments; None if nothing was learned."""
    preds = sorted(kb.predicates.values(), key=lambda p: p.name)
    if not preds:
        return None
    lines = ["# learned by cpsdsl: predicates invented from what the robot perceives, and what it learned",
             "# about single objects; domain.learned.pddl requires them, problem.learned.pddl states their facts",
             "domain learned", f"use {kb.model.domain}", ""]
    for p in preds:
        if p.grounding is not None:
            lines.append(p.text())
    for p in preds:
        if p.facts:
            facts = ", ".join(f"{p.name}({', '.join(a)})" for a in sorted(p.facts))
            also = "also, of objects by name" if p.grounding is not None else "object-level"
            lines.append(f"# {also} (nothing perceivable told them from where the action worked, or it never "
                         f"worked; problem.learned.pddl and lessons.json state them): {facts}")
    return "\n".join(lines) + "\n"


def read_module(path: Path, model: Model) -> dict[str, GCompare]:
    """The invented predicates of a learned.cpsd, checked by the scenario language's own checker
    (its `use` looks next to the scenario too)."""
    from ..lang import load

    search = (str(Path(model.source).parent),) if model.source else ()
    learned = load(str(path), search)
    own = {p.name for p in model.predicates}
    return {p.name: p.grounding for p in learned.predicates if p.name not in own}
