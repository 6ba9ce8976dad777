"""Checks a domain or problem built as IR before cpsdsl writes it.

The learned domain is assembled by code, not parsed from text, so nothing on
its way to the file notices a literal naming an object that is neither a
parameter nor a constant, a parameter of the wrong type, or a missing
requirement: the planner refuses the file much later, or reads it with
another meaning.  `check_domain` / `check_problem` turn such a slip into an
`InvalidPDDL` error, an internal error whose message names the action and the
literal.  The reader (`pddl.read`) checks text as it parses it; these checks
work on the IR whoever produced it, and add typing and requirements.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

from . import ir

ROOT = "object"

# Requirements that stand for several others.
_PARTS = {
    ":adl": (":strips", ":typing", ":negative-preconditions", ":disjunctive-preconditions", ":equality", ":quantified-preconditions", ":conditional-effects"),
    ":quantified-preconditions": (":existential-preconditions", ":universal-preconditions"),
    ":fluents": (":numeric-fluents", ":object-fluents"),
}
_IN_CONDITION = (ir.Atom, ir.Eq, ir.Not, ir.And, ir.Or, ir.Imply, ir.Exists, ir.Forall)
_IN_EFFECT = (ir.Atom, ir.Not, ir.And, ir.Forall, ir.When, ir.Increase)


class InvalidPDDL(Exception):
    """A domain or problem that must not be written; `problems` holds every violation, one per line of str()."""

    def __init__(self, problems: list[str]):
        super().__init__("\n".join(problems))
        self.problems = list(problems)


@dataclass(frozen=True)
class _Names:
    """What a domain declares, as lookup tables."""

    parent: dict[str, str]
    constants: dict[str, str]
    predicates: dict[str, tuple[tuple[str, str], ...]]
    functions: dict[str, tuple[tuple[str, str], ...]]

    @staticmethod
    def of(d: ir.DomainIR) -> "_Names":
        return _Names(dict(d.types), dict(d.constants), dict(d.predicates), dict(d.functions))

    def is_type(self, t: str) -> bool:
        return t == ROOT or t in self.parent

    def subtype(self, t: str | None, want: str) -> bool:
        """`t` is `want` or below it; a cycle in the hierarchy ends the climb."""
        seen = set()
        while t is not None and t not in seen:
            if t == want:
                return True
            seen.add(t)
            t = self.parent.get(t)
        return False


# --------------------------------------------------------------------------
# Domains


def domain_problems(d: ir.DomainIR, *, exact_requirements: bool = True) -> list[str]:
    """Every violation in `d`, one message each; [] if it is valid.

    cpsdsl declares exactly the requirements a domain uses (`ir.requirements`),
    so by default a declared but unused one is reported too; domains people
    wrote may declare more, and are checked with `exact_requirements=False`.
    """
    names = _Names.of(d)
    out = _declaration_problems(d, names) + _requirement_problems(d, exact_requirements)
    out += [f"action {a}: defined {n} times" for a, n in Counter(a.name for a in d.actions).items() if n > 1]
    for a in d.actions:
        scope = {**names.constants, **dict(a.params)}
        found = _variable_problems(a.params, names, "parameter")
        found += _formula(a.pre, scope, names, _unbound_in_action, effect=False)
        found += _formula(a.eff, scope, names, _unbound_in_action, effect=True)
        out += [f"action {a.name}: {p}" for p in found]
    return out


def check_domain(d: ir.DomainIR, *, exact_requirements: bool = True) -> None:
    """Call before writing `d`: a violation is cpsdsl's own bug, never a file to hand a planner."""
    problems = domain_problems(d, exact_requirements=exact_requirements)
    if problems:
        raise InvalidPDDL(problems)


def _declaration_problems(d: ir.DomainIR, names: _Names) -> list[str]:
    """Types, constants, predicates and functions: declared once, over declared types, no type cycle."""
    out = _twice("type", set(d.types))
    out += [f"type `{t}`: parent `{p}` is not a declared type" for t, p in d.types if not names.is_type(p)]
    out += [f"type `{t}` is its own ancestor" for t, p in names.parent.items() if names.subtype(p, t)]
    out += _twice("constant", set(d.constants))
    out += [f"constant `{c}`: type `{t}` is not declared" for c, t in d.constants if not names.is_type(t)]
    for kind, table in (("predicate", d.predicates), ("function", d.functions)):
        out += _twice(kind, set(table))
        for name, params in table:
            out += [f"{kind} `{name}`: {p}" for p in _variable_problems(params, names, "parameter")]
    return out


def _twice(kind: str, pairs) -> list[str]:
    """Names that `pairs` (name, anything) declare with two different meanings."""
    return [f"{kind} `{n}` is declared {k} times, differently" for n, k in sorted(Counter(n for n, _ in pairs).items()) if k > 1]


def _variable_problems(params, names: _Names, what: str) -> list[str]:
    """A parameter list or quantifier: `?variables` of declared types, each once."""
    out = [f"{what} `{v}` is not a variable; write `?{v}`" for v, _ in params if not v.startswith("?")]
    out += [f"{what} `{v}`: type `{t}` is not declared" for v, t in params if not names.is_type(t)]
    out += [f"{what} `{v}` appears {n} times" for v, n in Counter(v for v, _ in params).items() if n > 1]
    return out


def _expand(requirements) -> set[str]:
    """The requirements with every composite one's parts added (`:adl` covers `:equality`)."""
    out, todo = set(), list(requirements)
    while todo:
        r = todo.pop()
        out.add(r)
        todo.extend(_PARTS.get(r, ()))
    return out


def _requirement_problems(d: ir.DomainIR, exact: bool) -> list[str]:
    needed = ir.requirements(d)
    out = [f"requirement `{r}` is used but not declared" for r in needed if r not in _expand(d.requirements)]
    if exact:
        out += [f"requirement `{r}` is declared but not among those the domain uses ({' '.join(needed)})" for r in sorted(set(d.requirements) - set(needed))]
    return out


def _unbound_in_action(term: str, scope) -> str:
    if term.startswith("?"):
        return f"`{term}` is neither a parameter of the action nor bound by an enclosing quantifier"
    hint = f"; did you mean `?{term}`?" if "?" + term in scope else ""
    return f"`{term}` is neither a parameter of the action nor a declared constant{hint}"


# --------------------------------------------------------------------------
# Formulas, shared by actions and problems


def _formula(f, scope: dict[str, str], names: _Names, unbound, effect: bool) -> list[str]:
    """Problems of `f`, a condition or an effect; `scope` maps the terms it may use to their types."""
    if f is None:
        return []
    if not isinstance(f, _IN_EFFECT if effect else _IN_CONDITION):
        return [f"{ir.sexpr(f)}: not allowed in {'an effect' if effect else 'a condition'}"]
    if isinstance(f, ir.Atom):
        return _atom(f, names.predicates, "predicate", scope, names, unbound)
    if isinstance(f, ir.Eq):
        return [f"{ir.sexpr(f)}: {unbound(t, scope)}" for t in (f.left, f.right) if t not in scope]
    if isinstance(f, ir.Increase):
        out = _atom(f.fluent, names.functions, "function", scope, names, unbound)
        return out + (_atom(f.amount, names.functions, "function", scope, names, unbound) if isinstance(f.amount, ir.Atom) else [])
    if isinstance(f, ir.Not) and effect and not isinstance(f.body, ir.Atom):
        return [f"{ir.sexpr(f)}: an effect can only negate an atom"]
    if isinstance(f, ir.When):
        return _formula(f.cond, scope, names, unbound, effect=False) + _formula(f.effect, scope, names, unbound, effect)
    if isinstance(f, (ir.Exists, ir.Forall)):
        out = [f"{ir.sexpr(f)}: {p}" for p in _variable_problems(f.params, names, "quantified variable")]
        return out + _formula(f.body, {**scope, **dict(f.params)}, names, unbound, effect)
    # not, and, or, imply: the problems of their parts, in order
    return [p for c in ir.children(f) for p in _formula(c, scope, names, unbound, effect)]


def _atom(a: ir.Atom, signatures, kind: str, scope: dict[str, str], names: _Names, unbound) -> list[str]:
    """An atom (or a function term) against its declaration: known, right arity, bound terms of admissible types."""
    text = ir.sexpr(a)
    out = [f"{text}: {unbound(t, scope)}" for t in a.args if t not in scope]
    if a.predicate not in signatures:
        return [f"{text}: `{a.predicate}` is not a declared {kind}"] + out
    params = signatures[a.predicate]
    if len(params) != len(a.args):
        return [f"{text}: `{a.predicate}` takes {len(params)} argument(s), {len(a.args)} given"] + out
    for i, (t, (_, want)) in enumerate(zip(a.args, params), 1):
        have = scope.get(t)
        if have is not None and names.is_type(have) and names.is_type(want) and not names.subtype(have, want):
            out.append(f"{text}: `{t}` is of type `{have}`, but argument {i} of `{a.predicate}` must be of type `{want}`")
    return out


# --------------------------------------------------------------------------
# Problems


def problem_problems(p: ir.ProblemIR, d: ir.DomainIR) -> list[str]:
    """Every violation in `p` as a problem of domain `d`, one message each; [] if it is valid."""
    names = _Names.of(d)
    out = [] if p.domain == d.name else [f"problem {p.name} is for domain `{p.domain}`, not `{d.name}`"]
    out += _twice("object", set(p.objects))
    out += [f"object `{o}`: type `{t}` is not declared" for o, t in p.objects if not names.is_type(t)]
    out += [f"object `{o}` is also a constant of the domain" for o, _ in p.objects if o in names.constants]
    scope = {**names.constants, **dict(p.objects)}
    for f in p.init:
        if isinstance(f, ir.InitNum):
            found = _atom(f.fluent, names.functions, "function", scope, names, _unbound_in_problem)
        elif isinstance(f, ir.Atom):
            found = _atom(f, names.predicates, "predicate", scope, names, _unbound_in_problem)
        else:
            found = [f"{ir.sexpr(f)}: the initial state holds only atoms and numeric values"]
        out += ["init: " + m for m in found]
    out += ["goal: " + m for m in _formula(p.goal, scope, names, _unbound_in_problem, effect=False)]
    return out


def check_problem(p: ir.ProblemIR, d: ir.DomainIR) -> None:
    """Call before writing `p`, as for `check_domain`."""
    problems = problem_problems(p, d)
    if problems:
        raise InvalidPDDL(problems)


def _unbound_in_problem(term: str, scope) -> str:
    if term.startswith("?"):
        return f"`{term}` is not bound by an enclosing quantifier"
    return f"`{term}` is neither an object of the problem nor a constant of the domain"
