"""The built-in relations and measures: each signature next to its implementation.

A relation is true or false of a `ground.Snapshot`; a measure is a number
compared in a grounding (`joint(b, plunger) >= 0.004`).  The checker reads the
signatures (argument kinds, doc, example) through `catalog`; `ground` calls
the implementations.  A new relation is one entry here (and a line in
docs/language.md, which a test keeps honest); only a relation that needs
something perception does not report yet also touches `ground.Snapshot` and
the backends that fill it.

A leaf module: it imports nothing of the project.

Argument kinds:
  "entity"  an entity (or a variable bound to one)
  "place"   an entity or a named location
  "region"  a named region or an entity (its footprint)
  "support" an entity, or the words `table` / `floor`
  "other"   an entity or the word `robot`
  "number"  a number (metres unless the relation says otherwise)
  "joint"   a joint's name, of the entity given as the first argument
  "color"   a colour's name (catalog.COLORS)
  "shape"   a shape's kind (catalog.SHAPES)
  "type"    a type's name (one the scenario declares)

Every implementation gets the first argument's body (an entity that is gone
satisfies no relation and has no measure), the argument values and the snapshot.

Every relation also has a *margin*: how far from true it is, in its own unit
(metres for the geometric ones), >= 0 exactly when the relation holds and < 0
when it does not (`tests/test_margins.py` holds each one to its boolean).  A
failing action's missing effects are scored with it (`ground.Score`), so a
search can tell "moved toward true" from "nothing changed" without anything
written per scenario.  A relation perception reports only as a yes or no
(`visible`, a contact's existence) is 0 when it holds and -STEP_M when not.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

REACH_M = 0.80  # PHYSICS-NOTES: "within reach" = on the table and <= 0.80 m from the arm base
ON_TABLE_TOL_M = 0.02  # a body whose bottom is this far below the table top has fallen off
ABOVE_TOL_M = 0.005  # slack for `above` (soft contacts penetrate a few mm)
STEP_M = 1e-9  # the margin of a relation that fails by no distance perception can measure


@dataclass(frozen=True)
class Relation:
    args: tuple[str, ...]
    doc: str
    example: str
    holds: Callable  # (body, args, snapshot) -> bool
    margin: Callable  # (body, args, snapshot) -> float: >= 0 exactly when `holds`


@dataclass(frozen=True)
class Measure:
    args: tuple[str, ...]
    unit: str
    doc: str
    example: str
    value: Callable  # (body, args, snapshot) -> float | None


def place_xyz(snap, name: str):
    """A place's point: an entity's centre, or a location on the table top; None if unknown."""
    if name in snap.bodies:
        return snap.bodies[name].pos
    if name in snap.locations:
        x, y = snap.locations[name]
        return (x, y, snap.table_top)
    return None


def _near(body, args, snap) -> bool:
    p = place_xyz(snap, args[1])
    return p is not None and math.hypot(body.pos[0] - p[0], body.pos[1] - p[1]) <= args[2]


def _above(body, args, snap) -> bool:
    other = snap.bodies.get(args[1])
    if other is None:
        return False
    return (body.lo[2] >= other.hi[2] - ABOVE_TOL_M
            and other.lo[0] <= body.pos[0] <= other.hi[0] and other.lo[1] <= body.pos[1] <= other.hi[1])


def _region(name: str, snap):
    """A region's rectangle (x0, y0, x1, y1), or an entity's footprint; None if neither."""
    r = snap.regions.get(name)
    if r is None and name in snap.bodies:
        o = snap.bodies[name]
        r = (o.lo[0], o.lo[1], o.hi[0], o.hi[1])
    return r


def _inside(body, args, snap) -> bool:
    r = _region(args[1], snap)
    if r is None:
        return False
    x0, y0, x1, y1 = r
    return x0 <= body.pos[0] <= x1 and y0 <= body.pos[1] <= y1


def _within_reach(body, args, snap) -> bool:
    on_table = body.lo[2] >= snap.table_top - ON_TABLE_TOL_M
    rx, ry = snap.robot_base
    return on_table and math.hypot(body.pos[0] - rx, body.pos[1] - ry) <= REACH_M


def _lifted(body, args, snap) -> bool:
    s = snap.start.get(args[0])
    return s is not None and body.pos[2] - s[2] >= args[1]


def _moved(body, args, snap) -> bool:
    s = snap.start.get(args[0])
    return s is not None and math.dist(body.pos, s) >= args[1]


def _near_margin(body, args, snap) -> float:
    p = place_xyz(snap, args[1])
    return -math.inf if p is None else args[2] - math.hypot(body.pos[0] - p[0], body.pos[1] - p[1])


def _footprint_margin(x: float, y: float, lo, hi) -> float:
    """How far (x, y) lies inside the rectangle lo..hi (negative: outside by that much)."""
    return min(x - lo[0], hi[0] - x, y - lo[1], hi[1] - y)


def _above_margin(body, args, snap) -> float:
    other = snap.bodies.get(args[1])
    if other is None:
        return -math.inf
    return min(body.lo[2] - (other.hi[2] - ABOVE_TOL_M), _footprint_margin(body.pos[0], body.pos[1], other.lo, other.hi))


def _inside_margin(body, args, snap) -> float:
    r = _region(args[1], snap)
    if r is None:
        return -math.inf
    return _footprint_margin(body.pos[0], body.pos[1], r[:2], r[2:])


def _within_reach_margin(body, args, snap) -> float:
    rx, ry = snap.robot_base
    return min(body.lo[2] - (snap.table_top - ON_TABLE_TOL_M), REACH_M - math.hypot(body.pos[0] - rx, body.pos[1] - ry))


def _box_gap(a, b) -> float:
    """The distance between two boxes (0 where they overlap or touch)."""
    return math.sqrt(sum(max(b.lo[i] - a.hi[i], a.lo[i] - b.hi[i], 0.0) ** 2 for i in range(3)))


def _resting_on_margin(body, args, snap) -> float:
    """0 when resting on the support; else minus its bottom's height gap to the support's top
    and the distance its centre lies outside the support's footprint (at least STEP_M)."""
    if (args[0], args[1]) in snap.supports:
        return 0.0
    other = snap.bodies.get(args[1])
    if other is not None:
        gap = abs(body.lo[2] - other.hi[2]) + max(0.0, -_footprint_margin(body.pos[0], body.pos[1], other.lo, other.hi))
    elif args[1] == "table":
        gap = abs(body.lo[2] - snap.table_top)
    elif args[1] == "floor":
        gap = abs(body.lo[2])
    else:
        return -math.inf
    return -max(gap, STEP_M)


def _touching_margin(body, args, snap) -> float:
    """0 when touching; else minus the gap between the two boxes (at least STEP_M: the arm's
    links are not in the snapshot, so a missing touch of `robot` is a step)."""
    if frozenset((args[0], args[1])) in snap.contacts:
        return 0.0
    other = snap.bodies.get(args[1])
    return -max(_box_gap(body, other) if other is not None else 0.0, STEP_M)


def _lifted_margin(body, args, snap) -> float:
    s = snap.start.get(args[0])
    return -math.inf if s is None else (body.pos[2] - s[2]) - args[1]


def _moved_margin(body, args, snap) -> float:
    s = snap.start.get(args[0])
    return -math.inf if s is None else math.dist(body.pos, s) - args[1]


RELATIONS: dict[str, Relation] = {
    "near": Relation(
        ("entity", "place", "number"),
        "horizontal distance between the entity's centre and the place is at most tol (m)",
        "near(o, l, 0.05)", _near, _near_margin),
    "resting_on": Relation(
        ("entity", "support"),
        "the entity is supported from below by the other body: they touch and the contact normal points up",
        "resting_on(k, c)", lambda body, args, snap: (args[0], args[1]) in snap.supports, _resting_on_margin),
    "above": Relation(
        ("entity", "entity"),
        "the entity's bottom is at or above the other's top and its centre lies over the other's footprint",
        "above(k, c)", _above, _above_margin),
    "touching": Relation(
        ("entity", "other"),
        "the two bodies have at least one contact point (`robot` = any link of the arm)",
        "touching(o, robot)", lambda body, args, snap: frozenset((args[0], args[1])) in snap.contacts,
        _touching_margin),
    "inside": Relation(
        ("entity", "region"),
        "the entity's centre lies inside the region's rectangle (or the entity's footprint)",
        "inside(o, workspace)", _inside, _inside_margin),
    "within_reach": Relation(
        ("entity",),
        "the entity is on the table top (not fallen below it) and its centre is within REACH_M of the arm's base",
        "within_reach(k)", _within_reach, _within_reach_margin),
    "visible": Relation(
        ("entity",),
        "the entity's centre lies inside the head camera's view frustum and it has not fallen below the table top "
        "(a geometric rule: a rendered mask would cost milliseconds per observation)",
        "visible(o)", lambda body, args, snap: args[0] in snap.visible,
        lambda body, args, snap: 0.0 if args[0] in snap.visible else -STEP_M),
    "lifted": Relation(
        ("entity", "number"),
        "the entity's centre is at least d (m) above where it was at the start of the episode",
        "lifted(c, 0.03)", _lifted, _lifted_margin),
    "moved": Relation(
        ("entity", "number"),
        "the entity's centre is at least d (m) away from where it was at the start of the episode",
        "moved(o, 0.02)", _moved, _moved_margin),
    "colored": Relation(
        ("entity", "color"),
        "the camera sees the entity in that colour: the named colour nearest its RGB is this one",
        "colored(o, red)", lambda body, args, snap: _looks(snap, args[0], "color") == args[1],
        lambda body, args, snap: 0.0 if _looks(snap, args[0], "color") == args[1] else -STEP_M),
    "shaped": Relation(
        ("entity", "shape"),
        "the entity's shape is of that kind (`box`, `cylinder`, `button`, ...), as the camera tells shapes apart",
        "shaped(o, box)", lambda body, args, snap: _looks(snap, args[0], "shape") == args[1],
        lambda body, args, snap: 0.0 if _looks(snap, args[0], "shape") == args[1] else -STEP_M),
    "typed": Relation(
        ("entity", "type"),
        "the entity's own type is this one (not a subtype of it): what a classifier names it",
        "typed(o, lid)", lambda body, args, snap: _looks(snap, args[0], "type") == args[1],
        lambda body, args, snap: 0.0 if _looks(snap, args[0], "type") == args[1] else -STEP_M),
}


def _looks(snap, name: str, what: str) -> str | None:
    """The colour word or shape kind perception reports of an entity (`Snapshot.looks`), or None."""
    look = snap.looks.get(name)
    return None if look is None else getattr(look, what)


def _distance(body, args, snap) -> float | None:
    p = place_xyz(snap, args[1])
    return None if p is None else math.dist(body.pos, p)


def _opening(body, args, snap) -> float | None:
    key = (args[0], args[1])
    if key not in snap.joint_ranges:
        return None
    lo, hi = snap.joint_ranges[key]
    q = snap.joints.get(key, 0.0)
    if q > 0 and hi > 0:
        return q / hi
    return q / -lo if q < 0 and lo < 0 else 0.0


MEASURES: dict[str, Measure] = {
    "joint": Measure(
        ("entity", "joint"), "m or rad",
        "position of a joint of an articulated entity, 0 at rest: a button's `plunger` its travel down, "
        "a drawer's `slide` how far it is out (m); a door's `hinge`, a lever's `pivot`, a knob's `dial` an angle (rad)",
        "joint(b, plunger) >= 0.004", lambda body, args, snap: snap.joints.get((args[0], args[1]), 0.0)),
    "opening": Measure(
        ("entity", "joint"), "fraction",
        "a joint's position as a fraction of its way from rest to its limit on that side: 0 at rest, "
        "1 at the upper limit (-1 at a lower limit below rest), whatever the joint's unit",
        "opening(d, slide) >= 0.5", _opening),
    "distance": Measure(
        ("entity", "place"), "m",
        "3-D distance between the entity's centre and a place (locations lie on the table top)",
        "distance(o, loc_a) > 0.2", _distance),
    **{f"position_{axis}": Measure(
        ("entity",), "m",
        f"{axis} of the entity's centre, in the scenario's coordinates (those of `location` and `at (x, y)`), "
        f"as the camera sees it",
        f"position_{axis}(o) > 0.4" if axis == "x" else f"position_{axis}(o) < 0",
        lambda body, args, snap, i=i: body.pos[i]) for i, axis in enumerate("xy")},
    "height": Measure(
        ("entity",), "m",
        "height of the entity's centre above the table top (negative once fallen off)",
        "height(o) < 0", lambda body, args, snap: body.pos[2] - snap.table_top),
    **{f"size_{axis}": Measure(
        ("entity",), "m",
        f"extent of the entity's bounding box along {axis}, as the camera sees it (what predicates "
        f"invented by the learner compare, docs/run-directory.md)",
        f"size_{axis}(o) >= 0.1", lambda body, args, snap, i=i: body.hi[i] - body.lo[i])
       for i, axis in enumerate("xyz")},
}
