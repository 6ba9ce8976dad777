"""Nominal geometry of a scenario: where each entity stands before physics runs.

Shared by the PyBullet scene (which spawns bodies here and lets them settle)
and by the PDDL compiler (which needs an initial state without a simulator):
both read the same stacking rules, so they cannot disagree.
"""

from __future__ import annotations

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
    support: str  # entity name, or "table"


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
            pose = Pose(x, y, model.table.height + h / 2, "table")
        poses[e.name] = pose
        return pose

    for e in model.entities:
        place(e)
    return {name: poses[name] for name in sorted(poses)}


def aabb(entity: Entity, pose: Pose) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """Axis-aligned box of an entity at a nominal pose."""
    w, d = footprint(entity.shape)
    h = height(entity.shape)
    return (
        (pose.x - w / 2, pose.y - d / 2, pose.z - h / 2),
        (pose.x + w / 2, pose.y + d / 2, pose.z + h / 2),
    )
