"""The resolved, immutable model of a scenario: the one source of truth.

`lang.check` builds a `Model` from the AST; everything downstream (PDDL
emission, the PyBullet scene, the agent) reads only this.  Names are already
resolved and checked here, so consumers never re-validate.

Two views of one scenario matter:
  * the *agent's* model: the original domain, groundings and problem;
  * the *world's* model: the same with a novelty applied (`Model.world`).
The agent never sees the second one; the simulator builds its scene from it.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Iterator, Union

ROOT_TYPE = "object"
LOCATION_TYPE = "location"


@dataclass(frozen=True)
class Span:
    """Where a construct came from, for diagnostics and provenance."""

    file: str
    line: int
    col: int


# --------------------------------------------------------------------------
# Types and predicates


@dataclass(frozen=True)
class TypeDef:
    name: str
    parent: str  # ROOT_TYPE for top-level types


@dataclass(frozen=True)
class Param:
    """A typed parameter of a predicate, action or quantifier."""

    name: str
    type: str


# Grounding terms: a variable bound by a parameter/quantifier, a named constant
# (entity, location or region), a number, or the robot itself.
@dataclass(frozen=True)
class Var:
    name: str


@dataclass(frozen=True)
class Const:
    name: str


@dataclass(frozen=True)
class Num:
    value: float


@dataclass(frozen=True)
class Str:
    """A word argument of a relation, e.g. a joint name."""

    value: str


Term = Union[Var, Const, Num, Str]


# Grounding formulas: what a predicate means in the simulated world.
@dataclass(frozen=True)
class GTrue:
    pass


@dataclass(frozen=True)
class GFalse:
    pass


@dataclass(frozen=True)
class GRel:
    """A built-in relation of the language (see `relations.RELATIONS`)."""

    name: str
    args: tuple[Term, ...]


@dataclass(frozen=True)
class GCompare:
    """A built-in measure compared to a number, e.g. `joint(b, plunger) >= 0.004`."""

    measure: str
    args: tuple[Term, ...]
    op: str  # one of < <= > >=
    value: float


@dataclass(frozen=True)
class GPred:
    """A use of another predicate inside a grounding."""

    name: str
    args: tuple[Term, ...]


@dataclass(frozen=True)
class GNot:
    body: "Grounding"


@dataclass(frozen=True)
class GAnd:
    items: tuple["Grounding", ...]


@dataclass(frozen=True)
class GOr:
    items: tuple["Grounding", ...]


@dataclass(frozen=True)
class GExists:
    var: Param
    body: "Grounding"


@dataclass(frozen=True)
class GForall:
    var: Param
    body: "Grounding"


@dataclass(frozen=True)
class GLatched:
    """True from the first moment its body held, within an episode."""

    body: "Grounding"


Grounding = Union[GTrue, GFalse, GRel, GCompare, GPred, GNot, GAnd, GOr, GExists, GForall, GLatched]


# Evaluations per observation `check` accepts (`Model.evaluations`): a few
# seconds of the evaluator's time (about 3 us each), which a run spends after
# every action.  The paper's scenarios need fewer than 100.
MAX_EVALUATIONS = 1_000_000


def children(g: Grounding) -> tuple[Grounding, ...]:
    """The sub-formulas of a grounding node, in order; atoms and constants have none."""
    if isinstance(g, (GAnd, GOr)):
        return g.items
    if isinstance(g, (GNot, GLatched, GExists, GForall)):
        return (g.body,)
    return ()


def walk(g, children=children) -> Iterator:
    """Every node of a formula, `g` first, depth-first in source order.

    For code that only visits nodes (collects names, finds latches); code
    that gives each kind its meaning, like `ground`'s evaluator, dispatches
    on the type itself.  `children` says how to step into a node: the
    default is for `Grounding`s, `lang.ast.children` for the scenario AST's
    grounding nodes.
    """
    stack = [g]
    while stack:
        node = stack.pop()
        yield node
        stack.extend(reversed(children(node)))


@dataclass(frozen=True)
class Predicate:
    name: str
    params: tuple[Param, ...]
    grounding: Grounding
    span: Span | None = None


# --------------------------------------------------------------------------
# Actions and controllers


@dataclass(frozen=True)
class Literal:
    """A (possibly negated) atom over parameter names or constants."""

    predicate: str
    args: tuple[str, ...]
    positive: bool = True


@dataclass(frozen=True)
class ParamSpec:
    """One controller parameter: a default and a range (the paper's *p, p_, p-bar)."""

    name: str
    kind: str  # "continuous" | "discrete"
    default: float | str
    lower: float | None = None
    upper: float | None = None
    unit: str | None = None
    choices: tuple[str, ...] = ()


@dataclass(frozen=True)
class Controller:
    """The sub-symbolic side of an action: a skill and its parameter specs (m_i).

    `roles` binds each of the skill's roles (e.g. push's `target`) to one of the
    action's parameters, so a skill knows which argument is which.
    """

    skill: str
    roles: tuple[tuple[str, str], ...] = ()
    params: tuple[ParamSpec, ...] = ()

    def spec(self, name: str) -> ParamSpec:
        for p in self.params:
            if p.name == name:
                return p
        raise KeyError(name)

    def defaults(self) -> dict[str, float | str]:
        return {p.name: p.default for p in self.params}


@dataclass(frozen=True)
class Action:
    name: str
    params: tuple[Param, ...]
    pre: tuple[Literal, ...]
    eff: tuple[Literal, ...]
    controller: Controller
    span: Span | None = None

    @property
    def parameterisable(self) -> bool:
        return bool(self.controller.params)


# --------------------------------------------------------------------------
# The world: robot, locations, regions, entities


@dataclass(frozen=True)
class Location:
    name: str
    x: float
    y: float


@dataclass(frozen=True)
class Region:
    """An axis-aligned rectangle on the table, for `inside(o, region)`; with a `friction`, also a
    patch of the table top with that surface friction (an icy spot), where it lies on the table."""

    name: str
    x0: float
    y0: float
    x1: float
    y1: float
    friction: float | None = None  # None: the table's own surface


@dataclass(frozen=True)
class Asset:
    """The file an `asset` shape's body comes from, as `cpsdsl check` found and measured it.

    `extent` and `offset` are PyBullet's box of the body loaded at `scale`: its size, and its
    centre relative to the point the body is loaded at (a URDF's base frame is rarely the
    centre of its box).  The path is where the file lay, not what it is: the digest of a
    scenario takes `sha256` instead, so a moved file replays and a changed one does not."""

    file: str  # as the scenario writes it
    path: str = field(compare=False)  # absolute, where it was found
    sha256: str = ""  # of the file and the meshes it names
    scale: float = 1.0
    extent: tuple[float, float, float] = (0.0, 0.0, 0.0)
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Shape:
    """Geometry of an entity; dims in metres.

    kinds: box (sx, sy, sz), cylinder (r, h), plate (sx, sy) -- a thin static
    box --, the mechanisms of `catalog.SHAPES`: button (s), drawer, door,
    lever, knob, whose joints the entity carries (`Entity.joints`), and an
    asset read from a file, whose dims (sx, sy, sz) are its measured box.
    """

    kind: str
    dims: tuple[tuple[str, float], ...]
    asset: Asset | None = None

    def dim(self, name: str) -> float:
        return dict(self.dims)[name]


@dataclass(frozen=True)
class Joint:
    """A joint of an articulated entity, resolved: the shape's defaults with what the text declares.

    SI throughout (m or rad; N or Nm; N/m or Nm/rad; Ns/m or Nms/rad), see
    `catalog.JointDef` for what each property means."""

    name: str
    kind: str  # "revolute" | "prismatic"
    axis: str  # "x" | "y" | "z", in the mechanism's frame
    lower: float
    upper: float
    friction: float = 0.0
    damping: float = 0.0
    spring: float = 0.0
    detent: float = 0.0

    # properties a novelty may assign or scale (`drawer1.slide.friction = 30`)
    PROPERTIES = ("lower", "upper", "friction", "damping", "spring", "detent")


@dataclass(frozen=True)
class Placement:
    """Where an entity starts: at a named location, at coordinates, or on another entity."""

    kind: str  # "location" | "xy" | "on"
    ref: str | None = None
    x: float | None = None
    y: float | None = None


@dataclass(frozen=True)
class Entity:
    name: str
    type: str
    shape: Shape
    placement: Placement
    mass: float = 0.1
    friction: float = 0.5
    restitution: float = 0.0
    color: tuple[float, float, float, float] = (0.7, 0.7, 0.7, 1.0)
    static: bool = False
    span: Span | None = None
    joints: tuple[Joint, ...] = ()
    yaw: float = 0.0  # rad, about the vertical through the body's centre

    # physical properties a novelty may assign or scale (besides pose and size: `Model.world`)
    PROPERTIES = ("mass", "friction", "restitution")

    def joint(self, name: str) -> Joint:
        return _by_name(self.joints, name)


@dataclass(frozen=True)
class Robot:
    """The arm, where its base stands, and the limits a novelty may change."""

    name: str  # e.g. "panda"
    x: float = 0.0
    y: float = 0.0
    z: float | None = None  # height of the base; None: on a pedestal level with the table top
    grip_force: float = 20.0  # N per finger (the Panda URDF's effort limit; PHYSICS-NOTES: held at 20 N)
    grip_speed: float = 0.05  # m/s the fingers close at (at the URDF's 0.2 the pads slam a light cover away)
    joint_torque: float = 1.0  # the arm's joint torque limits, as a fraction of the URDF's (87 / 12 Nm)
    joint_speed: float = 1.0  # the arm's joint speed limits, as a fraction of the URDF's (2.175 / 2.61 rad/s)

    PROPERTIES = ("grip_force", "grip_speed", "joint_torque", "joint_speed")


@dataclass(frozen=True)
class Table:
    """The static table top the scene stands on."""

    x: float = 0.55
    y: float = 0.0
    sx: float = 0.9
    sy: float = 0.9
    height: float = 0.625
    friction: float = 0.5


# --------------------------------------------------------------------------
# Problem and novelties


@dataclass(frozen=True)
class Fact:
    predicate: str
    args: tuple[str, ...]


@dataclass(frozen=True)
class Problem:
    init: tuple[Fact, ...]  # declared extra facts (the rest is observed)
    goal: tuple[Literal, ...]


@dataclass(frozen=True)
class SetProperty:
    """`entity.prop = value` or `*= value`: `entity` names an entity, `table` or `robot`;
    the value is a number, or a tuple for a position (`at`) or all sizes (`size`); or a
    property of one of an entity's joints: `drawer1.slide.friction *= 20`; or, for an
    asset scaled by a novelty, its whole new `shape` (measured again from its file)."""

    entity: str
    prop: str
    value: "float | tuple[float, ...] | Shape"
    scale: bool = False  # True for `*=`
    joint: str | None = None


@dataclass(frozen=True)
class Move:
    """An entity starts elsewhere: at a location or coordinates, or on another entity."""

    entity: str
    placement: Placement


@dataclass(frozen=True)
class AddEntity:
    entity: Entity


@dataclass(frozen=True)
class RemoveEntity:
    name: str


@dataclass(frozen=True)
class Redefine:
    """A hidden rule of the world: a predicate's grounding replaced."""

    predicate: str
    grounding: Grounding


@dataclass(frozen=True)
class ControllerChange:
    """The world executes a skill parameter differently from what is commanded:
    `= v` pins it, `*= k` scales it (a miscalibrated or weakened controller)."""

    action: str
    param: str
    value: float
    scale: bool = False


@dataclass(frozen=True)
class SetPlace:
    """A named place of the world moved, or a new one added: `location loc_b = (x, y)` or
    `region tray = (x0, y0) .. (x1, y1)` inside a novelty (the robot knows the original ones).
    A moved location is a mark painted elsewhere: what stood at it stays where it stood."""

    place: "Location | Region"


Change = Union[SetProperty, Move, AddEntity, RemoveEntity, Redefine, ControllerChange, SetPlace]


@dataclass(frozen=True)
class Novelty:
    name: str
    description: str
    changes: tuple[Change, ...]
    span: Span | None = None


@dataclass(frozen=True)
class Jitter:
    """Optional seeded perturbations of the initial world (per trial)."""

    entity: str
    prop: str  # "x", "y", "mass", "friction"
    amount: float  # +- absolute for x/y (m), relative for mass/friction


# --------------------------------------------------------------------------
# The model


@dataclass(frozen=True)
class Model:
    name: str
    domain: str
    types: tuple[TypeDef, ...]
    predicates: tuple[Predicate, ...]
    actions: tuple[Action, ...]
    robot: Robot
    table: Table
    locations: tuple[Location, ...]
    regions: tuple[Region, ...]
    entities: tuple[Entity, ...]
    problem: Problem
    novelties: tuple[Novelty, ...] = ()
    jitter: tuple[Jitter, ...] = ()
    controller_changes: tuple[ControllerChange, ...] = ()
    novelty: str | None = None  # set on a world model: which novelty it carries
    source: str = ""
    # the main file's text as it was read: a run directory keeps it (scenario.cps), so that what
    # ran can be shown later even if the file changed; no part of the model's meaning
    text: str = field(default="", repr=False, compare=False)

    # -- lookups ----------------------------------------------------------
    def predicate(self, name: str) -> Predicate:
        return _by_name(self.predicates, name)

    def action(self, name: str) -> Action:
        return _by_name(self.actions, name)

    def entity(self, name: str) -> Entity:
        return _by_name(self.entities, name)

    def location(self, name: str) -> Location:
        return _by_name(self.locations, name)

    def get_novelty(self, name: str) -> Novelty:
        return _by_name(self.novelties, name)

    def check_novelty(self, name: str) -> str:
        """`name`, if the scenario declares that novelty; ValueError naming the ones it has."""
        known = [n.name for n in self.novelties]
        if name not in known:
            raise ValueError(f"{self.source or self.name}: no novelty `{name}`"
                             + (f" (it has: {', '.join(known)})" if known else " (it has none)"))
        return name

    def type_chain(self, name: str) -> tuple[str, ...]:
        """`name` and all its ancestors, nearest first."""
        parents = {t.name: t.parent for t in self.types}
        chain = [name]
        while chain[-1] in parents:
            chain.append(parents[chain[-1]])
        return tuple(chain)

    def is_subtype(self, name: str, ancestor: str) -> bool:
        return ancestor == ROOT_TYPE or ancestor in self.type_chain(name)

    def objects(self) -> dict[str, str]:
        """Every PDDL object with its type: entities and locations, sorted."""
        objs = {e.name: e.type for e in self.entities}
        objs.update({loc.name: LOCATION_TYPE for loc in self.locations})
        return dict(sorted(objs.items()))

    def objects_of(self, type_name: str) -> tuple[str, ...]:
        return tuple(n for n, t in self.objects().items() if self.is_subtype(t, type_name))

    def evaluations(self) -> dict[str, int]:
        """Relation and measure evaluations one observation of this world makes, per predicate.

        `ground`'s evaluator tries every predicate on every tuple of objects of
        its parameter types and every quantifier on every object of its type,
        with no short-circuit (so latches see every observation): the count is
        the product of those domain sizes, exactly.  It grows as objects to
        the power of the nesting depth, which is why `check` bounds it
        (`MAX_EVALUATIONS`): 60 entities under 6 nested `exists` is 10^12.
        Each binding tried counts at least once, even where the body calls no
        relation (`exists a: item . ... true`): the evaluator visits it all the same."""
        objs = self.objects()
        sizes: dict[str, int] = {}

        def n(type_name: str) -> int:
            if type_name not in sizes:
                sizes[type_name] = sum(1 for t in objs.values() if self.is_subtype(t, type_name))
            return sizes[type_name]

        preds = {p.name: p for p in self.predicates}
        inner: dict[str, int] = {}  # one evaluation of a predicate's grounding, arguments bound

        def cost(g: Grounding) -> int:
            if isinstance(g, (GRel, GCompare)):
                return 1
            if isinstance(g, GPred):
                if g.name not in inner:
                    inner[g.name] = cost(preds[g.name].grounding)
                return inner[g.name]
            if isinstance(g, (GExists, GForall)):
                return n(g.var.type) * max(1, cost(g.body))
            return sum(cost(c) for c in children(g))

        out = {}
        for p in self.predicates:
            tuples = 1
            for par in p.params:
                tuples *= n(par.type)
            out[p.name] = tuples * max(1, cost(p.grounding))
        return out

    # -- the world's view -------------------------------------------------
    def world(self, novelty: str | None) -> "Model":
        """This model with `novelty` applied (None = the original world)."""
        if novelty is None:
            return self
        nov = self.get_novelty(novelty)
        entities = {e.name: e for e in self.entities}
        predicates = {p.name: p for p in self.predicates}
        ctrl = list(self.controller_changes)
        table, robot = self.table, self.robot
        locations, regions = {p.name: p for p in self.locations}, {r.name: r for r in self.regions}
        for ch in nov.changes:
            if isinstance(ch, SetProperty) and ch.joint is not None:
                e = entities[ch.entity]
                joints = tuple(changed(j, ch) if j.name == ch.joint else j for j in e.joints)
                entities[ch.entity] = replace(e, joints=joints)
            elif isinstance(ch, SetProperty) and ch.entity == TABLE:
                table = _set_table(table, ch)
            elif isinstance(ch, SetProperty) and ch.entity == ROBOT:
                robot = _set_robot(robot, ch)
            elif isinstance(ch, SetProperty):
                entities[ch.entity] = _set_entity(entities[ch.entity], ch)
            elif isinstance(ch, Move):
                entities[ch.entity] = replace(entities[ch.entity], placement=ch.placement)
            elif isinstance(ch, AddEntity):
                entities[ch.entity.name] = ch.entity
            elif isinstance(ch, RemoveEntity):
                del entities[ch.name]
            elif isinstance(ch, Redefine):
                predicates[ch.predicate] = replace(predicates[ch.predicate], grounding=ch.grounding)
            elif isinstance(ch, ControllerChange):
                ctrl.append(ch)
            elif isinstance(ch, SetPlace) and isinstance(ch.place, Location):
                was = locations.get(ch.place.name)
                if was is not None:  # the mark moves, not what stood on it: those keep their coordinates
                    for name, e in entities.items():
                        if e.placement.kind == "location" and e.placement.ref == was.name:
                            entities[name] = replace(e, placement=Placement("xy", x=was.x, y=was.y))
                locations[ch.place.name] = ch.place
            elif isinstance(ch, SetPlace):
                regions[ch.place.name] = ch.place
        if robot.z is None and table.height != self.table.height:
            robot = replace(robot, z=self.table.height)  # a higher or lower table does not move the arm
        return replace(
            self,
            table=table,
            robot=robot,
            entities=tuple(entities.values()),
            locations=tuple(locations.values()),
            regions=tuple(regions.values()),
            predicates=tuple(predicates[p.name] for p in self.predicates),
            controller_changes=tuple(ctrl),
            novelty=novelty,
        )

    def default_novelty(self) -> str | None:
        return self.novelties[0].name if self.novelties else None

    def robot_base(self) -> tuple[float, float, float]:
        """Where the arm's base stands: its pedestal is level with the table top unless a
        novelty changed the table's height."""
        r = self.robot
        return (r.x, r.y, self.table.height if r.z is None else r.z)


TABLE, ROBOT = "table", "robot"  # the world's own bodies a novelty may change, besides entities
TABLE_PROPERTIES = ("friction", "height", "size", "at")


def _changed(old, ch: SetProperty):
    """The value after `ch`: assigned, or scaled (a tuple element by element)."""
    if not ch.scale:
        return ch.value
    return tuple(v * ch.value for v in old) if isinstance(old, tuple) else old * ch.value


def _at(ch: SetProperty) -> tuple[float, float]:
    """The new (x, y) of an `at` change: the checker gives `at` a pair of numbers only."""
    assert isinstance(ch.value, tuple) and len(ch.value) == 2, ch
    return ch.value[0], ch.value[1]


def _set_table(t: Table, ch: SetProperty) -> Table:
    if ch.prop == "size":
        sx, sy = _changed((t.sx, t.sy), ch)
        return replace(t, sx=sx, sy=sy)
    if ch.prop == "at":
        x, y = _at(ch)
        return replace(t, x=x, y=y)
    return replace(t, **{ch.prop: _changed(getattr(t, ch.prop), ch)})


def _set_robot(r: Robot, ch: SetProperty) -> Robot:
    if ch.prop == "at":
        x, y = _at(ch)
        return replace(r, x=x, y=y)
    return replace(r, **{ch.prop: _changed(getattr(r, ch.prop), ch)})


def _set_entity(e: Entity, ch: SetProperty) -> Entity:
    """A physical property, the yaw, one size of the shape (`sx`, `r`, ...) or all of them (`size`)."""
    dims = dict(e.shape.dims)
    if ch.prop == "size":
        new = _changed(tuple(dims.values()), ch)
        return replace(e, shape=replace(e.shape, dims=tuple(zip(dims, new))))
    if ch.prop in dims:
        dims[ch.prop] = _changed(dims[ch.prop], ch)
        return replace(e, shape=replace(e.shape, dims=tuple(dims.items())))
    return changed(e, ch)


def changed(obj, ch: SetProperty):
    """`obj` (an entity or a joint) with the property the change names assigned or scaled."""
    return replace(obj, **{ch.prop: _changed(getattr(obj, ch.prop), ch)})


def _by_name(items, name):
    for it in items:
        if it.name == name:
            return it
    raise KeyError(name)

