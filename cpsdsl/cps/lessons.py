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
2. a predicate *invented* from what the camera sees of the arguments (their
   bounding boxes, `size_x/y/z`): the single threshold with the widest margin
   between the entities the parent failed on and those it worked on, e.g.
   `predicate learned_wide(o: item) := size_x(o) >= 0.11`;
3. where nothing perceivable separates them (or the parent never worked), an
   object-level fact, `learned_resists_push(cover)`: knowledge about that object,
   not about a kind.

Every strategy learns this way, after its search (the agent hands over its
evidence when the run's outputs are written), so the paper strategy's episodes,
variants and acceptance stay the paper's.  `--knowledge-form costs` writes the
paper's cost-only domain instead.  The cases are kept (lessons.json), so a run
from this knowledge recomputes the lessons on all of them: a lesson a later
world contradicts is revised, not stacked (`cpsdsl campaign`).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, replace
from pathlib import Path

from ..ground import Observer, Snapshot
from ..io import read_input
from ..model import LOCATION_TYPE, Fact, GCompare, Literal, Model, Param, Predicate, Var
from ..provenance import PREDICATE_PREFIX as PREFIX
from .executor import literal_text, parse_literal
from .incubate import context_of, distinguishing

# the perceivable features an invented predicate may compare: measure, and the word for above / below
MAX_EVIDENCE_BYTES = 64 * 2**20  # lessons.json: every execution a run saw (about 1 KB each)
FEATURES = (("size_x", "wide", "narrow"), ("size_y", "deep", "shallow"), ("size_z", "thick", "thin"))


@dataclass(frozen=True)
class Seen:
    """One execution of an action of Σ: the controller that ran (its KAction), on which
    step arguments, from which atoms, and whether it did what its PDDL says without
    undoing an atom over its arguments (a push that throws the cover out of reach)."""

    action: object  # a cps.kb.KAction (a babbled variant is one too, with its own setting)
    args: tuple[str, ...]
    before: frozenset[Fact]
    ok: bool


@dataclass(frozen=True)
class LearnedPredicate:
    """A predicate the learner added to the domain: invented (a grounding the later run
    evaluates on its world's snapshot) or object-level (`grounding` None, its `facts`)."""

    name: str
    params: tuple[Param, ...]
    grounding: GCompare | None = None
    facts: frozenset[tuple[str, ...]] = frozenset()

    def text(self) -> str:
        """The declaration in the scenario language (learned.cpsd)."""
        params = ", ".join(f"{p.name}: {p.type}" for p in self.params)
        g = self.grounding
        return f"predicate {self.name}({params}) := {g.measure}({', '.join(a.name for a in g.args)}) {g.op} {g.value:g}"

    def holds(self, snapshot: Snapshot | None, world: Model) -> frozenset[Fact]:
        """Its ground facts in `world`: the object-level ones of its objects, or the grounding
        evaluated on `snapshot` by the grounding code every predicate is evaluated with."""
        if self.grounding is None:
            objects = world.objects()
            return frozenset(Fact(self.name, args) for args in self.facts if all(a in objects for a in args))
        if snapshot is None:
            return frozenset()
        only = replace(world, predicates=(Predicate(self.name, self.params, self.grounding),))
        return Observer(only).observe(snapshot)


def features(snapshot: Snapshot) -> dict[str, dict[str, float]]:
    """Entity -> what the camera sees of it: each measure of FEATURES."""
    return {name: {m: round(b.hi[i] - b.lo[i], 6) for i, (m, _, _) in enumerate(FEATURES)}
            for name, b in snapshot.bodies.items()}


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
    features: tuple[tuple[tuple[str, float], ...], ...]
    ok: bool

    def as_json(self) -> dict:
        return {"entities": list(self.entities), "context": sorted(map(literal_text, self.context)),
                "features": [dict(f) for f in self.features], "ok": self.ok}

    @staticmethod
    def from_json(d: dict) -> "Case":
        return Case(tuple(d["entities"]), frozenset(map(parse_literal, d["context"])),
                    tuple(tuple(sorted((str(k), float(v)) for k, v in f.items())) for f in d["features"]), bool(d["ok"]))


def record(kb, seen: list[Seen], snapshot: Snapshot | None) -> None:
    """Add to `kb.cases` every execution of an action of the original domain with its own setting."""
    seen_features = features(snapshot) if snapshot is not None else {}
    for s in seen:
        parent = kb.actions.get(s.action.base)
        if parent is None or not same_controller(s.action, parent):
            continue
        entities = tuple(a for a, p in zip(s.args, parent.params) if p.type != LOCATION_TYPE)
        case = Case(entities, context_of(s.before, parent, s.args, kb.model),
                    tuple(tuple(sorted(seen_features.get(e, {}).items())) for e in entities), s.ok)
        kb.cases.setdefault(parent.name, []).append(case)


def teach(kb, seen: list[Seen], resolutions, snapshot: Snapshot | None) -> None:
    """Write into `kb` what this run and the runs its knowledge came from teach: for each parent
    of a focused discovery that resolved a failure now or carries a lesson from before, the
    preconditions of the parent and its discoveries, recomputed from all the cases (a lesson
    contradicted by new evidence is revised, not stacked), and the learned predicates they use."""
    record(kb, seen, snapshot)
    fixed = {n for fixes in resolutions for n in fixes} | {a for a, _ in kb.lessons}
    discoveries: dict[str, list] = {}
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
        if where is None:
            continue  # the parent never failed as itself (a later step did), or nothing tells: costs alone
        lit, pred = where
        if pred is not None:
            kb.learn_predicate(pred)
        against = Literal(lit.predicate, lit.args, not lit.positive)
        for action, x in ((parent_name, against), *((n, lit) for n in names)):
            if kb.add_precondition(action, x):
                kb.lessons += ((action, x),)
    now = {n for fixes in resolutions for n in fixes}
    for parent_name, names in sorted(discoveries.items()):
        _merge_twins(kb, sorted(names, key=lambda n: (n not in now, n)))


def _merge_twins(kb, names: list[str]) -> None:
    """Discoveries that revision made the same action (one controller, one context: an earlier
    run's and this run's find of one setting) are kept once, the first of `names`."""
    kept = []
    for n in names:
        if any(kb[n].same_as(kb[k]) for k in kept):
            del kb.actions[n]
            kb.lessons = tuple(x for x in kb.lessons if x[0] != n)
        else:
            kept.append(n)


def context(kb, parent, failed: list[Case], worked: list[Case]):
    """The literal over `parent`'s parameters that holds where it failed and not where it worked,
    and the learned predicate it needs (None for an existing one); None if nothing can be said."""
    found = distinguishing([c.context for c in failed], [c.context for c in worked])
    if found:
        return found[0], None
    positions = [i for i, p in enumerate(parent.params) if p.type != LOCATION_TYPE]
    if not positions:
        return None
    invented = invent(kb, parent, positions, failed, worked)
    if invented is not None:
        return invented
    bad, good = {c.entities for c in failed}, {c.entities for c in worked}
    if bad & good:
        return None  # the same entities worked and failed: nothing about them tells the two apart
    params = tuple(parent.params[i] for i in positions)
    name = kb.free_name(f"{PREFIX}resists_{parent.name}", params)
    return Literal(name, tuple(p.name for p in params)), LearnedPredicate(name, params, facts=frozenset(bad))


def invent(kb, parent, positions: list[int], failed: list[Case], worked: list[Case]):
    """The single-feature threshold with the widest relative margin that puts every entity the
    parent failed on on one side and every one it worked on on the other (one argument at a
    time, in FEATURES order on a tie); None if none does, or nothing worked to compare with."""
    best = None
    for i, pos in enumerate(positions):
        for measure, above, below in FEATURES:
            bv = [dict(c.features[i]).get(measure) for c in failed]
            gv = [dict(c.features[i]).get(measure) for c in worked]
            if not gv or None in bv + gv:
                continue
            for lo, hi, op, word in ((max(gv), min(bv), ">=", above), (max(bv), min(gv), "<=", below)):
                if hi > lo:
                    margin = (hi - lo) / hi
                    if best is None or margin > best[0]:
                        best = (margin, pos, measure, op, round((lo + hi) / 2, 4), word)
    if best is None:
        return None
    _, pos, measure, op, threshold, word = best
    p = parent.params[pos]
    grounding = GCompare(measure, (Var(p.name),), op, threshold)
    name = kb.free_name(f"{PREFIX}{word}", (p,), grounding)
    return Literal(name, (p.name,)), LearnedPredicate(name, (p,), grounding)


def evidence_json(kb) -> dict:
    """lessons.json: the lessons written into the domain and every case they were drawn from,
    so a later run with this knowledge revises them on all the evidence."""
    return {"format": 1, "lessons": [[a, literal_text(lit)] for a, lit in kb.lessons],
            "cases": {a: [c.as_json() for c in cs] for a, cs in sorted(kb.cases.items())},
            "facts": {p.name: sorted(map(list, p.facts)) for p in kb.predicates.values() if p.grounding is None}}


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
        if p.grounding is None:
            facts = ", ".join(f"{p.name}({', '.join(a)})" for a in sorted(p.facts))
            lines.append(f"# object-level (nothing perceivable told them from where the action worked, or it never "
                         f"worked): {facts}")
    return "\n".join(lines) + "\n"


def read_module(path: Path, model: Model) -> dict[str, GCompare]:
    """The invented predicates of a learned.cpsd, checked by the scenario language's own checker
    (its `use` looks next to the scenario too)."""
    from ..lang import load

    search = (str(Path(model.source).parent),) if model.source else ()
    learned = load(str(path), search)
    own = {p.name for p in model.predicates}
    return {p.name: p.grounding for p in learned.predicates if p.name not in own}
