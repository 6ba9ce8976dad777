"""Predicate groundings evaluated on a snapshot of the world -> ground atoms.

A `Snapshot` is plain data (poses, boxes, contacts, joints, what the camera
sees).  The simulator's perception fills it from PyBullet; the PDDL compiler
fills it from the nominal layout.  `Observer` evaluates every predicate of a
model over every type-compatible tuple of objects and returns the set of
atoms that hold -- what the agent sees, and all it sees.  It remembers which
`latched` sub-formulas have held since the episode began.

The relations and measures, and their thresholds, are defined in `relations`
and documented in docs/language.md.
"""

from __future__ import annotations

import itertools
import math
import operator
from dataclasses import dataclass, field

from .catalog import COLORS, WORKSPACE_M
from .layout import aabb, nominal_poses
from .relations import MEASURES, ON_TABLE_TOL_M, RELATIONS, STEP_M
from .model import (
    Const,
    Fact,
    GAnd,
    GCompare,
    GExists,
    GFalse,
    GForall,
    GLatched,
    GNot,
    GOr,
    GPred,
    GRel,
    GTrue,
    Grounding,
    Model,
    Num,
    Str,
    Term,
    Var,
    walk,
)



Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class Body:
    pos: Vec3  # centre of the bounding box
    lo: Vec3  # bounding box
    hi: Vec3


@dataclass(frozen=True)
class Look:
    """What the camera tells of an entity beyond its box: its shape's kind, its colour (the
    word of the catalog's colours nearest its RGB) and what a classifier names it, its own
    declared type (`relations.colored`, `shaped`, `typed`)."""

    shape: str
    color: str
    type: str = ""


def color_word(rgba) -> str:
    """The named colour (catalog.COLORS) nearest `rgba` in RGB: what the camera calls it."""
    return min(COLORS, key=lambda n: (sum((a - b) ** 2 for a, b in zip(COLORS[n][:3], rgba[:3])), n))


def looks(model: Model) -> dict[str, Look]:
    """Every entity's Look in `model` (a world: a repainted entity looks repainted), what each
    backend reports in `Snapshot.looks`."""
    return {e.name: Look(e.shape.kind, color_word(e.color), e.type) for e in model.entities}


@dataclass(frozen=True)
class Snapshot:
    """Everything perception reports about one instant of the world."""

    bodies: dict[str, Body]  # present entities only
    contacts: frozenset[frozenset[str]]  # unordered pairs; names include "robot", "table", "floor"
    supports: frozenset[tuple[str, str]]  # (a, b): a rests on b
    joints: dict[tuple[str, str], float]  # (entity, joint) -> position
    visible: frozenset[str]
    start: dict[str, Vec3]  # centre of each entity when the episode began
    robot_base: tuple[float, float]
    table_top: float
    locations: dict[str, tuple[float, float]]  # name -> (x, y), on the table top
    regions: dict[str, tuple[float, float, float, float]]  # name -> (x0, y0, x1, y1)
    joint_ranges: dict[tuple[str, str], tuple[float, float]] = field(default_factory=dict)  # (entity, joint) -> limits
    looks: dict[str, Look] = field(default_factory=dict)  # entity -> its shape's kind and colour word


# No body of a sane simulation is farther than this from the arm's base: both lie within
# catalog.WORKSPACE_M of the origin, and a body knocked off the table lands next to it.
DIVERGED_M = 2 * WORKSPACE_M
# The floor is z = 0 in every backend: a body whose top is farther below it fell through it (geometry
# the solver cannot collide with), which no contact of a sane world allows.
BELOW_FLOOR_M = 0.05


class WorldDiverged(Exception):
    """The world is no longer physical (a NaN pose, a body flung kilometres away):
    nothing observed of it can be trusted, so nothing may be concluded from it."""


def check_physical(snap: Snapshot) -> None:
    """Raise WorldDiverged unless every pose and joint is finite and within the workspace, and no body
    lies below the floor.

    Part of the Snapshot contract, checked by every backend on every observation:
    a NaN world observes no atom at all, and a goal such as `not at(cover, loc_a)`
    would then hold trivially."""
    bx, by = snap.robot_base
    for name, b in sorted(snap.bodies.items()):
        values = (*b.pos, *b.lo, *b.hi)
        if not all(math.isfinite(v) for v in values):
            raise WorldDiverged(f"simulation diverged: {name} position is ({', '.join(f'{v:g}' for v in b.pos)})")
        if max(abs(b.pos[0] - bx), abs(b.pos[1] - by), abs(b.pos[2])) > DIVERGED_M:
            raise WorldDiverged(f"simulation diverged: {name} is at ({b.pos[0]:.3g}, {b.pos[1]:.3g}, {b.pos[2]:.3g}), "
                                f"more than {DIVERGED_M:g} m from the arm")
        if b.hi[2] < -BELOW_FLOOR_M:
            raise WorldDiverged(f"simulation diverged: {name} fell through the floor (its top at z = {b.hi[2]:.3g} m)")
    for (name, joint), value in sorted(snap.joints.items()):
        if not math.isfinite(value):
            raise WorldDiverged(f"simulation diverged: joint {joint} of {name} is {value:g}")


def nominal_snapshot(model: Model) -> Snapshot:
    """The world as the scenario text lays it out: for compiling without a simulator."""
    poses = nominal_poses(model)
    bodies = {}
    for e in model.entities:
        lo, hi = aabb(e, poses[e.name])
        bodies[e.name] = Body((poses[e.name].x, poses[e.name].y, poses[e.name].z), lo, hi)
    supports = frozenset((n, p.support) for n, p in poses.items())
    return Snapshot(
        bodies=bodies,
        contacts=frozenset(frozenset(s) for s in supports),
        supports=supports,
        joints={key: 0.0 for key in joint_ranges(model)},
        visible=frozenset(n for n, b in bodies.items() if b.pos[2] >= model.table.height - ON_TABLE_TOL_M),
        start={n: b.pos for n, b in bodies.items()},
        robot_base=(model.robot.x, model.robot.y),
        table_top=model.table.height,
        locations={loc.name: (loc.x, loc.y) for loc in model.locations},
        regions={r.name: (r.x0, r.y0, r.x1, r.y1) for r in model.regions},
        joint_ranges=joint_ranges(model),
        looks=looks(model),
    )


def joint_ranges(model: Model) -> dict[tuple[str, str], tuple[float, float]]:
    """(entity, joint) -> (lower, upper) of every joint of the model's entities: what perception
    reports of a mechanism's range (every backend fills `Snapshot.joint_ranges` with this)."""
    return {(e.name, j.name): (j.lower, j.upper) for e in model.entities for j in e.joints}


@dataclass
class Observer:
    """Evaluates a model's groundings; holds the latch memory of one episode."""

    model: Model
    latched: set = field(default_factory=set)
    _objects: dict = field(default_factory=dict, repr=False)  # present names -> objects per type
    feeding: tuple = field(default=(), init=False, repr=False)  # what `feed` evaluates

    def __post_init__(self) -> None:
        self.feeding = _feeding_predicates(self.model)
        self._preds = {p.name: p for p in self.model.predicates}

    def reset(self) -> None:
        """A new episode: forget what has been latched."""
        self.latched.clear()

    def observe(self, snap: Snapshot) -> frozenset[Fact]:
        """All ground atoms that hold in `snap`."""
        preds = self._preds
        present = frozenset(snap.bodies) | frozenset(snap.locations)
        objects = self._objects.get(present)
        if objects is None:
            objects = self._objects[present] = _present_objects(self.model, snap)
        atoms = set()
        for p in self.model.predicates:
            domains = [objects.get(par.type, ()) for par in p.params]
            for combo in itertools.product(*domains):
                env = {par.name: obj for par, obj in zip(p.params, combo)}
                if _eval(p.grounding, env, snap, preds, objects, self.latched):
                    atoms.add(Fact(p.name, combo))
        return frozenset(atoms)

    def feed(self, snap: Snapshot) -> None:
        """Feed the latch memory with `snap` (a skill's latch feed, many times a second): what
        evaluating the predicates with a `latched` formula, and those they use, does to it,
        without the atoms, and without the used predicates that reach no `latched` formula
        (they remember nothing)."""
        preds = self._preds
        present = frozenset(snap.bodies) | frozenset(snap.locations)
        objects = self._objects.get(present)
        if objects is None:
            objects = self._objects[present] = _present_objects(self.model, snap)
        for p in self.feeding:
            domains = [objects.get(par.type, ()) for par in p.params]
            for combo in itertools.product(*domains):
                _eval(p.grounding, {par.name: obj for par, obj in zip(p.params, combo)}, snap, preds, objects,
                      self.latched)

    def score(self, snap: Snapshot, fact: Fact) -> "Score":
        """How far `fact` is from holding in `snap` (its predicate's grounding scored): >= 0
        exactly when `observe(snap)` has it.  Reads the latch memory, never feeds it, so
        score after observing the same snapshot."""
        preds = self._preds
        present = frozenset(snap.bodies) | frozenset(snap.locations)
        objects = self._objects.get(present)
        if objects is None:
            objects = self._objects[present] = _present_objects(self.model, snap)
        p = preds[fact.predicate]
        env = {par.name: obj for par, obj in zip(p.params, fact.args)}
        return _score(p.grounding, env, snap, preds, objects, self.latched)


@dataclass(frozen=True)
class Score:
    """How far a grounding is from true: `margin` >= 0 exactly when it holds, in the unit of
    the relation or measure that decides it (`at`, with its measured `value` for a measure).
    A margin of -inf: nothing to measure (an entity gone, a quantifier over no objects)."""

    margin: float
    at: str
    value: float | None = None

    def negated(self) -> "Score":
        """The score of `not` this: >= 0 exactly when this is < 0 (a margin of 0 turns into -STEP_M)."""
        at = self.at.removeprefix("not ") if self.at.startswith("not ") else f"not {self.at}"
        return Score(-self.margin if self.margin != 0 else -STEP_M, at, self.value)


def _feeding_predicates(model: Model) -> tuple:
    """The predicates the latch feed evaluates, in the model's order: those with a `latched`
    formula of their own, and those they use (transitively) from which a `latched` formula is
    reached.  (What they use that reaches none remembers nothing: it is evaluated where used.)"""
    uses = {p.name: {n.name for n in walk(p.grounding) if isinstance(n, GPred)} for p in model.predicates}
    own = {p.name for p in model.predicates if any(isinstance(n, GLatched) for n in walk(p.grounding))}
    used, reaching = _closure(own, lambda n: uses[n]), _closure(own, lambda n: {m for m in uses if n in uses[m]})
    return tuple(p for p in model.predicates if p.name in own or (p.name in used and p.name in reaching))


def _closure(names: set[str], step) -> set[str]:
    """`names` and every name reached from them by `step` (a name -> the names it leads to)."""
    out, frontier = set(names), set(names)
    while frontier:
        frontier = set().union(*(step(n) for n in frontier)) - out
        out |= frontier
    return out


def _present_objects(model: Model, snap: Snapshot) -> dict[str, tuple[str, ...]]:
    """Objects per type that exist in this snapshot (entities present, all locations)."""
    out: dict[str, tuple[str, ...]] = {}
    names = [n for n in model.objects() if n in snap.bodies or n in snap.locations]
    types = {t.name for t in model.types} | {"object", "location"}
    objs = model.objects()
    for t in types:
        out[t] = tuple(n for n in names if model.is_subtype(objs[n], t))
    return out


_COMPARE = {"<": operator.lt, "<=": operator.le, ">": operator.gt, ">=": operator.ge}


def _eval(g: Grounding, env, snap, preds, objects, latched) -> bool:
    """Truth of `g` under `env`.

    Connectives and quantifiers evaluate every operand (no short-circuit), so
    a `latched` formula nested anywhere is fed every observation; its memory
    is keyed by the formula and its bindings, not by the predicate through
    which it was reached, so every use of it sees the same history.  (The leaves and
    predicates are asked for first: most calls are one of them, many times a second.)
    """
    if isinstance(g, GPred):
        p = preds[g.name]
        sub = {par.name: _name(a, env) for par, a in zip(p.params, g.args)}
        if any(v is None for v in sub.values()):
            return False
        return _eval(p.grounding, sub, snap, preds, objects, latched)
    if isinstance(g, GRel):
        return _relation(g.name, [_value(a, env) for a in g.args], snap)
    if isinstance(g, GCompare):
        m = _measure(g.measure, [_value(a, env) for a in g.args], snap)
        if m is None:
            return False
        return _COMPARE[g.op](m, g.value)
    if isinstance(g, GTrue):
        return True
    if isinstance(g, GFalse):
        return False
    if isinstance(g, GNot):
        return not _eval(g.body, env, snap, preds, objects, latched)
    if isinstance(g, GAnd):
        return all([_eval(i, env, snap, preds, objects, latched) for i in g.items])
    if isinstance(g, GOr):
        return any([_eval(i, env, snap, preds, objects, latched) for i in g.items])
    if isinstance(g, GExists):
        return any(
            [_eval(g.body, {**env, g.var.name: o}, snap, preds, objects, latched) for o in objects.get(g.var.type, ())]
        )
    if isinstance(g, GForall):
        return all(
            [_eval(g.body, {**env, g.var.name: o}, snap, preds, objects, latched) for o in objects.get(g.var.type, ())]
        )
    if isinstance(g, GLatched):
        key = (g, tuple(sorted(env.items())))
        now = _eval(g.body, env, snap, preds, objects, latched)
        if now:
            latched.add(key)
        elif key not in latched:
            _raise_peak(latched, key, _score(g.body, env, snap, preds, objects, latched, named=False).margin)
        return now or key in latched
    raise TypeError(g)


def _peak(latched, key) -> float:
    """The best margin a latched formula not yet held has reached this episode (-inf: none seen).
    Kept in the latch memory itself as ("peak", key, margin), so the backends' save and restore,
    which copy that set, carry it: a sprung lever pushed part-way and swung back scores how far
    it went, and a search can climb toward throwing it (issue 23)."""
    return max((m for tag, k, m in (e for e in latched if e[0] == "peak") if k == key), default=-math.inf)


def _raise_peak(latched, key, margin: float) -> None:
    old = _peak(latched, key)
    if margin > old:
        latched.discard(("peak", key, old))
        latched.add(("peak", key, margin))


def _score(g: Grounding, env, snap, preds, objects, latched, named: bool = True) -> Score:
    """`_eval` as a number: and = min, or / exists = max, forall = min, not = negation, a
    relation its margin, a comparison its measure's distance to the threshold (a strict one
    that is met exactly fails by STEP_M).  The sign agrees with `_eval` everywhere.  `named`
    False leaves `at` empty: the latch feed keeps only the margin, many times a second, and
    writing every leaf's text was a third of its time."""
    if isinstance(g, GTrue):
        return Score(math.inf, "true")
    if isinstance(g, GFalse):
        return Score(-math.inf, "false")
    if isinstance(g, GNot):
        return _score(g.body, env, snap, preds, objects, latched, named).negated()
    if isinstance(g, (GAnd, GForall, GOr, GExists)):
        if isinstance(g, (GAnd, GOr)):
            scores = [_score(i, env, snap, preds, objects, latched, named) for i in g.items]
        else:
            scores = [_score(g.body, {**env, g.var.name: o}, snap, preds, objects, latched, named)
                      for o in objects.get(g.var.type, ())]
        if isinstance(g, (GAnd, GForall)):
            return min(scores, key=lambda sc: sc.margin, default=Score(math.inf, "true"))
        return max(scores, key=lambda sc: sc.margin, default=Score(-math.inf, "no object"))
    if isinstance(g, GLatched):
        now = _score(g.body, env, snap, preds, objects, latched, named)
        key = (g, tuple(sorted(env.items())))
        if key in latched:
            return Score(max(now.margin, 0.0), now.at, now.value)
        return Score(max(now.margin, _peak(latched, key)), now.at, now.value)
    if isinstance(g, GPred):
        p = preds[g.name]
        sub = {par.name: _name(a, env) for par, a in zip(p.params, g.args)}
        if any(v is None for v in sub.values()):
            return Score(-math.inf, g.name)
        return _score(p.grounding, sub, snap, preds, objects, latched, named)
    args = [_value(a, env) for a in g.args]
    text = f"{g.name if isinstance(g, GRel) else g.measure}({', '.join(map(str, args))})" if named else ""
    if isinstance(g, GRel):
        body = snap.bodies.get(args[0])
        return Score(-math.inf if body is None else RELATIONS[g.name].margin(body, args, snap), text)
    if isinstance(g, GCompare):
        text = f"{text} {g.op} {g.value:g}" if named else ""
        m = _measure(g.measure, args, snap)
        if m is None:
            return Score(-math.inf, text)
        d = m - g.value if g.op in (">", ">=") else g.value - m
        return Score(-STEP_M if d == 0 and g.op in ("<", ">") else d, text, m)
    raise TypeError(g)


def _name(t: Term, env) -> str | None:
    if isinstance(t, Var):
        return env.get(t.name)
    if isinstance(t, Const):
        return t.name
    return None


def _value(t: Term, env):
    if isinstance(t, Num):
        return t.value
    if isinstance(t, Str):
        return t.value
    return _name(t, env)


def _relation(name: str, args: list, snap: Snapshot) -> bool:
    body = snap.bodies.get(args[0])
    if body is None:
        return False  # an entity that is gone satisfies no relation
    return RELATIONS[name].holds(body, args, snap)


def _measure(name: str, args: list, snap: Snapshot) -> float | None:
    body = snap.bodies.get(args[0])
    return None if body is None else MEASURES[name].value(body, args, snap)
