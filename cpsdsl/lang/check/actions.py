"""Phase: actions -- parameters, preconditions and effects, and their controllers.

An action is the symbolic half (literals over declared predicates) and its
controller the sub-symbolic half (a catalogued skill, its roles bound to the
action's parameters, and parameter specs with units and ranges).  Literals
are checked here for the world's `init` and `goal` too: a literal is the same
predicate use wherever it stands.
"""

from __future__ import annotations

from ... import catalog
from ... import model as m
from ...diagnostics import did_you_mean
from .. import ast
from .context import Checker, an
from .types import is_subtype, params

# The dimension (in catalog.SKILLS) of a skill parameter that takes one of
# several words (`p = a of {a, b}`); every other dimension is a number.
CHOICE = "choice"


def check_actions(ck: Checker) -> None:
    for _, it in ck.items:
        if isinstance(it, ast.ActionDecl):
            _action(ck, it)


def _action(ck: Checker, it: ast.ActionDecl) -> None:
    if not ck.declare("action", it.name):
        return
    env = params(ck, it.params, f"action `{it.name.value}`")
    ctrl = _controller(ck, it.controller, env)
    pre = tuple(literal(ck, lit, env, "action") for lit in it.pre)
    eff = tuple(literal(ck, lit, env, "action") for lit in it.eff)
    ck.actions[it.name.value] = m.Action(
        it.name.value, tuple(m.Param(k, v) for k, v in env.items()), tuple(p for p in pre if p),
        tuple(e for e in eff if e), ctrl, it.name.span)


def _controller(ck: Checker, c: ast.ControllerA, env) -> m.Controller:
    sig = catalog.SKILLS.get(c.skill.value)
    if sig is None:
        ck.unknown("skill", c.skill, catalog.SKILLS, listed=True)
        return m.Controller(c.skill.value)
    roles: list[tuple[str, str]] = []  # (the skill's role, the action's parameter bound to it)
    for role, par in c.roles:
        if role.value in {r for r, _ in roles}:
            ck.error(role.span, f"role `{role.value}` is bound twice")
        elif role.value not in sig.roles:
            ck.error(role.span, f"skill `{c.skill.value}` has no role `{role.value}`",
                     expected=" or ".join(f"`{r}`" for r in sig.roles) or "no roles",
                     hint=did_you_mean(role.value, sig.roles))
        elif par.value not in env:
            ck.error(par.span, f"`{par.value}` is not a parameter of this action",
                     hint=did_you_mean(par.value, env))
        elif env[par.value] == m.LOCATION_TYPE:
            ck.error(par.span, f"role `{role.value}` needs an entity, and `{par.value}` is a location")
        else:
            roles.append((role.value, par.value))
    bound = {r for r, _ in roles}
    misnamed = any(x.value not in sig.roles for x, _ in c.roles)  # already reported: no second error for it
    for r in sig.roles:
        if r not in bound and r not in {x.value for x, _ in c.roles} and not misnamed:
            ck.error(c.skill.span, f"skill `{c.skill.value}` needs its role `{r}` bound to a parameter",
                     hint=f"write `controller {c.skill.value}({r} = PARAM)`")
    specs, seen = [], set()
    for ps in c.params:
        if ps.name.value in seen:
            ck.error(ps.name.span, f"duplicate controller parameter `{ps.name.value}`")
            continue
        seen.add(ps.name.value)
        if ps.name.value not in sig.params:
            ck.error(ps.name.span, f"skill `{c.skill.value}` has no parameter `{ps.name.value}`",
                     expected=", ".join(f"`{p}`" for p in sig.params) or "no parameters",
                     hint=did_you_mean(ps.name.value, sig.params))
            continue
        spec = _pspec(ck, ps, sig.params[ps.name.value], c.skill.value)
        if spec:
            specs.append(spec)
    return m.Controller(c.skill.value, tuple(roles), tuple(specs))


def _pspec(ck: Checker, ps: ast.PSpecA, dimension: str, skill: str) -> m.ParamSpec | None:
    if ps.kind == "discrete" and dimension != CHOICE:
        ck.error(ps.default.span, f"`{ps.name.value}` of skill `{skill}` is {an(dimension)}, not a choice of words",
                 expected=f"a number, a unit and a range: `{ps.name.value} = NUMBER {_unit_of(dimension)} in [LOWER, UPPER]`")
        return None
    if ps.kind == "continuous" and dimension == CHOICE:
        ck.error(ps.default.span, f"`{ps.name.value}` of skill `{skill}` is a choice of words, not a number",
                 expected=f"`{ps.name.value} = WORD of {{WORD, ...}}`")
        return None
    if ps.kind == "discrete":
        choices = [c.value for c in ps.choices]
        for i, c in enumerate(ps.choices):
            if c.value in choices[:i]:
                ck.error(c.span, f"choice `{c.value}` is listed twice")
        if not isinstance(ps.default, ast.Name) or ps.default.value not in choices:
            given = ps.default
            ck.error(given.span, f"default `{getattr(given, 'value', given)}` is not one of the choices",
                     expected=" or ".join(f"`{c}`" for c in choices))
            return None
        return m.ParamSpec(ps.name.value, "discrete", ps.default.value, choices=tuple(dict.fromkeys(choices)))
    unit = None
    if ps.unit is not None:
        if not unit_of(ck, ps.unit, dimension, f"`{ps.name.value}`"):
            return None
        unit = ps.unit.value
    lo, hi, d = ps.lower.value, ps.upper.value, ps.default.value
    if lo == hi:
        ck.error(ps.lower.span, f"empty range [{lo:g}, {hi:g}] for `{ps.name.value}`",
                 hint="a parameter that cannot vary needs no range; give lower < upper")
        return None
    if lo > hi:
        ck.error(ps.lower.span, f"inverted range [{lo:g}, {hi:g}] for `{ps.name.value}`",
                 hint=f"write [{hi:g}, {lo:g}]")
        return None
    if not lo <= d <= hi:
        ck.error(ps.default.span, f"default {d:g} of `{ps.name.value}` is outside its range [{lo:g}, {hi:g}]")
        return None
    return m.ParamSpec(ps.name.value, "continuous", d, lo, hi, unit)


def unit_of(ck: Checker, unit: ast.Name, dimension: str | None, what: str) -> bool:
    """Is `unit` a known unit of `dimension` (None: a plain number, which takes none)?  An error if not."""
    if unit.value not in catalog.UNITS:
        ck.error(unit.span, f"unknown unit `{unit.value}`", expected=", ".join(sorted(catalog.UNITS)),
                 hint=did_you_mean(unit.value, catalog.UNITS))
        return False
    measures = catalog.UNITS[unit.value][1]
    if dimension is None:
        ck.error(unit.span, f"{what} is a plain number and takes no unit", hint=f"`{unit.value}` measures {measures}")
        return False
    if measures != dimension:
        ck.error(unit.span, f"`{unit.value}` measures {measures}, but {what} is {an(dimension)}",
                 expected=", ".join(u for u, (_, dim) in catalog.UNITS.items() if dim == dimension))
        return False
    return True


def in_unit(ck: Checker, num: ast.Number, unit: ast.Name | None, dimension: str | None, what: str,
            into: str | None = None) -> float | None:
    """The value of `num [unit]` in the unit `into` (None: SI); without a unit it already is.
    None (and an error) for a unit of the wrong dimension."""
    if unit is None:
        return num.value
    if not unit_of(ck, unit, dimension, what):
        return None
    return num.value * catalog.UNITS[unit.value][0] / (catalog.UNITS[into][0] if into else 1.0)


def literal(ck: Checker, lit: ast.LiteralA, env, where: str) -> m.Literal | None:
    name = lit.predicate
    decl = ck.pred_decls.get(name.value)
    if decl is None:
        hint = did_you_mean(name.value, ck.pred_decls)
        if name.value in catalog.RELATIONS and not hint:
            hint = f"`{name.value}` is a built-in relation; declare a predicate grounded in it"
        ck.error(name.span, f"unknown predicate `{name.value}`" + (" in the goal" if where == "goal" else ""), hint=hint)
        return None
    if len(lit.args) != len(decl.params):
        ck.arity(name, len(decl.params), len(lit.args), "predicate")
        return None
    for arg, par in zip(lit.args, decl.params):
        if where == "action":
            if arg.value not in env:
                ck.error(arg.span, f"`{arg.value}` is not a parameter of this action", hint=did_you_mean(arg.value, env))
                return None
            t = env[arg.value]
        else:
            t = _object_type(ck, arg)
            if t is None:
                return None
        if not is_subtype(ck, t, par.type.value):
            ck.type_mismatch(arg, t, name.value, par.type.value)
            return None
    return m.Literal(name.value, tuple(a.value for a in lit.args), lit.positive)


def _object_type(ck: Checker, arg: ast.Name) -> str | None:
    if arg.value in ck.entities:
        return ck.entities[arg.value].type
    if arg.value in ck.locations:
        return m.LOCATION_TYPE
    ck.unknown("object", arg, list(ck.entities) + list(ck.locations))
    return None


def _unit_of(dimension: str) -> str:
    """The first catalogued unit of a dimension (for examples in messages)."""
    return next((u for u, (_, dim) in catalog.UNITS.items() if dim == dimension), "")
