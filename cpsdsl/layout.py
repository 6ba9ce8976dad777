"""Nominal geometry of a scenario: where each entity stands before physics runs.

Shared by the PyBullet scene (which spawns bodies here and lets them settle)
and by the PDDL compiler (which needs an initial state without a simulator):
both read the same stacking rules, so they cannot disagree.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .catalog import SHAPES
from .model import Entity, Model, Shape


def height(shape: Shape) -> float:
    """Full height of a shape (m), the plunger of a button included."""
    return SHAPES[shape.kind].height(dict(shape.dims))


def footprint(shape: Shape) -> tuple[float, float]:
    """Width and depth (m) on the table."""
    return SHAPES[shape.kind].footprint(dict(shape.dims))


@dataclass(frozen=True)
class Pose:
    """Nominal centre of an entity's bounding box, and what it stands on."""

    x: float
    y: float
    z: float
    support: str  # entity name, "table", or "floor" for a body placed beyond the table's edge


def nominal_poses(model: Model) -> dict[str, Pose]:
    """Centre pose of every entity, stacking `on` placements on their support."""
    entities = {e.name: e for e in model.entities}
    poses: dict[str, Pose] = {}

    def place(e: Entity, depth: int = 0) -> Pose:
        if e.name in poses:
            return poses[e.name]
        p = e.placement
        h = height(e.shape)
        if p.kind == "on" and p.ref in entities and depth < len(entities):
            below = place(entities[p.ref], depth + 1)
            top = below.z + height(entities[p.ref].shape) / 2
            pose = Pose(below.x, below.y, top + h / 2, p.ref)
        else:
            if p.kind == "location":
                loc = model.location(p.ref)
                x, y = loc.x, loc.y
            else:
                x, y = p.x or 0.0, p.y or 0.0
            if on_table(model, x, y):
                pose = Pose(x, y, model.table.height + h / 2, "table")
            else:  # placed beyond the table's edge: it stands on the floor (`cpsdsl check` says so)
                pose = Pose(x, y, h / 2, "floor")
        poses[e.name] = pose
        return pose

    for e in model.entities:
        place(e)
    return {name: poses[name] for name in sorted(poses)}


def aabb(entity: Entity, pose: Pose) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """Axis-aligned box of an entity at a nominal pose (its footprint turned by its yaw)."""
    w, d = footprint(entity.shape)
    if entity.yaw and not SHAPES[entity.shape.kind].round:
        c, s = abs(math.cos(entity.yaw)), abs(math.sin(entity.yaw))
        w, d = w * c + d * s, w * s + d * c
    h = height(entity.shape)
    return (
        (pose.x - w / 2, pose.y - d / 2, pose.z - h / 2),
        (pose.x + w / 2, pose.y + d / 2, pose.z + h / 2),
    )


# --------------------------------------------------------------------------
# Where the arm can work: measured with `bench/envelope.py` (PyBullet, the skills' own inverse
# kinematics, a 5 cm box on a table top level with the arm's base).  Bearing (deg; 0 = straight
# ahead along +x, positive to the robot's left) -> (nearest, farthest) distance (m) of the body's
# centre from the base from which the skill ran at every distance measured (0.05 m apart) up to the
# farthest.  Outside, the skill fails with "target ... unreachable"; behind the base (|bearing| > 90)
# nothing was measured.  The envelope is not symmetric: the hand's yaw and joint 7's range differ
# to the robot's right and left.
GRASP_ENVELOPE_M = {  # shake, pick_place, uncover: a grasp from above
    -90: (0.35, 0.75), -75: (0.45, 0.75), -60: (0.65, 0.75), -45: (0.50, 0.75), -30: (0.40, 0.75),
    -15: (0.35, 0.75), 0: (0.30, 0.75), 15: (0.30, 0.75), 30: (0.30, 0.75), 45: (0.30, 0.75),
    60: (0.35, 0.75), 75: (0.40, 0.75), 90: (0.45, 0.75),
}
PUSH_ENVELOPE_M = {  # push: with at least one of the approach angles 0, 90 and 180 deg
    -90: (0.30, 0.75), -75: (0.40, 0.80), -60: (0.25, 0.80), -45: (0.30, 0.80), -30: (0.20, 0.80),
    -15: (0.25, 0.80), 0: (0.25, 0.80), 15: (0.25, 0.80), 30: (0.20, 0.80), 45: (0.30, 0.80),
    60: (0.25, 0.80), 75: (0.40, 0.80), 90: (0.30, 0.45),
}
ENVELOPES = {"grasp": GRASP_ENVELOPE_M, "push": PUSH_ENVELOPE_M}
OVERLAP_TOL_M = 0.001  # boxes that interpenetrate less than this (in some axis) only touch


def polar(model: Model, x: float, y: float) -> tuple[float, float]:
    """Distance (m) and bearing (deg) of a point from the arm's base."""
    r = model.robot
    return math.hypot(x - r.x, y - r.y), math.degrees(math.atan2(y - r.y, x - r.x))


def envelope(kind: str, model: Model, x: float, y: float) -> tuple[float, float] | None:
    """The (nearest, farthest) distances the arm can `kind` ("grasp", "push") at at the point's
    bearing: the narrower of the two measured bearings either side of it; None behind the base."""
    table = ENVELOPES[kind]
    _, bearing = polar(model, x, y)
    if abs(bearing) > max(table):
        return None
    below = max(b for b in table if b <= bearing)
    above = min(b for b in table if b >= bearing)
    (lo1, hi1), (lo2, hi2) = table[below], table[above]
    return max(lo1, lo2), min(hi1, hi2)


def on_table(model: Model, x: float, y: float) -> bool:
    t = model.table
    return abs(x - t.x) <= t.sx / 2 and abs(y - t.y) <= t.sy / 2


def overlaps(model: Model) -> list[tuple[str, str, float]]:
    """Pairs of entities whose nominal boxes interpenetrate (by more than OVERLAP_TOL_M in every
    axis), with the depth of the shallowest axis: the simulator would start them inside each other."""
    poses = nominal_poses(model)
    boxes = {e.name: aabb(e, poses[e.name]) for e in model.entities}
    names = sorted(boxes)
    out = []
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            (alo, ahi), (blo, bhi) = boxes[a], boxes[b]
            depth = min(min(ahi[k], bhi[k]) - max(alo[k], blo[k]) for k in range(3))
            if depth > OVERLAP_TOL_M:
                out.append((a, b, depth))
    return out
