"""Phases: the world of a scenario -- places, entities, then robot, table, init and goal.

Places and entities are checked before groundings, which may name them; an
entity may stand on one declared after it, so all are declared first and
placement cycles are looked for once all are known.  An entity declared with
errors is "poisoned": already reported, so a later use of it is not reported
as unknown again.  The robot, table and problem come after the actions.
Entities are also checked here for the novelties that add them.
"""

from __future__ import annotations

from ... import assets, catalog
from ... import model as m
from ...diagnostics import did_you_mean
from .. import ast
from .actions import in_unit, literal
from .context import Checker, an
from .types import known_type

# Hard bounds that keep the simulation physical: beyond them PyBullet's state turns NaN,
# or a skill's inverse kinematics chases a target it never reaches.
PROPERTY_BOUNDS = {"mass": (0.0, 1000.0, "kg"), "friction": (0.0, 100.0, ""), "restitution": (0.0, 1.0, "")}
SIZE_BOUNDS_M = (0.001, 2.0)  # an entity's every dimension: from a coin's thickness to more than the arm spans
ROBOTS = ("panda",)


def check_places(ck: Checker) -> None:
    for it in ck.world_items:
        if isinstance(it, ast.LocationA):
            _location(ck, it)
        elif isinstance(it, ast.RegionA):
            _region(ck, it)


def check_entities(ck: Checker) -> None:
    entity_decls = [it for it in ck.world_items if isinstance(it, ast.EntityDecl)]
    for it in entity_decls:
        if ck.declare("entity", it.name):
            ck.entities[it.name.value] = None  # placeholder so placements may refer forward
    for it in entity_decls:
        if it.name.value in ck.entities and ck.entities[it.name.value] is None:
            ck.entities[it.name.value] = entity(ck, it)
    ck.poisoned |= {k for k, v in ck.entities.items() if v is None}
    ck.entities = {k: v for k, v in ck.entities.items() if v is not None}
    _placement_cycles(ck)


def check_problem(ck: Checker) -> None:
    """The robot, the table, the initial facts and the one goal."""
    for it in ck.world_items:
        if isinstance(it, ast.RobotA):
            ck.robot = _robot(ck, it)
        elif isinstance(it, ast.TableA):
            ck.table = _table(ck, it)
        elif isinstance(it, ast.InitDecl):
            ck.init.extend(_fact(ck, f) for f in it.facts)
        elif isinstance(it, ast.GoalDecl):
            if ck.goal is not None:
                ck.error(it.literals[0].predicate.span, "a scenario has one goal", hint="join the goals with `and`")
            ck.goal = tuple(literal(ck, lit, {}, "goal") for lit in it.literals)
    header = ck.header
    if ck.is_scenario and ck.goal is None and ck.main.file not in ck.broken:
        ck.error(header.name.span, f"scenario `{header.name.value}` has no goal",
                 expected="a `goal` item, e.g. `goal cooking(cup)`")


def _location(ck: Checker, it: ast.LocationA) -> None:
    if it.name.value in ck.regions:
        ck.error(it.name.span, f"`{it.name.value}` is already a region")
    elif ck.declare("object", it.name):
        x, y = xy(ck, it.coord, it.span)
        ck.locations[it.name.value] = m.Location(it.name.value, x, y)


def _region(ck: Checker, it: ast.RegionA) -> None:
    if it.name.value in ck.locations:
        ck.error(it.name.span, f"`{it.name.value}` is already a location")
    elif ck.declare("region", it.name):
        (x0, y0), (x1, y1) = xy(ck, it.lo, it.span), xy(ck, it.hi, it.span)
        if len(it.lo) == len(it.hi) == 2 and (x0 >= x1 or y0 >= y1):
            ck.error(it.span, f"region `{it.name.value}` is empty or inverted", hint="write (x0, y0) .. (x1, y1) with x0 < x1, y0 < y1")
        ck.regions[it.name.value] = m.Region(it.name.value, x0, y0, x1, y1, surface(ck, it))


def surface(ck: Checker, it: ast.RegionA) -> float | None:
    """A region's own surface friction (None: the table's), held to the bounds of any friction."""
    if it.friction is None or not physical(ck, it.friction.span, "friction", it.friction.value, f" of region `{it.name.value}`"):
        return None
    return float(it.friction.value)


def entity(ck: Checker, it: ast.EntityDecl, extra_names=()) -> m.Entity | None:
    if it.name.value in ck.locations:
        ck.error(it.name.span, f"`{it.name.value}` is already a location")
    elif it.name.value in ck.regions:
        ck.error(it.name.span, f"`{it.name.value}` is already a region")
    ok = True
    if it.type.value == m.LOCATION_TYPE:
        ck.error(it.type.span, "an entity cannot have the type `location`", hint="declare places with `location NAME = (x, y)`")
        ok = False
    elif not known_type(ck, it.type, allow_location=False):
        ok = False
    shape = _shape(ck, it.shape)
    kw: dict = {}
    placement = None
    joint_decls = []
    for prop in it.props:
        key = prop.key
        if key == "joint":
            joint_decls.append(prop.value)
            continue
        if key in ("at_location", "at_xy", "on"):
            if placement is not None:
                ck.error(prop.span, f"entity `{it.name.value}` is placed twice")
            if key == "at_location":
                if prop.value.value not in ck.locations:
                    ck.unknown("location", prop.value, ck.locations)
                placement = m.Placement("location", prop.value.value)
            elif key == "at_xy":
                x, y = xy(ck, prop.value, prop.span)
                placement = m.Placement("xy", x=x, y=y)
            else:
                target = prop.value.value
                if target == it.name.value:
                    ck.error(prop.value.span, f"entity `{target}` cannot stand on itself")
                elif target not in ck.entities and target not in extra_names:
                    ck.unknown("entity", prop.value, ck.entities)
                placement = m.Placement("on", target)
            continue
        name = {"color_name": "color", "color_rgb": "color"}.get(key, key)
        if name in kw:
            ck.error(prop.span, f"`{name}` of entity `{it.name.value}` given twice")
        if key == "static":
            kw["static"] = True
        elif key == "yaw":
            yaw = in_unit(ck, prop.value, prop.unit, "angle", "a yaw")
            if yaw is not None:
                kw["yaw"] = yaw
        elif key == "color_name":
            if prop.value.value not in catalog.COLORS:
                ck.unknown("colour", prop.value, catalog.COLORS, listed=True)
            else:
                kw["color"] = catalog.COLORS[prop.value.value]
        elif key == "color_rgb":
            vals = [n.value for n in prop.value]
            if len(vals) not in (3, 4) or not all(0 <= v <= 1 for v in vals):
                ck.error(prop.span, "a colour is (r, g, b) or (r, g, b, a) with values in [0, 1]")
            else:
                kw["color"] = tuple(vals) + ((1.0,) if len(vals) == 3 else ())
        else:
            v = prop.value.value
            if physical(ck, prop.value.span, key, v):
                kw[key] = v
    if placement is None:
        ck.error(it.name.span, f"entity `{it.name.value}` has no place",
                 expected="`at LOCATION`, `at (x, y)` or `on ENTITY`")
        ok = False
    if shape is None:
        return None
    joints = _joints(ck, it.name.value, shape, joint_decls)
    if not ok or joints is None:
        return None
    return m.Entity(it.name.value, it.type.value, shape, placement, span=it.name.span, joints=joints, **kw)


def _shape(ck: Checker, s: ast.ShapeA) -> m.Shape | None:
    kind = s.kind.value
    if kind not in catalog.SHAPES:
        ck.unknown("shape", s.kind, catalog.SHAPES, listed=True)
        return None
    if catalog.SHAPES[kind].file or s.file is not None:
        return _file_shape(ck, s)
    names = catalog.SHAPES[kind].dims
    if not s.args and catalog.SHAPES[kind].defaults:  # a mechanism of its usual size
        return m.Shape(kind, tuple(zip(names, catalog.SHAPES[kind].defaults)))
    if len(s.args) != len(names):
        ck.error(s.kind.span, f"shape `{kind}` takes {len(names)} size{'s' if len(names) != 1 else ''} "
                 f"({', '.join(names)}), not {len(s.args)}")
        return None
    dims = []
    for (key, num), want in zip(s.args, names):
        if key is not None and key.value != want:
            ck.error(key.span, f"shape `{kind}` has no size `{key.value}` here", expected=f"`{want}`",
                     hint=f"sizes of `{kind}` come in the order {', '.join(names)}")
            return None
        if not physical_size(ck, num.span, num.value):
            return None
        dims.append((want, num.value))
    return m.Shape(kind, tuple(dims))


def _file_shape(ck: Checker, s: ast.ShapeA) -> m.Shape | None:
    """`asset("FILE", scale=S)`: the file found where assets are looked for, loaded in PyBullet, its box
    measured (the sizes of the shape, each within the bounds of any entity's)."""
    kind = s.kind.value
    example = f'`{kind}("duck_vhacd.urdf")` or `{kind}("wedge.obj", scale=0.5)`'
    if not catalog.SHAPES[kind].file:
        ck.error(s.file.span, f"shape `{kind}` takes sizes, not a file",
                 hint="only " + ", ".join(f"`{k}`" for k, v in catalog.SHAPES.items() if v.file) + " reads a file")
        return None
    if s.file is None:
        ck.error(s.kind.span, f"shape `{kind}` is read from a file", expected=f"the file in quotes: {example}")
        return None
    scale = 1.0
    for i, (key, num) in enumerate(s.args):
        if i > 0 or key is not None and key.value != catalog.ASSET_SCALE:
            ck.error(key.span if key is not None else num.span, f"shape `{kind}` takes a file and a `scale`",
                     expected=example)
            return None
        scale = num.value
    if s.args and not asset_scale(ck, s.args[0][1].span, scale):
        return None
    try:
        asset = assets.find(s.file.value, scale, ck.asset_dirs)
    except assets.AssetError as e:
        ck.error(s.file.span, e.message, expected=e.expected, hint=e.hint)
        return None
    dims = tuple(zip(catalog.SHAPES[kind].dims, asset.extent))
    for name, size in dims:
        if not physical_size(ck, s.file.span, size, f" (the box of `{s.file.value}` along {name[1]}, at scale {scale:g})"):
            return None
    if not physical_size(ck, s.file.span, assets.side(asset),
                         f" (the largest side of `{s.file.value}` without PyBullet's margin, at scale {scale:g})"):
        return None
    return m.Shape(kind, dims, asset)


def asset_scale(ck: Checker, span: m.Span, scale: float, what: str = "") -> bool:
    """Is `scale` a factor an asset's body may be scaled by (`assets.SCALE_RANGE`)?  An error if not."""
    lo, hi = assets.SCALE_RANGE
    if lo <= scale <= hi:
        return True
    ck.error(span, f"a scale of {scale:g}{what} is not physical", expected=f"a factor in [{lo:g}, {hi:g}]",
             hint="0.001 turns a mesh modelled in millimetres into metres")
    return False


# Hard bounds of a joint's properties (SI), beyond which a mechanism is not physical
# or the solver's motors blow up; limits within a metre or a full turn either way.
JOINT_BOUNDS = {"friction": 1000.0, "damping": 1000.0, "spring": 10000.0, "detent": 1000.0}
LIMIT_BOUNDS = {"prismatic": 1.0, "revolute": 2 * 3.141592653589793}


def _joints(ck: Checker, entity: str, shape: m.Shape, decls: list[ast.JointA]) -> tuple[m.Joint, ...] | None:
    """The entity's joints: its shape's, with what each `joint NAME { ... }` declares."""
    defs = {j.name: j for j in catalog.SHAPES[shape.kind].joints}
    written: dict[str, ast.JointA] = {}
    ok = True
    for decl in decls:
        name = decl.name.value
        if name not in defs:
            listed = ", ".join(f"`{j}`" for j in defs)
            ck.error(decl.name.span, f"{an(f'`{shape.kind}`')} has no joint `{name}`",
                     expected=f"one of its joints: {listed}" if defs else f"no joint: {an(f'`{shape.kind}`')} is rigid",
                     hint=did_you_mean(name, defs))
            ok = False
        elif name in written:
            ck.error(decl.name.span, f"joint `{name}` of entity `{entity}` is declared twice")
            ok = False
        else:
            written[name] = decl
    out = []
    for name, d in defs.items():
        joint = _joint(ck, d, written[name]) if name in written else m.Joint(
            d.name, d.kind, d.axes[0], d.lower, d.upper, d.friction, d.damping, d.spring, d.detent)
        ok = ok and joint is not None
        out.append(joint)
    return tuple(out) if ok else None


def _joint(ck: Checker, d: catalog.JointDef, decl: ast.JointA) -> m.Joint | None:
    values = {"axis": d.axes[0], "lower": d.lower, "upper": d.upper, "friction": d.friction,
              "damping": d.damping, "spring": d.spring, "detent": d.detent}
    seen: set[str] = set()
    ok = True
    dims = catalog.JOINT_DIMENSIONS[d.kind]
    for prop in decl.props:
        key = prop.key
        if key in seen:
            ck.error(prop.span, f"`{key}` of joint `{d.name}` given twice")
            ok = False
            continue
        seen.add(key)
        if key in catalog.JOINT_KINDS:
            if key != d.kind:
                ck.error(prop.span, f"joint `{d.name}` is {d.kind}, not {key}",
                         hint=f"`{d.name}` {d.doc}" if d.doc else None)
                ok = False
        elif key == "axis":
            axis = prop.values[0].value
            if axis not in d.axes:
                how = "turn about" if d.kind == "revolute" else "slide along"
                ck.error(prop.values[0].span, f"joint `{d.name}` cannot {how} axis `{axis}`",
                         expected=" or ".join(f"`{a}`" for a in d.axes), hint=did_you_mean(axis, d.axes))
                ok = False
            else:
                values["axis"] = axis
        else:
            got = [_joint_value(ck, d, key, n, prop.unit) for n in prop.values]
            if any(v is None for v in got):
                ok = False
            elif key == "limits":
                lo, hi = got
                bound = LIMIT_BOUNDS[d.kind]
                unit = dims["limits"][1]
                if not -bound <= lo < hi <= bound:
                    ck.error(prop.span, f"limits [{lo:g}, {hi:g}] {unit} of joint `{d.name}` are "
                             + ("inverted or empty" if lo >= hi else "not physical"),
                             expected=f"lower < upper, within ±{bound:g} {unit}",
                             hint="give the unit, e.g. `limits [0, 90] deg`"
                             if d.kind == "revolute" and prop.unit is None else None)
                    ok = False
                elif not lo <= 0.0 <= hi:
                    ck.error(prop.span, f"limits [{lo:g}, {hi:g}] {unit} of joint `{d.name}` leave out its rest "
                             "position 0", hint="a joint starts at rest (0), so its range must include it")
                    ok = False
                else:
                    values["lower"], values["upper"] = lo, hi
            else:
                values[key] = got[0]
    return m.Joint(d.name, d.kind, **values) if ok else None


def _joint_value(ck: Checker, d: catalog.JointDef, key: str, num: ast.Number, unit: ast.Name | None) -> float | None:
    """A joint property's number in SI, its unit checked against what the property measures."""
    dimension, si = catalog.JOINT_DIMENSIONS[d.kind][key]
    factor = 1.0
    if unit is not None:
        if unit.value not in catalog.UNITS or catalog.UNITS[unit.value][1] != dimension:
            fits = [u for u, (_, dim) in catalog.UNITS.items() if dim == dimension]
            ck.error(unit.span, f"`{unit.value}` is not a unit of {key} for a {d.kind} joint "
                     f"({dimension.replace('_', ' ')})", expected=" or ".join(f"`{u}`" for u in fits),
                     hint=did_you_mean(unit.value, fits))
            return None
        factor = catalog.UNITS[unit.value][0]
    value = num.value * factor
    if key != "limits" and not 0.0 <= value <= JOINT_BOUNDS[key]:
        ck.error(num.span, f"{key} of {value:g} {si} for joint `{d.name}` is not physical",
                 expected=f"a value in [0, {JOINT_BOUNDS[key]:g}] {si}")
        return None
    return value


def _placement_cycles(ck: Checker) -> None:
    for name, e in ck.entities.items():
        seen, cur = [name], e
        while cur is not None and cur.placement.kind == "on":
            nxt = cur.placement.ref
            if nxt in seen:
                ck.error(e.span, f"entity `{name}` stands on itself through " + " on ".join(seen + [nxt]))
                break
            seen.append(nxt)
            cur = ck.entities.get(nxt)


def _robot(ck: Checker, it: ast.RobotA) -> m.Robot:
    if it.name.value not in ROBOTS:
        ck.error(it.name.span, f"unknown robot `{it.name.value}`", expected=" or ".join(f"`{r}`" for r in ROBOTS),
                 hint=did_you_mean(it.name.value, ROBOTS))
    x, y = xy(ck, it.at, it.name.span) if it.at else (0.0, 0.0)
    return m.Robot(it.name.value, x, y)


def _table(ck: Checker, it: ast.TableA) -> m.Table:
    t = m.Table()
    values = {}
    for key, nums, span in it.props:
        if key in values:
            ck.error(span, f"table `{key}` given twice")
        if key == "size" and len(nums) == 2 and min(n.value for n in nums) <= 0:
            ck.error(span, "the table's size must be positive")
        elif key in ("at", "size"):  # a size, like a position, within the workspace
            values[key] = xy(ck, nums, span, "the table's size has 2 values (sx, sy)" if key == "size"
                             else "a position has 2 coordinates (x, y)")
        else:
            values[key] = nums[0].value
            if key == "height" and not 0 < values[key] <= catalog.WORKSPACE_M:
                ck.error(span, "the table's height must be positive" if values[key] <= 0 else
                         f"a table {values[key]:g} m high is outside the workspace ({catalog.WORKSPACE_M:g} m)")
            elif key == "friction":
                physical(ck, span, "friction", values[key], " of the table")
    x, y = values.get("at", (t.x, t.y))
    sx, sy = values.get("size", (t.sx, t.sy))
    return m.Table(x, y, sx, sy, values.get("height", t.height), values.get("friction", t.friction))


def _fact(ck: Checker, lit: ast.LiteralA) -> m.Fact | None:
    checked = literal(ck, lit, {}, "init")
    return m.Fact(checked.predicate, checked.args) if checked else None


def xy(ck: Checker, coord: tuple[ast.Number, ...], span: m.Span, what: str = "a position has 2 coordinates (x, y)") -> tuple[float, float]:
    if len(coord) != 2:
        ck.error(coord[0].span if coord else span, f"{what}, not {len(coord)}")
        return 0.0, 0.0
    for c in coord:
        if not abs(c.value) <= catalog.WORKSPACE_M:
            ck.error(c.span, f"{c.value:g} m is outside the workspace",
                     expected=f"a coordinate within ±{catalog.WORKSPACE_M:g} m (the arm reaches 0.8 m)")
            return 0.0, 0.0
    return coord[0].value, coord[1].value


def physical_size(ck: Checker, span: m.Span, value: float, what: str = "") -> bool:
    """Is `value` (m) a physical size of an entity?  An error if not."""
    lo, hi = SIZE_BOUNDS_M
    if value <= 0:
        ck.error(span, f"sizes must be positive (m){what}")
    elif not lo <= value <= hi:
        ck.error(span, f"a size of {value:g} m{what} is not physical", expected=f"a size in [{lo:g}, {hi:g}] m")
    else:
        return True
    return False


def physical(ck: Checker, span: m.Span, key: str, value: float, what: str = "") -> bool:
    """Is `value` a physical `key` (mass, friction, restitution)?  An error if not."""
    lo, hi, unit = PROPERTY_BOUNDS[key]
    if key == "mass" and not value > lo:
        ck.error(span, f"mass{what} must be positive (kg)", hint="a body that must not move is `static`")
    elif not lo <= value <= hi:
        ck.error(span, f"{key} of {value:g}{what} is not physical", expected=f"a value in [{lo:g}, {hi:g}]{' ' + unit if unit else ''}")
    else:
        return True
    return False
