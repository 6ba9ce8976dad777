"""PDDL as plain immutable data, and its canonical order.

Three producers share this one representation: the compiler (`pddl.compile`, Model -> PDDL),
the learner (a grown knowledge base -> learned domain) and the reader (PDDL
text written by anyone -> IR, for `diff` and `fmt-pddl`).  One printer
(`pddl.render.render_*`, jinja2 templates) writes it, after `canonical_*` has
put every unordered collection in a stable order, so equal domains print as
equal bytes and files diff cleanly.  `children` / `walk` / `map_children` are
the one generic traversal of formulas: code that only visits, collects or
rebuilds nodes goes through them, not through its own `isinstance` chain.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass, replace
from typing import Union


@dataclass(frozen=True)
class Atom:
    predicate: str
    args: tuple[str, ...] = ()  # "?x" variables or constant names


@dataclass(frozen=True)
class Eq:
    left: str
    right: str


@dataclass(frozen=True)
class Not:
    body: "Formula"


@dataclass(frozen=True)
class And:
    items: tuple["Formula", ...]


@dataclass(frozen=True)
class Or:
    items: tuple["Formula", ...]


@dataclass(frozen=True)
class Imply:
    left: "Formula"
    right: "Formula"


@dataclass(frozen=True)
class Exists:
    params: tuple[tuple[str, str], ...]  # (?var, type)
    body: "Formula"


@dataclass(frozen=True)
class Forall:
    params: tuple[tuple[str, str], ...]
    body: "Formula"


@dataclass(frozen=True)
class When:
    cond: "Formula"
    effect: "Formula"


@dataclass(frozen=True)
class Increase:
    """`(increase (f args) amount)`; amount is a number or a function term."""

    fluent: Atom
    amount: Union[float, Atom]


Formula = Union[Atom, Eq, Not, And, Or, Imply, Exists, Forall, When, Increase]


@dataclass(frozen=True)
class ActionIR:
    name: str
    params: tuple[tuple[str, str], ...]  # (?var, type), order is meaningful
    pre: Formula | None
    eff: Formula | None
    comment: tuple[str, ...] = ()  # provenance lines, printed as `;` comments


@dataclass(frozen=True)
class DomainIR:
    name: str
    requirements: tuple[str, ...]
    types: tuple[tuple[str, str], ...]  # (type, parent)
    constants: tuple[tuple[str, str], ...]  # (name, type)
    predicates: tuple[tuple[str, tuple[tuple[str, str], ...]], ...]
    functions: tuple[tuple[str, tuple[tuple[str, str], ...]], ...]
    actions: tuple[ActionIR, ...]
    comment: tuple[str, ...] = ()


@dataclass(frozen=True)
class ProblemIR:
    name: str
    domain: str
    objects: tuple[tuple[str, str], ...]
    init: tuple[Formula, ...]  # atoms, and `InitNum` numeric values
    goal: Formula
    metric: str | None = None  # e.g. "minimize (total-cost)"
    comment: tuple[str, ...] = ()


@dataclass(frozen=True)
class InitNum:
    """A numeric initial value, `(= (total-cost) 0)`."""

    fluent: Atom
    value: float


# --------------------------------------------------------------------------
# Traversal: the sub-formulas of each node, by field

# Node type -> the fields holding its sub-formulas (a tuple field holds several).
# Terms are not sub-formulas: the arguments of an atom, the fluent and amount of
# an `Increase` and the fluent of an `InitNum` are inside leaves of the walk.
_SUBFORMULAS: dict[type, tuple[str, ...]] = {
    Atom: (),
    Eq: (),
    Increase: (),
    InitNum: (),
    Not: ("body",),
    And: ("items",),
    Or: ("items",),
    Imply: ("left", "right"),
    Exists: ("body",),
    Forall: ("body",),
    When: ("cond", "effect"),
}


def _subformula_fields(f) -> tuple[str, ...]:
    try:
        return _SUBFORMULAS[type(f)]
    except KeyError:
        raise TypeError(f) from None


def children(f) -> tuple:
    """The direct sub-formulas of `f`, in field order; () for a leaf or None."""
    if f is None:
        return ()
    out: list = []
    for name in _subformula_fields(f):
        value = getattr(f, name)
        if isinstance(value, tuple):
            out.extend(value)
        else:
            out.append(value)
    return tuple(out)


def walk(f):
    """Every sub-formula of `f`, itself first (depth first, in field order)."""
    if f is None:
        return
    yield f
    for c in children(f):
        yield from walk(c)


def map_children(f, fn):
    """`f` with each direct sub-formula `c` replaced by `fn(c)`; a leaf (or None) as it is."""
    if f is None:
        return None
    fields = _subformula_fields(f)
    if not fields:
        return f
    new = {}
    for name in fields:
        value = getattr(f, name)
        new[name] = tuple(fn(c) for c in value) if isinstance(value, tuple) else fn(value)
    return replace(f, **new)


def atoms(f):
    """The atoms of `f`, and the fluents of its `increase` effects, in walk order."""
    for node in walk(f):
        if isinstance(node, Atom):
            yield node
        elif isinstance(node, Increase):
            yield node.fluent


# --------------------------------------------------------------------------
# S-expressions: one text form per formula, used for printing and ordering


def number(v: float) -> str:
    """Numbers print without a trailing `.0` when integral, so `1` stays `1`."""
    return str(int(v)) if float(v).is_integer() else repr(float(v))


def sexpr(f) -> str:
    """The single-line PDDL text of a formula."""
    if isinstance(f, Atom):
        return "(" + " ".join((f.predicate,) + f.args) + ")"
    if isinstance(f, InitNum):
        return f"(= {sexpr(f.fluent)} {number(f.value)})"
    if isinstance(f, Eq):
        return f"(= {f.left} {f.right})"
    if isinstance(f, Not):
        return f"(not {sexpr(f.body)})"
    if isinstance(f, And):
        return "(and " + " ".join(sexpr(i) for i in f.items) + ")" if f.items else "(and)"
    if isinstance(f, Or):
        return "(or " + " ".join(sexpr(i) for i in f.items) + ")"
    if isinstance(f, Imply):
        return f"(imply {sexpr(f.left)} {sexpr(f.right)})"
    if isinstance(f, (Exists, Forall)):
        word = "exists" if isinstance(f, Exists) else "forall"
        return f"({word} ({typed(f.params)}) {sexpr(f.body)})"
    if isinstance(f, When):
        return f"(when {sexpr(f.cond)} {sexpr(f.effect)})"
    if isinstance(f, Increase):
        amount = sexpr(f.amount) if isinstance(f.amount, Atom) else number(f.amount)
        return f"(increase {sexpr(f.fluent)} {amount})"
    raise TypeError(f)


def typed(pairs, typing: bool = True) -> str:
    """`?a - t ?b - u` typed list, keeping the given order; bare names in an
    untyped domain (strict parsers refuse `- object` without `:typing`)."""
    return " ".join(f"{n} - {t}" if typing else n for n, t in pairs)


def conjuncts(f: Formula | None) -> tuple[Formula, ...]:
    """A formula as a flat tuple of conjuncts (nested `and`s flattened)."""
    if f is None:
        return ()
    if isinstance(f, And):
        out: list = []
        for i in f.items:
            out.extend(conjuncts(i))
        return tuple(out)
    return (f,)


def conjoin(items) -> Formula | None:
    items = tuple(items)
    if not items:
        return None
    return items[0] if len(items) == 1 else And(items)


# --------------------------------------------------------------------------
# Canonical order


def _literal_key(f) -> tuple:
    """Positive literals before negative ones, then by text; cost terms last."""
    if isinstance(f, Increase):
        return (2, sexpr(f))
    if isinstance(f, Not):
        return (1, sexpr(f.body))
    return (0, sexpr(f))


def canonical_formula(f):
    """Sort the commutative parts (and/or operands) of a formula, recursively."""
    if isinstance(f, (And, Or)):
        flat = conjuncts(f) if isinstance(f, And) else f.items
        items = sorted({canonical_formula(i) for i in flat}, key=_literal_key)
        if isinstance(f, And):
            return conjoin(items)
        return Or(tuple(items))
    return map_children(f, canonical_formula)


def parents_first(types) -> tuple[tuple[str, str], ...]:
    """(type, parent) pairs with each type after its parent, ties alphabetical (Kahn's order
    on a heap): tarski and other one-pass readers refuse a parent named before it is
    declared.  Pairs in a cycle, which no order can satisfy, come last, sorted."""
    pairs = sorted(set(types))
    declared = {t for t, _ in pairs}
    children: dict[str, list[tuple[str, str]]] = {}
    ready = []
    for t, parent in pairs:
        if parent in declared and parent != t:
            children.setdefault(parent, []).append((t, parent))
        else:
            ready.append((t, parent))
    heapq.heapify(ready)
    out, placed = [], set()
    while ready:
        pair = heapq.heappop(ready)
        out.append(pair)
        if pair[0] not in placed:
            placed.add(pair[0])
            for child in children.get(pair[0], ()):
                heapq.heappush(ready, child)
    seen = set(out)
    return tuple(out) + tuple(p for p in pairs if p not in seen)


def canonical_domain(d: DomainIR) -> DomainIR:
    return replace(
        d,
        requirements=tuple(sorted(set(d.requirements))),
        types=parents_first(d.types),
        constants=tuple(sorted(set(d.constants))),
        predicates=tuple(sorted(set(d.predicates))),
        functions=tuple(sorted(set(d.functions))),
        actions=tuple(
            sorted(
                (replace(a, pre=canonical_formula(a.pre), eff=canonical_formula(a.eff)) for a in d.actions),
                key=lambda a: a.name,
            )
        ),
    )


def canonical_problem(p: ProblemIR) -> ProblemIR:
    return replace(
        p,
        objects=tuple(sorted(set(p.objects))),
        init=tuple(sorted(set(p.init), key=sexpr)),
        goal=canonical_formula(p.goal) or And(()),  # an empty goal prints as `(and)`
    )


# --------------------------------------------------------------------------
# Requirements computed from what is used


def requirements(d: DomainIR) -> tuple[str, ...]:
    """The smallest requirement list that covers the constructs a domain uses."""
    req = {":strips"}
    if d.types:
        req.add(":typing")
    for a in d.actions:
        for node in walk(a.pre):
            if isinstance(node, Not):
                req.add(":negative-preconditions")
            elif isinstance(node, (Or, Imply)):
                req.add(":disjunctive-preconditions")
            elif isinstance(node, Eq):
                req.add(":equality")
            elif isinstance(node, Exists):
                req.add(":existential-preconditions")
            elif isinstance(node, Forall):
                req.add(":universal-preconditions")
        for node in walk(a.eff):
            if isinstance(node, When):
                req.add(":conditional-effects")
            elif isinstance(node, Forall):
                req.add(":conditional-effects")
            elif isinstance(node, Increase):
                req.add(":action-costs")
    return tuple(sorted(req))
