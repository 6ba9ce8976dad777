"""Phase: novelties (what changes in the world the agent does not know of) and jitter.

Last, because a novelty may touch everything before it: entities' properties,
entities it adds or removes, predicates it redefines (a hidden rule) and
actions' controllers.  What a novelty sets must stay physical, and what
jitter perturbs must be something `cpsdsl.jitter` can perturb at run time.
"""

from __future__ import annotations

from dataclasses import replace

from ... import assets, catalog
from ... import model as m
from ...diagnostics import did_you_mean
from .. import ast
from .context import Checker, an
from .actions import in_unit
from .groundings import grounding
from .world import JOINT_BOUNDS, LIMIT_BOUNDS, asset_scale, entity, physical, physical_size, surface, xy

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
    _jitter_moved(ck)


def _jitter_moved(ck: Checker) -> None:
    """`jitter` moves an entity in x/y only if it stands on the table in that world: a
    novelty that puts a jittered entity `on` another would be refused at run time."""
    jittered = {j.entity for j in ck.jitter if j and j.prop in ("x", "y")}
    for nov in ck.novelties:
        for c in nov.changes:
            if isinstance(c, m.Move) and c.placement.kind == "on" and c.entity in jittered:
                ck.error(nov.span, f"novelty `{nov.name}` puts `{c.entity}` on `{c.placement.ref}`, "
                                   f"but `{c.entity}` is jittered in x or y",
                         hint=f"jitter `{c.placement.ref}` instead, or move `{c.entity}` with `at`")


def _novelty(ck: Checker, it: ast.NoveltyDecl) -> m.Novelty | None:
    if not ck.declare("novelty", it.name):
        return None
    changes = []
    present = set(ck.entities) | ck.poisoned
    added: dict[str, m.Entity] = {}
    joints: dict[tuple[str, str], m.Joint] = {}  # each changed joint as this novelty's changes so far leave it
    limits: dict[tuple[str, str], m.Span] = {}  # a joint whose limits it moves -> the last such change
    for ch in it.changes:
        if isinstance(ch, ast.SetPropA) and ch.joint is not None:
            c = _joint_change(ck, ch, present, added, joints, limits)
            if c:
                changes.append(c)
        elif isinstance(ch, ast.SetPropA):
            body = ch.entity.value
            if body in ck.poisoned:
                continue  # its declaration was reported
            if body not in present and body not in (m.TABLE, m.ROBOT):
                ck.error(ch.entity.span, f"novelty changes `{body}`, which is not an entity of the scenario",
                         expected=f"an entity, `{m.TABLE}` or `{m.ROBOT}`",
                         hint=did_you_mean(body, [*present, m.TABLE, m.ROBOT]))
                continue
            change = _set(ck, ch, {**ck.entities, **added}, present)
            if change:
                changes.append(change)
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
        elif isinstance(ch, (ast.LocationA, ast.RegionA)):
            place = _place(ck, ch, present)
            if place:
                changes.append(place)
        elif isinstance(ch, ast.ControllerChangeA):
            a = ck.actions.get(ch.action.value)
            if a is None:
                ck.unknown("action", ch.action, ck.actions)
            elif ch.param.value not in {p.name for p in a.controller.params}:
                names = [p.name for p in a.controller.params]
                ck.error(ch.param.span, f"action `{ch.action.value}` has no controller parameter `{ch.param.value}`",
                         expected=", ".join(f"`{n}`" for n in names) or None,
                         hint=did_you_mean(ch.param.value, names) if names else
                         f"its controller (`{a.controller.skill}`) has no parameters to change")
            elif a.controller.spec(ch.param.value).kind != "continuous":
                ck.error(ch.param.span, f"`{ch.param.value}` is discrete; only numeric parameters can be changed")
            elif ch.scale and not 0 < ch.value.value < float("inf"):
                ck.error(ch.value.span, "a factor on a controller parameter must be positive",
                         hint="the world clamps what it executes into the declared range")
            else:
                pin = _pin(ck, ch, a)
                if pin:
                    changes.append(pin)
    for key, span in limits.items():
        _check_limits(ck, joints[key], span)
    _no_rule_in_a_circle(ck, it, changes)
    _no_stack_in_a_circle(ck, it, changes, {**ck.entities, **added})
    _unfixed_without_mass(ck, it, changes, {**ck.entities, **added})
    return m.Novelty(it.name.value, it.description, tuple(changes), it.name.span)


def _no_stack_in_a_circle(ck: Checker, it: ast.NoveltyDecl, changes, entities: dict[str, m.Entity]) -> None:
    """Under the novelty too, no entity stands on itself through others (`a.on = b` with b on a)."""
    # what each entity stands on (an `on` placement names what it is on)
    on = {n: e.placement.ref for n, e in entities.items() if e.placement.kind == "on" and e.placement.ref}
    for c in changes:
        if isinstance(c, m.Move):
            on.pop(c.entity, None)
            if c.placement.kind == "on" and c.placement.ref:
                on[c.entity] = c.placement.ref
    for ch in it.changes:
        if isinstance(ch, ast.SetPropA) and ch.prop.value == "on" and ch.entity.value in on:
            seen = [ch.entity.value]
            while seen[-1] in on and on[seen[-1]] not in seen:
                seen.append(on[seen[-1]])
            if seen[-1] in on:
                ck.error(ch.entity.span, f"under novelty `{it.name.value}`, entity `{seen[0]}` stands on itself through "
                         + " on ".join(seen + [on[seen[-1]]]))
                return


def _pin(ck: Checker, ch: ast.ControllerChangeA, a: m.Action) -> m.ControllerChange | None:
    """`controller A.p = v [unit]` or `*= k`: the value in the spec's own unit, within its range."""
    spec = a.controller.spec(ch.param.value)
    what = f"`{ch.action.value}.{ch.param.value}`"
    if ch.scale:
        return m.ControllerChange(ch.action.value, ch.param.value, ch.value.value, True)
    dimension = catalog.SKILLS[a.controller.skill].params[ch.param.value]
    value = in_unit(ck, ch.value, ch.unit, dimension, what, into=spec.unit)
    if value is None:
        return None
    shown = f"{ch.value.value:g}" + (f" {ch.unit.value}" if ch.unit else "")
    if not spec.lower <= value <= spec.upper:
        ck.error(ch.value.span, f"{shown} is outside the declared range of {what}"
                                + (f" ({value:g} {spec.unit})" if ch.unit and spec.unit else ""),
                 expected=f"a value in [{spec.lower:g}, {spec.upper:g}]{' ' + spec.unit if spec.unit else ''}",
                 hint="a novelty changes how the world executes a controller, within what the controller can do")
        return None
    return m.ControllerChange(ch.action.value, ch.param.value, value, False)


# What a novelty may set on the table and the robot, besides positions (`at`) and sizes: property ->
# (the dimension of its unit, None for a plain number; the bounds, the lowest excluded; their unit).
# The table's friction is bounded as every friction is (`world.physical`).
TABLE_NUMBERS = {"friction": (None, 0.0, 100.0, ""), "height": ("length", 0.0, catalog.WORKSPACE_M, " m")}
ROBOT_NUMBERS = {"grip_force": ("force", 0.0, 100.0, " N"), "grip_speed": ("speed", 0.0, 1.0, " m/s"),
                 "joint_torque": (None, 0.0, 2.0, " (a fraction of the Panda's limits)"),
                 "joint_speed": (None, 0.0, 2.0, " (a fraction of the Panda's limits)")}
assert set(ROBOT_NUMBERS) == set(m.Robot.PROPERTIES) and set(TABLE_NUMBERS) | {"size", "at"} == set(m.TABLE_PROPERTIES)
ENTITY_NUMBERS = {"mass": "mass", "friction": None, "restitution": None, "yaw": "angle"}


def _set(ck: Checker, ch: ast.SetPropA, entities: dict[str, m.Entity], present: set[str]) -> m.Change | None:
    """One `BODY.PROP = VALUE` (or `*= k`) of a novelty, checked: the body is an entity, the
    table or the robot, and what it becomes stays physical."""
    body, prop = ch.entity.value, ch.prop.value
    if body == m.TABLE:
        names = {**TABLE_NUMBERS, "size": None, "at": None}
    elif body == m.ROBOT:
        names = {**ROBOT_NUMBERS, "at": None}
    else:
        e = entities[body]
        dims = dict(e.shape.dims)
        names = {**dict.fromkeys(ENTITY_PROPS), "yaw": None, **dict.fromkeys(dims), "size": None, "at": None, "on": None,
                 "static": None, "color": None}
    if prop not in names:
        what = "the table" if body == m.TABLE else "the robot" if body == m.ROBOT else f"`{body}`"
        ck.error(ch.prop.span, f"`{prop}` is not a property of {what} a novelty can change",
                 expected=", ".join(f"`{p}`" for p in names), hint=did_you_mean(prop, names))
        return None
    what = f"`{body}.{prop}`"
    v = ch.value
    if prop in ("static", "color"):
        return _look_or_fixing(ck, ch, what)
    if body not in (m.TABLE, m.ROBOT) and e.shape.asset and (prop in dims or prop == "size"):
        return _rescale(ck, ch, e)
    if prop in ("at", "on") or (prop == "size" and not ch.scale):
        return _coordinates(ck, ch, entities, present)
    if not isinstance(v, ast.Number):
        ck.error(v[0].span if isinstance(v, tuple) and v else v.span, f"{what} is a number",
                 expected=f"`{body}.{prop} = NUMBER`" + ("" if prop == "yaw" else f" or `{body}.{prop} *= FACTOR`"))
        return None
    if ch.scale:
        if prop == "yaw":
            ck.error(ch.prop.span, "a yaw is set, not scaled", expected=f"`{body}.yaw = ANGLE` (e.g. `45 deg`)")
            return None
        if not 0 < v.value < float("inf"):
            ck.error(v.span, f"a factor on {prop} must be positive")
            return None
    if body == m.TABLE or body == m.ROBOT:
        dimension, lo, hi, unit = (TABLE_NUMBERS if body == m.TABLE else ROBOT_NUMBERS)[prop]
        value = in_unit(ck, v, ch.unit, dimension, what)
        if value is None:
            return None
        after = getattr(ck.table if body == m.TABLE else ck.robot, prop) * value if ch.scale else value
        if prop == "friction":
            ok = physical(ck, v.span, "friction", after, " of the table after the novelty")
        elif not lo < after <= hi:
            ck.error(v.span, f"{what} of {after:g} after the novelty is not physical",
                     expected=f"a value in ({lo:g}, {hi:g}]{unit}")
            ok = False
        else:
            ok = True
        return m.SetProperty(body, prop, value, ch.scale) if ok else None
    if prop in dims or prop == "size":
        value = in_unit(ck, v, ch.unit, "length", what)
        if value is None:
            return None
        after = [(d * value if ch.scale else value) for k, d in dims.items() if prop in (k, "size")]
        if all(physical_size(ck, v.span, a, " after the novelty") for a in after):
            return m.SetProperty(body, prop, value, ch.scale)
        return None
    value = in_unit(ck, v, ch.unit, ENTITY_NUMBERS[prop], what)
    if value is None:
        return None
    if prop == "yaw":
        return m.SetProperty(body, prop, value)
    after = getattr(e, prop) * value if ch.scale else value
    if physical(ck, v.span, prop, after, " after the novelty"):
        return m.SetProperty(body, prop, value, ch.scale)
    return None


def _place(ck: Checker, ch: "ast.LocationA | ast.RegionA", present: set[str]) -> m.SetPlace | None:
    """A location or region of the novelty's world: one of the scenario's moved (a location stays
    a location, a region a region), or a new one whose name nothing else has."""
    name, kind = ch.name.value, "location" if isinstance(ch, ast.LocationA) else "region"
    other = ck.regions if kind == "location" else ck.locations
    if name in other or name in present or name in ck.actions or name in ck.predicates:
        what = ("a region" if name in ck.regions else "a location" if name in ck.locations
                else "an entity" if name in present else "taken")
        ck.error(ch.name.span, f"novelty sets {kind} `{name}`, but that name is {what}",
                 hint=f"a novelty moves a {kind} of the scenario, or adds one under a new name")
        return None
    if kind == "location":
        x, y = xy(ck, ch.coord, ch.span)
        return m.SetPlace(m.Location(name, x, y))
    (x0, y0), (x1, y1) = xy(ck, ch.lo, ch.span), xy(ck, ch.hi, ch.span)
    if x0 >= x1 or y0 >= y1:
        ck.error(ch.span, f"region `{name}` is empty or inverted", hint="write (x0, y0) .. (x1, y1) with x0 < x1, y0 < y1")
        return None
    return m.SetPlace(m.Region(name, x0, y0, x1, y1, surface(ck, ch)))


def _look_or_fixing(ck: Checker, ch: ast.SetPropA, what: str) -> m.SetProperty | None:
    """`E.color = NAME` (what the camera sees) or `E.static = true | false` (fixed in place or
    not), each a word: a colour of the catalog, or true / false."""
    v, prop = ch.value, ch.prop.value
    words = ("true", "false") if prop == "static" else tuple(catalog.COLORS)
    if ch.scale or not isinstance(v, ast.Name) or v.value not in words:
        span = v.span if isinstance(v, (ast.Name, ast.Number)) else (v[0].span if v else ch.prop.span)
        ck.error(span, f"{what} is set to a word", expected=" or ".join(f"`{w}`" for w in words[:12])
                 + (" ..." if len(words) > 12 else ""),
                 hint=did_you_mean(v.value, words) if isinstance(v, ast.Name) else None)
        return None
    value = v.value == "true" if prop == "static" else catalog.COLORS[v.value]
    return m.SetProperty(ch.entity.value, prop, value)


def _unfixed_without_mass(ck: Checker, it: ast.NoveltyDecl, changes, entities: dict[str, m.Entity]) -> None:
    """A body a novelty frees (`static = false`) needs a mass: a static one was declared without any."""
    massed = {ch.entity for ch in changes if isinstance(ch, m.SetProperty) and ch.prop == "mass" and ch.joint is None}
    for ch in changes:
        if (isinstance(ch, m.SetProperty) and ch.prop == "static" and ch.value is False
                and entities[ch.entity].static and ch.entity not in massed):
            ck.error(it.name.span, f"novelty `{it.name.value}` frees `{ch.entity}` (static = false), which was "
                                   f"declared static, without giving it a mass",
                     hint=f"add `{ch.entity}.mass = KG` to the novelty")


def _rescale(ck: Checker, ch: ast.SetPropA, e: m.Entity) -> m.SetProperty | None:
    """`E.size *= k` of an asset: its file loaded and measured again at k times its scale (the collision
    margin in PyBullet's box does not scale with the body), the new shape the change."""
    shape, v = e.shape, ch.value
    if ch.prop.value != "size" or not ch.scale or not isinstance(v, ast.Number):
        ck.error(ch.prop.span, f"`{e.name}` is an asset: its sizes are measured from its file, which is scaled "
                 "only as a whole", expected=f"`{e.name}.size *= FACTOR`")
        return None
    scale = shape.asset.scale * v.value
    if not asset_scale(ck, v.span, scale, " after the novelty"):
        return None
    try:
        asset = assets.rescaled(shape.asset, scale)
    except assets.AssetError as err:
        ck.error(v.span, err.message, expected=err.expected, hint=err.hint)
        return None
    dims = tuple(zip((d for d, _ in shape.dims), asset.extent))
    if all(physical_size(ck, v.span, size, " after the novelty") for _, size in dims) and physical_size(
            ck, v.span, assets.side(asset), " (the largest side of the file's body without PyBullet's margin) after the novelty"):
        return m.SetProperty(e.name, "shape", replace(shape, dims=dims, asset=asset))
    return None


def _coordinates(ck: Checker, ch: ast.SetPropA, entities: dict[str, m.Entity], present: set[str]) -> m.Change | None:
    """`at`, `on` and `size` given as coordinates or a name: where a body stands, or all sizes at once."""
    body, prop, v = ch.entity.value, ch.prop.value, ch.value
    what = f"`{body}.{prop}`"
    if prop == "on":
        if not isinstance(v, ast.Name):
            ck.error(_value_span(v), f"{what} is the entity it stands on", expected=f"`{body}.on = ENTITY`")
        elif v.value == body:
            ck.error(v.span, f"entity `{body}` cannot stand on itself")
        elif v.value not in present:
            ck.unknown("entity", v, present)
        else:
            return m.Move(body, m.Placement("on", v.value))
        return None
    if prop == "at" and isinstance(v, ast.Name) and body not in (m.TABLE, m.ROBOT):
        if v.value not in ck.locations:
            ck.unknown("location", v, ck.locations)
            return None
        return m.Move(body, m.Placement("location", v.value))
    if not isinstance(v, tuple):
        if prop == "size":
            dims = ("sx", "sy") if body == m.TABLE else [k for k, _ in entities[body].shape.dims]
            want = f"`{body}.size = ({', '.join(d.upper() for d in dims)})` or `{body}.size *= FACTOR`"
        else:
            want = "`(x, y)`" + (" or a location" if body not in (m.TABLE, m.ROBOT) else "")
        ck.error(_value_span(v), f"{what} is {'a size' if prop == 'size' else 'a position'}", expected=want)
        return None
    if prop == "at":
        x, y = xy(ck, v, ch.prop.span)
        if len(v) != 2:
            return None
        if body in (m.TABLE, m.ROBOT):
            return m.SetProperty(body, "at", (x, y))
        return m.Move(body, m.Placement("xy", x=x, y=y))
    if body == m.TABLE:  # the table's size: (sx, sy), positive, within the workspace
        sx, sy = xy(ck, v, ch.prop.span, "the table's size has 2 values (sx, sy)")
        if len(v) == 2 and min(sx, sy) <= 0:
            ck.error(v[0].span, "the table's size must be positive")
            return None
        return m.SetProperty(body, "size", (sx, sy)) if len(v) == 2 else None
    dims = [k for k, _ in entities[body].shape.dims]
    if len(v) != len(dims):
        ck.error(v[0].span if v else ch.prop.span, f"`{body}` has {len(dims)} size{'s' if len(dims) != 1 else ''} "
                 f"({', '.join(dims)}), not {len(v)}")
        return None
    if all(physical_size(ck, n.span, n.value) for n in v):
        return m.SetProperty(body, "size", tuple(n.value for n in v))
    return None


def _value_span(v) -> m.Span:
    return v[0].span if isinstance(v, tuple) else v.span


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


def _joint_change(ck: Checker, ch: ast.SetPropA, present, added: dict[str, m.Entity],
                  joints: dict[tuple[str, str], m.Joint], limits: dict[tuple[str, str], m.Span]) -> m.SetProperty | None:
    """`drawer1.slide.friction = 30`: a joint the entity (declared, or added by this novelty before)
    has, a property a novelty may change, and a mechanism that stays physical (the bounds of a
    declared joint).  Changes apply in order to the joint as the novelty's earlier ones left it
    (`joints`), as `Model.world` applies them; its limits are checked once all are in
    (`_check_limits`), so `lower` and `upper` can move together."""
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
    key = (e.name, ch.joint.value)
    j = m.changed(joints.get(key) or e.joint(ch.joint.value), change)
    if ch.prop.value in ("lower", "upper"):
        limits[key] = ch.value.span
    elif not 0.0 <= getattr(j, ch.prop.value) <= JOINT_BOUNDS[ch.prop.value]:
        unit = catalog.JOINT_DIMENSIONS[j.kind][ch.prop.value][1]
        value = getattr(j, ch.prop.value)
        ck.error(ch.value.span, f"{ch.prop.value} of {value:g} {unit} after the novelty is not physical",
                 expected=f"a value in [0, {JOINT_BOUNDS[ch.prop.value]:g}] {unit} (SI units)")
        return None
    joints[key] = j
    return change


def _check_limits(ck: Checker, j: m.Joint, span: m.Span) -> None:
    """The limits of joint `j` after all of a novelty's changes (reported at the last that moved one)."""
    bound = LIMIT_BOUNDS[j.kind]
    if not (-bound <= j.lower <= 0.0 <= j.upper <= bound and j.lower < j.upper):
        ck.error(span, f"after the novelty, joint `{j.name}` would have limits [{j.lower:g}, {j.upper:g}]",
                 expected=f"lower <= 0 <= upper, lower < upper, within ±{bound:g} "
                          f"{catalog.JOINT_DIMENSIONS[j.kind]['limits'][1]} (SI units)")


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
    # what jitter would refuse at run time is refused here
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
