"""The PDDL dialects cpsdsl writes: `costs` (what it writes everywhere) and `strips`.

`costs` is PDDL as the compiler and the learner emit it: typed, with negative
preconditions, and in a learned domain `:action-costs` (a variant that worked
costs 1, every other action 10), which is how the learned domain prefers what
was discovered.  `strips` is the same domain and problem for planners and tools
that read STRIPS with types only (pyperplan, PDDLGym):

- no `:action-costs`, `(total-cost)`, `increase` or `:metric`: the preference
  for learned variants is lost, and a planner may choose a parent that failed;
- each predicate `p` a precondition negates gets a complement `not-p`, which
  every effect on `p` keeps opposite and the problem's `:init` states for every
  typed tuple where `p` is false; `(not (p x))` becomes `(not-p x)`, in
  preconditions and goals alike.  Nothing else changes: the two dialects have
  the same plans.

Only conjunctions of literals have a STRIPS form here (all that cpsdsl
emits); anything else is refused with a `DialectError`.
"""

from __future__ import annotations

from dataclasses import replace
from itertools import product
from typing import cast

from . import ir

DIALECTS = ("costs", "strips")

STRIPS_NOTE = ("strips dialect of cpsdsl: without :action-costs, a planner may choose a learned variant's failing "
               "parent over it,", "and (not-p ...) is the complement of (p ...), kept opposite by every effect")


class DialectError(ValueError):
    """A domain or problem with no form in the dialect asked for."""


def _literals(f, where: str, effects: bool = False) -> tuple:
    """The conjuncts of `f`, each a literal (or a cost increase, in effects)."""
    out = []
    for c in ir.conjuncts(f):
        atom = c.body if isinstance(c, ir.Not) else c
        if not isinstance(atom, ir.Atom) and not (effects and isinstance(c, ir.Increase)):
            raise DialectError(f"{where}: `{ir.sexpr(c)}` has no STRIPS form (the strips dialect covers "
                               f"conjunctions of literals)")
        out.append(c)
    return tuple(out)


def _atom(literal: ir.Formula) -> ir.Atom:
    """The atom of a literal `_literals` accepted: itself, or what it negates (an atom there)."""
    return cast(ir.Atom, literal.body if isinstance(literal, ir.Not) else literal)


def complements(d: ir.DomainIR) -> dict[str, str]:
    """Predicate -> the name of its complement, for each predicate a precondition negates."""
    taken = {name for name, _ in d.predicates}
    out = {}
    for p in sorted({_atom(c).predicate for a in d.actions
                     for c in _literals(a.pre, f"action `{a.name}`") if isinstance(c, ir.Not)}):
        name = "not-" + p
        while name in taken:
            name = "not-" + name
        taken.add(name)
        out[p] = name
    return out


def _positive(c, comp: dict[str, str]):
    """A negative literal as its complement's atom; any other literal as it is."""
    if isinstance(c, ir.Not) and (atom := _atom(c)).predicate in comp:
        return ir.Atom(comp[atom.predicate], atom.args)
    return c


def strips_domain(d: ir.DomainIR) -> ir.DomainIR:
    """`d` in the strips dialect (see the module's docstring)."""
    comp = complements(d)
    actions = []
    for a in d.actions:
        where = f"action `{a.name}`"
        pre = [_positive(c, comp) for c in _literals(a.pre, where)]
        eff = []
        for c in _literals(a.eff, where, effects=True):
            if isinstance(c, ir.Increase):
                continue
            eff.append(c)
            atom = _atom(c)
            if atom.predicate in comp:
                twin = ir.Atom(comp[atom.predicate], atom.args)
                eff.append(twin if isinstance(c, ir.Not) else ir.Not(twin))
        actions.append(replace(a, pre=ir.conjoin(pre), eff=ir.conjoin(eff)))
    params = dict(d.predicates)
    out = replace(d, functions=(), actions=tuple(actions), comment=d.comment + STRIPS_NOTE,
                  predicates=d.predicates + tuple((c, params[p]) for p, c in comp.items()))
    return replace(out, requirements=ir.requirements(out))


def strips_problem(p: ir.ProblemIR, d: ir.DomainIR) -> ir.ProblemIR:
    """`p` (a problem of the costs-dialect domain `d`) in the strips dialect."""
    comp = complements(d)
    goal = []
    for c in _literals(p.goal, "the goal"):
        if isinstance(c, ir.Not) and _atom(c).predicate not in comp:
            raise DialectError(f"the goal `{ir.sexpr(c)}` has no STRIPS form: no precondition of the domain "
                               f"negates `{_atom(c).predicate}`, so it has no complement")
        goal.append(_positive(c, comp))
    parent = dict(d.types)
    objects = tuple(p.objects) + tuple(d.constants)

    def is_a(t: str, wanted: str) -> bool:
        seen = set()
        while t not in seen:
            if t == wanted:
                return True
            seen.add(t)
            t = parent.get(t, "object")
        return wanted == "object"

    atoms = {f for f in p.init if isinstance(f, ir.Atom)}
    init = set(atoms)
    params = dict(d.predicates)
    for pred, name in comp.items():
        typed = [[o for o, t in objects if is_a(t, pt)] for _, pt in params[pred]]
        for args in product(*typed):
            if ir.Atom(pred, args) not in atoms:
                init.add(ir.Atom(name, args))
    return replace(p, init=tuple(init), goal=ir.conjoin(goal) or ir.And(()), metric=None,
                   comment=p.comment + STRIPS_NOTE)


def in_dialect(x: ir.DomainIR | ir.ProblemIR, dialect: str, domain: ir.DomainIR | None = None):
    """`x` in `dialect`; a problem in the strips dialect needs its (costs-dialect) `domain`."""
    if dialect == "costs":
        return x
    if isinstance(x, ir.DomainIR):
        return strips_domain(x)
    if domain is None:
        raise DialectError("a problem in the strips dialect needs its domain (the complements of its predicates)")
    return strips_problem(x, domain)
