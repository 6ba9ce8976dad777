"""Phase: novelties (what changes in the world the agent does not know of) and jitter.

Last, because a novelty may touch everything before it: entities' properties,
entities it adds or removes, predicates it redefines (a hidden rule) and
actions' controllers.  What a novelty sets must stay physical, and what
jitter perturbs must be something `sim.jitter` can perturb at run time.
"""

from __future__ import annotations

from ... import catalog
from ... import model as m
from ...diagnostics import did_you_mean
from .. import ast
from .context import Checker, an
from .groundings import grounding
from .world import JOINT_BOUNDS, LIMIT_BOUNDS, entity, physical

ENTITY_PROPS = m.Entity.PROPERTIES
JOINT_PROPS = m.Joint.PROPERTIES
JITTER_PROPS = ("x", "y", "mass", "friction")


def check_novelties(ck: Checker) -> None:
    for it in ck.world_items:
        if isinstance(it, ast.NoveltyDecl):
            nov = _novelty(ck, it)
            if nov:
                ck.novelties.append(nov)
        elif isinstance(it, ast.JitterDecl):
            ck.jitter.append(_jitter(ck, it))


def _novelty(ck: Checker, it: ast.NoveltyDecl) -> m.Novelty | None:
    if not ck.declare("novelty", it.name):
        return None
    changes = []
    present = set(ck.entities) | ck.poisoned
    added: dict[str, m.Entity] = {}
    for ch in it.changes:
        if isinstance(ch, ast.SetPropA) and ch.joint is not None:
            c = _joint_change(ck, ch, present, added)
            if c:
                changes.append(c)
        elif isinstance(ch, ast.SetPropA):
            if ch.entity.value not in present:
                ck.error(ch.entity.span, f"novelty changes `{ch.entity.value}`, which is not an entity of the scenario",
                         hint=did_you_mean(ch.entity.value, present))
            elif ch.prop.value not in ENTITY_PROPS:
                ck.error(ch.prop.span, f"`{ch.prop.value}` is not a property a novelty can change",
                         expected=", ".join(f"`{p}`" for p in ENTITY_PROPS), hint=did_you_mean(ch.prop.value, ENTITY_PROPS))
            elif ch.scale and not 0 < ch.value.value < float("inf"):
                ck.error(ch.value.span, f"a factor on {ch.prop.value} must be positive")
            elif physical(ck, ch.value.span, ch.prop.value, _scaled(ck, ch), " after the novelty"):
                changes.append(m.SetProperty(ch.entity.value, ch.prop.value, ch.value.value, ch.scale))
        elif isinstance(ch, ast.AddEntityA):
            name = ch.entity.name
            if name.value in present or name.value in ck.locations:
                ck.error(name.span, f"novelty adds `{name.value}`, but that name is taken")
                continue
            e = entity(ck, ch.entity, extra_names=tuple(added))
            if e:
                added[name.value] = e
                present.add(name.value)
                ck.added_types[name.value] = e.type
                changes.append(m.AddEntity(e))
        elif isinstance(ch, ast.RemoveEntityA):
            if ch.name.value not in present:
                ck.error(ch.name.span, f"novelty removes `{ch.name.value}`, which is not an entity of the scenario",
                         hint=did_you_mean(ch.name.value, present))
            else:
                present.discard(ch.name.value)
                changes.append(m.RemoveEntity(ch.name.value))
        elif isinstance(ch, ast.RedefineA):
            r = _redefine(ck, ch, added)
            if r:
                changes.append(r)
        elif isinstance(ch, ast.ControllerChangeA):
            a = ck.actions.get(ch.action.value)
            if a is None:
                ck.unknown("action", ch.action, ck.actions)
            elif ch.param.value not in {p.name for p in a.controller.params}:
                ck.error(ch.param.span, f"action `{ch.action.value}` has no controller parameter `{ch.param.value}`",
                         hint=did_you_mean(ch.param.value, [p.name for p in a.controller.params]))
            elif a.controller.spec(ch.param.value).kind != "continuous":
                ck.error(ch.param.span, f"`{ch.param.value}` is discrete; only numeric parameters can be changed")
            elif ch.scale and not 0 < ch.value.value < float("inf"):
                ck.error(ch.value.span, "a factor on a controller parameter must be positive",
                         hint="the world clamps what it executes into the declared range")
            elif not ch.scale and not (spec := a.controller.spec(ch.param.value)).lower <= ch.value.value <= spec.upper:
                ck.error(ch.value.span, f"{ch.value.value:g} is outside the declared range of `{ch.action.value}.{ch.param.value}`",
                         expected=f"a value in [{spec.lower:g}, {spec.upper:g}]{' ' + spec.unit if spec.unit else ''}",
                         hint="a novelty changes how the world executes a controller, within what the controller can do")
            else:
                changes.append(m.ControllerChange(ch.action.value, ch.param.value, ch.value.value, ch.scale))
    _no_rule_in_a_circle(ck, it, changes)
    return m.Novelty(it.name.value, it.description, tuple(changes), it.name.span)


def _no_rule_in_a_circle(ck: Checker, it: ast.NoveltyDecl, changes) -> None:
    """In the novelty's world, too, no grounding may depend on itself: a redefined
    predicate that uses itself, directly or through others, would recurse for ever
    (the declared groundings are checked in `groundings`, before novelties)."""
    new = {c.predicate: c.grounding for c in changes if isinstance(c, m.Redefine)}
    if not new:
        return
    uses = {name: {g.name for g in m.walk(new.get(name, p.grounding)) if isinstance(g, m.GPred)}
            for name, p in ck.predicates.items()}
    for ch in it.changes:
        if isinstance(ch, ast.RedefineA) and ch.name.value in new:
            name, stack, seen = ch.name.value, list(uses[ch.name.value]), set()
            while stack:
                cur = stack.pop()
                if cur == name:
                    ck.error(ch.name.span, f"under novelty `{it.name.value}`, the grounding of `{name}` depends on itself",
                             hint="a hidden rule may use other predicates, but not the one it redefines")
                    return
                if cur not in seen:
                    seen.add(cur)
                    stack.extend(uses.get(cur, ()))


def _joint_change(ck: Checker, ch: ast.SetPropA, present, added: dict[str, m.Entity]) -> m.SetProperty | None:
    """`drawer1.slide.friction = 30`: a joint the entity (declared, or added by this novelty before)
    has, a property a novelty may change, and a mechanism that stays physical (the bounds of a
    declared joint)."""
    e = ck.entities.get(ch.entity.value) or added.get(ch.entity.value)
    if e is None or ch.entity.value not in present:
        if ch.entity.value not in present:
            ck.error(ch.entity.span, f"novelty changes `{ch.entity.value}`, which is not an entity of the scenario",
                     hint=did_you_mean(ch.entity.value, present))
        return None  # else an entity declared with errors: reported already
    names = [j.name for j in e.joints]
    if ch.joint.value not in names:
        ck.error(ch.joint.span, f"entity `{e.name}` has no joint `{ch.joint.value}`",
                 expected=f"one of its joints: {', '.join(f'`{n}`' for n in names)}" if names
                 else f"no joint: {an(f'`{e.shape.kind}`')} is rigid",
                 hint=did_you_mean(ch.joint.value, names))
        return None
    if ch.prop.value not in JOINT_PROPS:
        ck.error(ch.prop.span, f"`{ch.prop.value}` is not a property of a joint a novelty can change",
                 expected=", ".join(f"`{p}`" for p in JOINT_PROPS), hint=did_you_mean(ch.prop.value, JOINT_PROPS))
        return None
    if ch.scale and not 0 < ch.value.value < float("inf"):
        ck.error(ch.value.span, f"a factor on {ch.prop.value} must be positive")
        return None
    change = m.SetProperty(e.name, ch.prop.value, ch.value.value, ch.scale, joint=ch.joint.value)
    j = m.changed(e.joint(ch.joint.value), change)
    if ch.prop.value in ("lower", "upper"):
        bound = LIMIT_BOUNDS[j.kind]
        if not (-bound <= j.lower <= 0.0 <= j.upper <= bound and j.lower < j.upper):
            ck.error(ch.value.span, f"after the novelty, joint `{j.name}` would have limits [{j.lower:g}, {j.upper:g}]",
                     expected=f"lower <= 0 <= upper, lower < upper, within ±{bound:g} "
                              f"{catalog.JOINT_DIMENSIONS[j.kind]['limits'][1]} (SI units)")
            return None
    elif not 0.0 <= getattr(j, ch.prop.value) <= JOINT_BOUNDS[ch.prop.value]:
        unit = catalog.JOINT_DIMENSIONS[j.kind][ch.prop.value][1]
        value = getattr(j, ch.prop.value)
        ck.error(ch.value.span, f"{ch.prop.value} of {value:g} {unit} after the novelty is not physical",
                 expected=f"a value in [0, {JOINT_BOUNDS[ch.prop.value]:g}] {unit} (SI units)")
        return None
    return change


def _scaled(ck: Checker, ch: ast.SetPropA) -> float:
    """The property's value once the novelty applies (`*=` scales the entity's own)."""
    if not ch.scale:
        return ch.value.value
    e = ck.entities.get(ch.entity.value)
    return getattr(e, ch.prop.value) * ch.value.value if e else ch.value.value


def _redefine(ck: Checker, ch: ast.RedefineA, added: dict[str, m.Entity]) -> m.Redefine | None:
    pred = ck.predicates.get(ch.name.value)
    if pred is None:
        ck.error(ch.name.span, f"novelty redefines `{ch.name.value}`, which is not a predicate",
                 hint=did_you_mean(ch.name.value, ck.predicates))
        return None
    if len(ch.params) != len(pred.params):
        ck.arity(ch.name, len(pred.params), len(ch.params), "predicate")
        return None
    for new, old in zip(ch.params, pred.params):
        if new.type.value != old.type:
            ck.error(new.type.span, f"`{ch.name.value}` is declared with {an(f'`{old.type}`')} here, not {an(f'`{new.type.value}`')}")
            return None
    saved = dict(ck.entities)
    ck.entities.update(added)  # a hidden rule may involve entities the novelty adds
    try:
        env = {p.name.value: p.type.value for p in ch.params}
        return m.Redefine(ch.name.value, grounding(ck, ch.grounding, env))
    finally:
        ck.entities = saved


def _jitter(ck: Checker, it: ast.JitterDecl) -> m.Jitter | None:
    if it.entity.value not in ck.entities:
        ck.unknown("entity", it.entity, ck.entities)
        if it.entity.value not in ck.poisoned:
            return None
    if it.prop.value not in JITTER_PROPS:
        ck.error(it.prop.span, f"cannot jitter `{it.prop.value}`", expected=", ".join(f"`{p}`" for p in JITTER_PROPS))
        return None
    amount = it.amount.value / 100 if it.percent else it.amount.value
    if amount <= 0:
        ck.error(it.amount.span, "a jitter amount must be positive")
        return None
    # what sim.jitter would refuse at run time is refused here
    e = ck.entities.get(it.entity.value)
    if it.prop.value in ("x", "y") and e is not None and e.placement.kind == "on":
        ck.error(it.prop.span, f"cannot jitter `{it.entity.value}.{it.prop.value}`: it stands on `{e.placement.ref}`",
                 hint=f"jitter its support instead (`{e.placement.ref}.{it.prop.value}`)")
        return None
    if it.prop.value in ("x", "y") and amount > catalog.WORKSPACE_M:
        ck.error(it.amount.span, f"a jitter of {amount:g} m moves `{it.entity.value}` out of the workspace",
                 expected=f"at most {catalog.WORKSPACE_M:g} m")
        return None
    if it.prop.value in ("mass", "friction") and amount >= 1:
        ck.error(it.amount.span, f"a jitter of {it.prop.value} is relative and must stay below 100%",
                 hint=f"`+- {it.amount.value:g}{' %' if it.percent else ''}` could make it zero or negative")
        return None
    return m.Jitter(it.entity.value, it.prop.value, amount)
