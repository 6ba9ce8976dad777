"""Per-trial perturbations of a world: the scenario's `jitter` clauses, drawn from a seed.

Physics is deterministic, so without jitter every trial of a scenario meets the
same world and differs only in the agent's seeded choices.  A scenario may
declare small perturbations (`jitter cup.x +- 0.005`, `jitter cover.mass +- 5%`)
to measure how robust a discovery is to the initial conditions; this module
turns them into a concrete world model, as a pure Model -> Model transform, so
the scene is built from it like from any other world model.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .layout import nominal_poses
from .model import Model, Placement

ABSOLUTE = ("x", "y")  # metres, +- amount
RELATIVE = ("mass", "friction")  # scaled by 1 +- amount


def apply_jitter(world_model: Model, rng: np.random.Generator) -> Model:
    """`world_model` with each declared jitter drawn uniformly from +- its amount.

    One draw per clause in declaration order, so the same seed gives the same
    world.  x/y turn the entity's placement into explicit coordinates (what
    stands `on` it follows through the layout); an entity that itself stands
    `on` another cannot move independently, so jittering its x/y is an error.
    A clause on an entity the novelty removed has nothing to perturb.
    """
    if not world_model.jitter:
        return world_model
    poses = nominal_poses(world_model)
    entities = {e.name: e for e in world_model.entities}
    for j in world_model.jitter:
        u = float(rng.uniform(-j.amount, j.amount))
        e = entities.get(j.entity)
        if e is None:
            continue
        if j.prop in ABSOLUTE:
            if e.placement.kind == "on":
                raise ValueError(f"cannot jitter `{j.entity}.{j.prop}`: it stands on `{e.placement.ref}`; "
                                 f"jitter its support instead")
            x, y = (e.placement.x, e.placement.y) if e.placement.kind == "xy" else (poses[e.name].x, poses[e.name].y)
            x, y = (x + u, y) if j.prop == "x" else (x, y + u)
            entities[e.name] = replace(e, placement=Placement("xy", x=x, y=y))
        elif j.prop in RELATIVE:
            if j.amount >= 1:
                raise ValueError(f"cannot jitter `{j.entity}.{j.prop}` by {j.amount:.0%}: it would reach zero")
            entities[e.name] = replace(e, **{j.prop: getattr(e, j.prop) * (1 + u)})
        else:
            raise ValueError(f"cannot jitter `{j.prop}`")
    return replace(world_model, entities=tuple(entities[e.name] for e in world_model.entities))
