"""Phase: what each predicate means -- its grounding, checked and made `model` data.

Runs once the world is declared (a grounding may name entities, locations and
regions) and before actions and novelties, which use the checked predicates.
Nothing in user text is ever evaluated as Python: a grounding becomes `model`
formulas, interpreted by `cpsdsl.ground`.  A grounding may use other
predicates, but not in a circle.
"""

from __future__ import annotations

from ... import catalog
from ... import model as m
from ...diagnostics import did_you_mean
from .. import ast
from .context import Checker, an
from .types import is_subtype, known_type, params


def check_groundings(ck: Checker) -> None:
    for it in ck.predicate_items:
        if ck.pred_decls.get(it.name.value) is it:
            ck.predicates[it.name.value] = _predicate(ck, it)
    _predicate_cycles(ck, ck.predicate_items)


def check_evaluation_cost(ck: Checker) -> None:
    """Refuse a world whose groundings one observation could not evaluate in time.

    The evaluator's work grows as objects to the power of quantifier depth
    (`Model.evaluations`): a file that checks clean otherwise (60 entities,
    6 nested `exists`) made `compile` run for days.  Counted once the model
    is whole, in the original world and under every novelty (which may add
    entities or redefine a predicate)."""
    if ck.diags:
        return
    model = ck.model()
    for novelty in (None, *(n.name for n in model.novelties)):
        for name, count in model.world(novelty).evaluations().items():
            if count > m.MAX_EVALUATIONS:
                span = ck.pred_decls[name].name.span
                where = f" under novelty `{novelty}`" if novelty else ""
                ck.error(span, f"the grounding of `{name}` takes {count:.3g} relation checks per observation{where}, "
                               f"more than the limit of {m.MAX_EVALUATIONS:,}",
                         hint="every parameter and quantifier multiplies the work by the number of objects of its "
                              "type: quantify over a narrower type, or name the objects")
                return


def _predicate(ck: Checker, it: ast.PredicateDecl) -> m.Predicate:
    env = params(ck, it.params, f"predicate `{it.name.value}`")
    g = grounding(ck, it.grounding, env)
    return m.Predicate(it.name.value, tuple(m.Param(k, v) for k, v in env.items()), g, it.name.span)


def _predicate_cycles(ck: Checker, decls: list[ast.PredicateDecl]) -> None:
    """Groundings may use other predicates, but not in a circle."""
    uses = {d.name.value: {c.name.value for c in _calls(d.grounding) if c.name.value in ck.pred_decls}
            for d in decls if ck.pred_decls.get(d.name.value) is d}
    for d in decls:
        name = d.name.value
        stack, seen = [name], set()
        while stack:
            cur = stack.pop()
            for nxt in uses.get(cur, ()):
                if nxt == name:
                    ck.error(d.name.span, f"the grounding of `{name}` depends on itself",
                             hint="a grounding may use other predicates, but not recursively")
                    stack = []
                    break
                if nxt not in seen:
                    seen.add(nxt)
                    stack.append(nxt)


def grounding(ck: Checker, g: ast.GNode, env: dict[str, str]) -> m.Grounding:
    if isinstance(g, ast.GConstA):
        return m.GTrue() if g.value else m.GFalse()
    if isinstance(g, ast.GNotA):
        return m.GNot(grounding(ck, g.body, env))
    if isinstance(g, ast.GLatchedA):
        return m.GLatched(grounding(ck, g.body, env))
    if isinstance(g, ast.GAndA):
        return m.GAnd(tuple(grounding(ck, i, env) for i in g.items))
    if isinstance(g, ast.GOrA):
        return m.GOr(tuple(grounding(ck, i, env) for i in g.items))
    if isinstance(g, ast.GQuantA):
        var = g.var.name.value
        if var in env:
            ck.error(g.var.name.span, f"`{var}` is already bound here", hint="pick another variable name")
        t = g.var.type.value if known_type(ck, g.var.type) else m.ROOT_TYPE
        body = grounding(ck, g.body, {**env, var: t})
        cls = m.GExists if g.kind == "exists" else m.GForall
        return cls(m.Param(var, t), body)
    if isinstance(g, ast.GCompareA):
        name = g.call.name
        if name.value not in catalog.MEASURES:
            hint = did_you_mean(name.value, catalog.MEASURES)
            if name.value in catalog.RELATIONS or name.value in ck.pred_decls:
                hint = f"`{name.value}` is true or false, not a number; measures are " + ", ".join(catalog.MEASURES)
            ck.error(name.span, f"unknown measure `{name.value}`", hint=hint)
            return m.GFalse()
        args = _relation_args(ck, name, g.call.args, catalog.MEASURES[name.value].args, env)
        return m.GCompare(name.value, args, g.op, g.value.value)
    if isinstance(g, ast.GCallA):
        name = g.name
        if name.value in catalog.RELATIONS:
            sig = catalog.RELATIONS[name.value]
            return m.GRel(name.value, _relation_args(ck, name, g.args, sig.args, env))
        if name.value in ck.pred_decls:
            return _pred_use(ck, g, env)
        if name.value in catalog.MEASURES:
            ck.error(name.span, f"`{name.value}` is a measure: compare it with a number",
                     hint=f"for example `{catalog.MEASURES[name.value].example}`")
            return m.GFalse()
        ck.error(name.span, f"unknown relation or predicate `{name.value}`",
                 hint=did_you_mean(name.value, list(catalog.RELATIONS) + list(ck.pred_decls)))
        return m.GFalse()
    raise TypeError(g)


def _pred_use(ck: Checker, g: ast.GCallA, env) -> m.Grounding:
    decl = ck.pred_decls[g.name.value]
    if len(g.args) != len(decl.params):
        ck.arity(g.name, len(decl.params), len(g.args), "predicate")
        return m.GFalse()
    terms = []
    for arg, par in zip(g.args, decl.params):
        if isinstance(arg, ast.Number):
            ck.error(arg.span, f"`{g.name.value}` takes objects, not numbers", expected=an(f"`{par.type.value}`"))
            return m.GFalse()
        t = _term_type(ck, arg, env)
        if t is None:
            return m.GFalse()
        if not is_subtype(ck, t, par.type.value) and not is_subtype(ck, par.type.value, t):
            ck.type_mismatch(arg, t, g.name.value, par.type.value)
        terms.append(m.Var(arg.value) if arg.value in env else m.Const(arg.value))
    return m.GPred(g.name.value, tuple(terms))


def _term_type(ck: Checker, arg: ast.Name, env) -> str | None:
    if arg.value in env:
        return env[arg.value]
    if arg.value in ck.entities:
        return _entity_type(ck, arg.value)
    if arg.value in ck.locations:
        return m.LOCATION_TYPE
    if arg.value in ck.poisoned:
        return None
    ck.error(arg.span, f"unknown variable or object `{arg.value}`",
             hint=did_you_mean(arg.value, list(env) + list(ck.entities) + list(ck.locations)))
    return None


def _entity_type(ck: Checker, name: str) -> str:
    e = ck.entities.get(name)
    return e.type if e is not None else ck.added_types.get(name, m.ROOT_TYPE)


def _relation_args(ck: Checker, name: ast.Name, args, kinds, env) -> tuple[m.Term, ...]:
    if len(args) != len(kinds):
        ck.arity(name, len(kinds), len(args), "relation" if name.value in catalog.RELATIONS else "measure")
        return tuple(m.Num(0.0) for _ in kinds)
    out: list[m.Term] = []
    for arg, kind in zip(args, kinds):
        if kind == "joint":
            out.append(_joint_arg(ck, name.value, arg, out[0], env))
        elif kind in WORDS:
            out.append(_word_arg(ck, name.value, arg, kind))
        else:
            out.append(_relation_arg(ck, name.value, arg, kind, env))
    return tuple(out)


WORDS = {"color": ("a colour's name", lambda ck: list(catalog.COLORS)),
         "shape": ("a shape's kind", lambda ck: list(catalog.SHAPES)),
         "type": ("a declared type's name", lambda ck: list(ck.types))}


def _word_arg(ck: Checker, rel: str, arg, kind: str) -> m.Term:
    """A word a relation compares with (a colour, a shape's kind of the catalog, a declared type)."""
    what, words = WORDS[kind]
    known = words(ck)
    if isinstance(arg, ast.Number) or arg.value not in known:
        ck.error(arg.span, f"argument of `{rel}` must be {what}", expected=f"one of {', '.join(known)}",
                 hint=None if isinstance(arg, ast.Number) else did_you_mean(arg.value, list(known)))
        return m.Str("")
    return m.Str(arg.value)


def _joint_arg(ck: Checker, rel: str, arg, of: m.Term, env) -> m.Term:
    """A joint name, checked against the joints its entity declares: an entity's own, or for a
    variable those of the scenario's entities of its type (in a domain module, of any shape)."""
    if isinstance(arg, ast.Number):
        ck.error(arg.span, f"argument of `{rel}` must be a joint's name, not a number")
        return m.Num(0.0)
    owner: str | None  # who has the joints, in words; None: any shape
    if isinstance(of, m.Const) and of.name in ck.entities:
        e = ck.entities[of.name]
        known, owner = [j.name for j in e.joints], f"`{e.name}` ({an(f'`{e.shape.kind}`')})"
    elif isinstance(of, m.Var):
        owners = [e for e in ck.entities.values() if is_subtype(ck, e.type, env[of.name])]
        shapes = [e.shape.kind for e in owners] or list(catalog.SHAPES)  # a domain module: any shape's
        known = list(dict.fromkeys(j.name for k in shapes for j in catalog.SHAPES[k].joints))
        owner = f"`{env[of.name]}`" if owners else None
    else:
        return m.Str(arg.value)  # not an entity: reported already
    if arg.value not in known:
        articulated = ", ".join(f"`{k}`" for k, s in catalog.SHAPES.items() if s.joints)
        listed = ", ".join(f"`{j}`" for j in known)
        ck.error(arg.span, f"{owner} has no joint `{arg.value}`" if owner else f"no shape has a joint `{arg.value}`",
                 expected=(f"one of its joints: {listed}" if owner else f"a joint of a shape: {listed}") if known
                 else f"an articulated entity (shapes with joints: {articulated})",
                 hint=did_you_mean(arg.value, known))
    return m.Str(arg.value)


def _relation_arg(ck: Checker, rel: str, arg, kind: str, env) -> m.Term:
    words = {"number": "a number", "entity": "an entity", "place": "an entity or a location",
             "region": "a region or an entity", "support": "an entity, `table` or `floor`",
             "other": "an entity or `robot`"}
    if kind == "number":
        if not isinstance(arg, ast.Number):
            ck.error(arg.span, f"argument of `{rel}` must be a number", expected=words[kind])
            return m.Num(0.0)
        return m.Num(arg.value)
    if isinstance(arg, ast.Number):
        ck.error(arg.span, f"argument of `{rel}` must not be a number", expected=words[kind])
        return m.Num(0.0)
    v = arg.value
    if v in env:
        is_loc = env[v] == m.LOCATION_TYPE
        if is_loc and kind not in ("place",):
            ck.error(arg.span, f"`{v}` is a location; `{rel}` expects {words[kind]} here", expected=words[kind])
        return m.Var(v)
    if v in ck.entities:
        return m.Const(v)
    if v in ck.locations and kind == "place":
        return m.Const(v)
    if v in ck.regions and kind == "region":
        return m.Const(v)
    if v in catalog.SUPPORT_WORDS and kind == "support":
        return m.Const(v)
    if v == catalog.ROBOT_WORD and kind == "other":
        return m.Const(v)
    if v in ck.poisoned:
        return m.Const(v)
    known = list(env) + list(ck.entities)
    known += {"place": list(ck.locations), "region": list(ck.regions),
              "support": list(catalog.SUPPORT_WORDS), "other": [catalog.ROBOT_WORD]}.get(kind, [])
    world = None if ck.is_scenario else (  # a module checked alone: its scenario declares the world's names
        f"a domain module declares no world: if `{v}` is {words[kind].split(' or ')[0]} of the scenario that "
        f"uses this module, check that scenario (`cpsdsl check SCENARIO.cps`), which checks the module with it")
    ck.error(arg.span, f"unknown variable or object `{v}` in `{rel}`", expected=words[kind],
             hint=did_you_mean(v, known) or world)
    return m.Const(v)


def _calls(g):
    """Every GCallA inside a grounding AST (a comparison's call too)."""
    return (n for n in m.walk(g, ast.children) if isinstance(n, ast.GCallA))
