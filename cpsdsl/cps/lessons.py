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
   `predicate learned_wide(o: item) := size_x(o) >= 0.105`;
3. where nothing perceivable separates them (or the parent never worked), an
   object-level fact, `learned_resists_push(cover)`: knowledge about that object,
   not about a kind.

Every strategy learns this way, after its search (the agent hands over its
evidence when the run's outputs are written), so the paper strategy's episodes,
variants and acceptance stay the paper's.  `--knowledge-form costs` writes the
paper's cost-only domain instead.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

from ..ground import Observer, Snapshot
from ..model import LOCATION_TYPE, Fact, GCompare, Literal, Model, Param, Predicate, Var
from ..provenance import PREDICATE_PREFIX as PREFIX
from .executor import literal_text
from .incubate import context_of, distinguishing

# the perceivable features an invented predicate may compare: measure, and the word for above / below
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


def teach(kb, seen: list[Seen], resolutions, snapshot: Snapshot | None) -> list[str]:
    """Write into `kb` what each resolution (the learned actions that resolved a failure)
    teaches: preconditions of each focused discovery and of its parent, and the learned
    predicates they use.  Returns the lessons, one line each."""
    seen_features = features(snapshot) if snapshot is not None else {}
    out = []
    for fixes in resolutions:
        for name in fixes:
            d = kb[name]
            if d.provenance.mode != "focused" or d.parent not in kb.actions:
                continue
            parent = kb[d.parent]
            runs = [s for s in seen if same_controller(s.action, parent)]
            failed, worked = [s for s in runs if not s.ok], [s for s in runs if s.ok]
            where = context(kb, parent, failed, worked, seen_features) if failed else None
            if where is None:
                continue  # the parent never failed here as itself (a later step did): costs alone
            lit, pred = where
            if pred is not None:
                kb.learn_predicate(pred)
            against = Literal(lit.predicate, lit.args, not lit.positive)
            for k, x in ((parent, against), (d, lit)):
                if kb.add_precondition(k.name, x):
                    out.append(f"{k.name}: {literal_text(x)}")
    return out


def context(kb, parent, failed: list[Seen], worked: list[Seen], seen_features):
    """The literal over `parent`'s parameters that holds where it failed and not where it worked,
    and the learned predicate it needs (None for an existing one); None if nothing can be said."""
    where = [context_of(s.before, parent, s.args, kb.model) for s in failed]
    elsewhere = [context_of(s.before, parent, s.args, kb.model) for s in worked]
    found = distinguishing(where, elsewhere)
    if found:
        return found[0], None
    entities = [i for i, p in enumerate(parent.params) if p.type != LOCATION_TYPE]
    bad = {tuple(s.args[i] for i in entities) for s in failed}
    good = {tuple(s.args[i] for i in entities) for s in worked}
    if not entities or bad & good:
        return None  # the same entities worked and failed: nothing about them tells the two apart
    invented = invent(kb, parent, entities, bad, good, seen_features)
    if invented is not None:
        return invented
    params = tuple(parent.params[i] for i in entities)
    name = kb.free_name(f"{PREFIX}resists_{parent.name}", params)
    old = kb.predicates.get(name)
    pred = LearnedPredicate(name, params, facts=frozenset(bad) | (old.facts if old else frozenset()))
    return Literal(name, tuple(p.name for p in params)), pred


def invent(kb, parent, entities: list[int], bad: set, good: set, seen_features):
    """The single-feature threshold with the widest relative margin that puts every entity the
    parent failed on on one side and every one it worked on on the other (one argument at a
    time, in FEATURES order on a tie); None if none does, or nothing worked to compare with."""
    best = None
    for i, pos in enumerate(entities):
        b = {t[i] for t in bad}
        g = {t[i] for t in good}
        if not g or not all(x in seen_features for x in b | g):
            continue
        for measure, above, below in FEATURES:
            bv = [seen_features[x][measure] for x in b]
            gv = [seen_features[x][measure] for x in g]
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
            lines.append(f"# object-level, nothing perceivable told these apart: {facts}")
    return "\n".join(lines) + "\n"


def read_module(path: Path, model: Model) -> dict[str, GCompare]:
    """The invented predicates of a learned.cpsd, checked by the scenario language's own checker
    (its `use` looks next to the scenario too)."""
    from ..lang import load

    search = (str(Path(model.source).parent),) if model.source else ()
    learned = load(str(path), search)
    own = {p.name for p in model.predicates}
    return {p.name: p.grounding for p in learned.predicates if p.name not in own}
