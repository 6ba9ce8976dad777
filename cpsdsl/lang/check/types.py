"""Phase: the type tree, and the names of predicates.

Types come first because every later phase checks names against them (a
parent may be declared after its child, so parents and cycles are checked
once all are known).  Predicate names are declared before any grounding or
literal is read, so either may use a predicate declared later, or in another
module; what a predicate means is the `groundings` phase.
"""

from __future__ import annotations

from ... import model as m
from .. import ast
from .context import Checker

RESERVED_TYPES = (m.ROOT_TYPE, m.LOCATION_TYPE, "number")  # `number` is PDDL's type of numeric fluents


def check_types(ck: Checker) -> None:
    for _, it in ck.items:
        if isinstance(it, ast.TypeDecl):
            _type(ck, it)
    _type_cycles(ck)


def declare_predicates(ck: Checker) -> None:
    for it in ck.predicate_items:
        if ck.declare("predicate", it.name):
            ck.pred_decls[it.name.value] = it


def _type(ck: Checker, it: ast.TypeDecl) -> None:
    if it.name.value in RESERVED_TYPES:
        ck.error(it.name.span, f"`{it.name.value}` is a built-in type and cannot be declared")
        return
    if not ck.declare("type", it.name):
        return
    ck.types[it.name.value] = m.TypeDef(it.name.value, it.parent.value if it.parent else m.ROOT_TYPE)
    ck.type_spans[it.name.value] = it.name.span
    if it.parent:
        ck.subtypes_declared.append((it, it.parent))


def _type_cycles(ck: Checker) -> None:
    for it, declared in ck.subtypes_declared:
        parent = declared.value
        if parent not in ck.types and parent != m.ROOT_TYPE:
            ck.unknown("type", declared, list(ck.types) + [m.ROOT_TYPE])
            ck.types[it.name.value] = m.TypeDef(it.name.value, m.ROOT_TYPE)
    for name in list(ck.types):
        seen, cur = [name], ck.types[name].parent
        while cur in ck.types:
            if cur in seen:
                ck.error(ck.type_spans[name], f"type `{name}` is its own ancestor",
                         hint="types form a tree: " + " : ".join(seen + [cur]))
                ck.types[name] = m.TypeDef(name, m.ROOT_TYPE)
                break
            seen.append(cur)
            cur = ck.types[cur].parent


def known_type(ck: Checker, name: ast.Name, allow_location: bool = True) -> bool:
    ok = name.value in ck.types or name.value == m.ROOT_TYPE or (allow_location and name.value == m.LOCATION_TYPE)
    if not ok:
        ck.unknown("type", name, list(ck.types) + list(RESERVED_TYPES))
    return ok


def is_subtype(ck: Checker, t: str, ancestor: str) -> bool:
    if ancestor == m.ROOT_TYPE or t == ancestor:
        return True
    seen = set()
    while t in ck.types and t not in seen:
        seen.add(t)
        t = ck.types[t].parent
        if t == ancestor:
            return True
    return False


def params(ck: Checker, declared: tuple[ast.ParamA, ...], what: str) -> dict[str, str]:
    """The environment (name -> type) of the parameters of `what`."""
    env: dict[str, str] = {}
    for p in declared:
        if p.name.value in env:
            ck.error(p.name.span, f"duplicate parameter `{p.name.value}` of {what}")
            continue
        env[p.name.value] = p.type.value if known_type(ck, p.type) else m.ROOT_TYPE
    return env
