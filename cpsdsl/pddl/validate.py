"""Checks a domain or problem built as IR before cpsdsl writes it.

The learned domain is assembled by code, not parsed from text, so nothing on
its way to the file notices a literal naming an object that is neither a
parameter nor a constant, a parameter of the wrong type, or a missing
requirement: the planner refuses the file much later, or reads it with
another meaning.  `check_domain` / `check_problem` turn such a slip into an
`InvalidPDDL` error, an internal error whose message names the action and the
literal.

The rules are written once, here, as `Problem` values (the rule's kind, the
names involved, where it was found), and rendered twice: as this module's list
of every problem (`Problem.text`), and by the reader (`pddl.read`) as the first
problem located in the text, with did-you-mean hints for a person.  The reader
takes the rules a typo breaks (unknown types, predicates, functions and
constants, arities, unbound variables, actions and parameters given twice);
this list adds typing and requirements.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, replace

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


# How each kind of problem reads in the list, its `names` filled in.
_WORDING = {
    "declared-twice": "{0} `{1}` is declared {2} times, differently",
    "unknown-parent": "parent `{0}` is not a declared type",
    "type-cycle": "type `{0}` is its own ancestor",
    "unknown-type": "type `{0}` is not declared",
    "not-a-variable": "{0} `{1}` is not a variable; write `?{1}`",
    "variable-twice": "{0} `{1}` appears {2} times",
    "requirement-undeclared": "requirement `{0}` is used but not declared",
    "requirement-unused": "requirement `{0}` is declared but not among those the domain uses ({1})",
    "action-twice": "defined {1} times",
    "not-allowed": "not allowed in {0}",
    "negated-compound": "an effect can only negate an atom",
    "undeclared": "`{0}` is not a declared {1}",
    "arity": "`{0}` takes {1} argument(s), {2} given",
    "argument-type": "`{0}` is of type `{1}`, but argument {2} of `{3}` must be of type `{4}`",
    "unbound-variable": "`{0}` is neither a parameter of the action nor bound by an enclosing quantifier",
    "unbound-name": "`{0}` is neither a parameter of the action nor a declared constant",
    "unbound-name-like-parameter": "`{0}` is neither a parameter of the action nor a declared constant; did you mean `?{0}`?",
    "unbound-problem-variable": "`{0}` is not bound by an enclosing quantifier",
    "unknown-object": "`{0}` is neither an object of the problem nor a constant of the domain",
    "wrong-domain": "problem {0} is for domain `{1}`, not `{2}`",
    "object-is-constant": "object `{0}` is also a constant of the domain",
    "init-not-atom": "the initial state holds only atoms and numeric values",
}


@dataclass(frozen=True)
class Problem:
    """One violation: the rule it breaks (`kind`, a key of `_WORDING`), the names it is
    about, and where: `context` from the outermost (`action a`, then an atom's text), and the
    IR node (an atom, a function term or `=`) and argument `index` it was found at, which a
    reader of text locates at the node's tokens."""

    kind: str
    names: tuple = ()
    context: tuple[str, ...] = ()
    node: object = None
    index: int | None = None

    def within(self, *outer: str) -> "Problem":
        return replace(self, context=outer + self.context)

    def text(self) -> str:
        """The list's rendering: `action a: (p ?x): ...`."""
        return ": ".join(self.context + (_WORDING[self.kind].format(*self.names),))


@dataclass(frozen=True)
class Names:
    """What a domain declares, as lookup tables."""

    parent: dict[str, str]
    constants: dict[str, str]
    predicates: dict[str, tuple[tuple[str, str], ...]]
    functions: dict[str, tuple[tuple[str, str], ...]]

    @staticmethod
    def of(d: ir.DomainIR) -> "Names":
        return Names(dict(d.types), dict(d.constants), dict(d.predicates), dict(d.functions))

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


def domain_findings(d: ir.DomainIR, *, exact_requirements: bool = True) -> list[Problem]:
    """Every violation in `d`, as problems; [] if it is valid.

    cpsdsl declares exactly the requirements a domain uses (`ir.requirements`),
    so by default a declared but unused one is reported too; domains people
    wrote may declare more, and are checked with `exact_requirements=False`.
    """
    names = Names.of(d)
    out = declaration_findings(d, names) + _requirement_problems(d, exact_requirements) + duplicate_actions(d)
    for a in d.actions:
        out += action_findings(a, names)
    return out


def domain_problems(d: ir.DomainIR, *, exact_requirements: bool = True) -> list[str]:
    """Every violation in `d`, one message each; [] if it is valid."""
    return [p.text() for p in domain_findings(d, exact_requirements=exact_requirements)]


def check_domain(d: ir.DomainIR, *, exact_requirements: bool = True) -> None:
    """Call before writing `d`: a violation is cpsdsl's own bug, never a file to hand a planner."""
    problems = domain_problems(d, exact_requirements=exact_requirements)
    if problems:
        raise InvalidPDDL(problems)


def declaration_findings(d: ir.DomainIR, names: Names) -> list[Problem]:
    """Types, constants, predicates and functions: declared once, over declared types, no type cycle."""
    out = _twice("type", set(d.types))
    out += [Problem("unknown-parent", (p,), (f"type `{t}`",)) for t, p in d.types if not names.is_type(p)]
    looped = {t for loop in type_cycles(names.parent) for t in loop}
    out += [Problem("type-cycle", (t,)) for t in names.parent if t in looped]
    out += _twice("constant", set(d.constants))
    out += [Problem("unknown-type", (t,), (f"constant `{c}`",)) for c, t in d.constants if not names.is_type(t)]
    for kind, table in (("predicate", d.predicates), ("function", d.functions)):
        out += _twice(kind, set(table))
        for name, params in table:
            out += [p.within(f"{kind} `{name}`") for p in variable_findings(params, names, "parameter")]
    return out


def type_cycles(parent: dict) -> list[list]:
    """Every loop of the hierarchy `parent` (type -> its parent), each from the type where a walk
    up from the types in order first meets it.  Each walk stops at a type an earlier walk visited,
    so this is linear (a chain of 10,000 types is read in one pass)."""
    walk_of: dict = {}
    loops = []
    for i, start in enumerate(parent):
        path, t = [], start
        while t in parent and t not in walk_of:
            walk_of[t] = i
            path.append(t)
            t = parent[t]
        if walk_of.get(t) == i and t in parent:
            loops.append(path[path.index(t):])
    return loops


def duplicate_actions(d: ir.DomainIR) -> list[Problem]:
    """An action name defined more than once (names: the action, how often)."""
    return [Problem("action-twice", (a, n), (f"action {a}",)) for a, n in Counter(a.name for a in d.actions).items() if n > 1]


def action_findings(a: ir.ActionIR, names: Names) -> list[Problem]:
    """One action's parameters, precondition and effect against the domain's declarations."""
    scope = {**names.constants, **dict(a.params)}
    found = variable_findings(a.params, names, "parameter")
    found += _formula(a.pre, scope, names, _unbound_in_action, effect=False)
    found += _formula(a.eff, scope, names, _unbound_in_action, effect=True)
    return [p.within(f"action {a.name}") for p in found]


def _twice(kind: str, pairs) -> list[Problem]:
    """Names that `pairs` (name, anything) declare with two different meanings."""
    return [Problem("declared-twice", (kind, n, k)) for n, k in sorted(Counter(n for n, _ in pairs).items()) if k > 1]


def variable_findings(params, names: Names | None, what: str) -> list[Problem]:
    """A parameter list or quantifier: `?variables` (index: the first offending one), each once,
    of declared types (not checked without `names`)."""
    out = [Problem("not-a-variable", (what, v), index=i) for i, (v, _) in enumerate(params) if not v.startswith("?")]
    if names is not None:
        out += [Problem("unknown-type", (t,), (f"{what} `{v}`",)) for v, t in params if not names.is_type(t)]
    out += [Problem("variable-twice", (what, v, n)) for v, n in Counter(v for v, _ in params).items() if n > 1]
    return out


def _expand(requirements) -> set[str]:
    """The requirements with every composite one's parts added (`:adl` covers `:equality`)."""
    out, todo = set(), list(requirements)
    while todo:
        r = todo.pop()
        out.add(r)
        todo.extend(_PARTS.get(r, ()))
    return out


def _requirement_problems(d: ir.DomainIR, exact: bool) -> list[Problem]:
    needed = ir.requirements(d)
    out = [Problem("requirement-undeclared", (r,)) for r in needed if r not in _expand(d.requirements)]
    if exact:
        out += [Problem("requirement-unused", (r, " ".join(needed))) for r in sorted(set(d.requirements) - set(needed))]
    return out


def _unbound_in_action(term: str, scope) -> str:
    if term.startswith("?"):
        return "unbound-variable"
    return "unbound-name-like-parameter" if "?" + term in scope else "unbound-name"


# --------------------------------------------------------------------------
# Formulas, shared by actions and problems


def _formula(f, scope: dict[str, str], names: Names, unbound, effect: bool) -> list[Problem]:
    """Problems of `f`, a condition or an effect; `scope` maps the terms it may use to their types."""
    if f is None:
        return []
    if not isinstance(f, _IN_EFFECT if effect else _IN_CONDITION):
        return [Problem("not-allowed", ("an effect" if effect else "a condition",), (ir.sexpr(f),))]
    if isinstance(f, ir.Atom):
        return _atom(f, names.predicates, "predicate", scope, names, unbound)
    if isinstance(f, ir.Eq):
        return [Problem(unbound(t, scope), (t,), (ir.sexpr(f),), f, i) for i, t in enumerate((f.left, f.right)) if t not in scope]
    if isinstance(f, ir.Increase):
        out = _atom(f.fluent, names.functions, "function", scope, names, unbound)
        return out + (_atom(f.amount, names.functions, "function", scope, names, unbound) if isinstance(f.amount, ir.Atom) else [])
    if isinstance(f, ir.Not) and effect and not isinstance(f.body, ir.Atom):
        return [Problem("negated-compound", (), (ir.sexpr(f),))]
    if isinstance(f, ir.When):
        return _formula(f.cond, scope, names, unbound, effect=False) + _formula(f.effect, scope, names, unbound, effect)
    if isinstance(f, (ir.Exists, ir.Forall)):
        out = [p.within(ir.sexpr(f)) for p in variable_findings(f.params, names, "quantified variable")]
        return out + _formula(f.body, {**scope, **dict(f.params)}, names, unbound, effect)
    # not, and, or, imply: the problems of their parts, in order
    return [p for c in ir.children(f) for p in _formula(c, scope, names, unbound, effect)]


def _atom(a: ir.Atom, signatures, kind: str, scope: dict[str, str], names: Names, unbound) -> list[Problem]:
    """An atom (or a function term) against its declaration: known, right arity, bound terms of admissible types."""
    out = [Problem(unbound(t, scope), (t,), (), a, i) for i, t in enumerate(a.args) if t not in scope]
    if a.predicate not in signatures:
        out.insert(0, Problem("undeclared", (a.predicate, kind), (), a))
    elif len(signatures[a.predicate]) != len(a.args):
        out.insert(0, Problem("arity", (a.predicate, len(signatures[a.predicate]), len(a.args)), (), a))
    else:
        for i, (t, (_, want)) in enumerate(zip(a.args, signatures[a.predicate]), 1):
            have = scope.get(t)
            if have is not None and names.is_type(have) and names.is_type(want) and not names.subtype(have, want):
                out.append(Problem("argument-type", (t, have, i, a.predicate, want), (), a, i - 1))
    return [p.within(ir.sexpr(a)) for p in out]  # the atom's text only where there is a problem: reading calls this on every atom


# --------------------------------------------------------------------------
# Problems


def problem_problems(p: ir.ProblemIR, d: ir.DomainIR) -> list[str]:
    """Every violation in `p` as a problem of domain `d`, one message each; [] if it is valid."""
    names = Names.of(d)
    out = [] if p.domain == d.name else [Problem("wrong-domain", (p.name, p.domain, d.name))]
    out += _twice("object", set(p.objects))
    out += [Problem("unknown-type", (t,), (f"object `{o}`",)) for o, t in p.objects if not names.is_type(t)]
    out += [Problem("object-is-constant", (o,)) for o, _ in p.objects if o in names.constants]
    scope = {**names.constants, **dict(p.objects)}
    for f in p.init:
        if isinstance(f, ir.InitNum):
            found = _atom(f.fluent, names.functions, "function", scope, names, _unbound_in_problem)
        elif isinstance(f, ir.Atom):
            found = _atom(f, names.predicates, "predicate", scope, names, _unbound_in_problem)
        else:
            found = [Problem("init-not-atom", (), (ir.sexpr(f),))]
        out += [m.within("init") for m in found]
    out += [m.within("goal") for m in _formula(p.goal, scope, names, _unbound_in_problem, effect=False)]
    return [m.text() for m in out]


def check_problem(p: ir.ProblemIR, d: ir.DomainIR) -> None:
    """Call before writing `p`, as for `check_domain`."""
    problems = problem_problems(p, d)
    if problems:
        raise InvalidPDDL(problems)


def _unbound_in_problem(term: str, scope) -> str:
    return "unbound-problem-variable" if term.startswith("?") else "unknown-object"
