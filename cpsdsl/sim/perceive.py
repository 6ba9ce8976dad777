"""Perception: one `ground.Snapshot` from the PyBullet state, cheaply.

`Perceiving` is what every simulator backend shares (the MuJoCo one too): the
Snapshot, supports and the head camera's view from a few engine readings,
which `Perception` takes from PyBullet.

Poses and bounding boxes come from `getAABB` (a body's centre is the centre
of its box, as in `layout`), contacts from one `getContactPoints` call,
joints from `getJointState`.  A contact counts when its distance is at most
CONTACT_M; `a` rests on `b` when they touch and the contact normal points up
out of `b` (z component >= SUPPORT_NORMAL_Z).  Bullet makes no contacts
between two static bodies, so a static entity's nominal support (a burner
plate on the table) is reported as given: neither body can move.

`visible` is a geometric rule, not a rendered mask (a mask costs ~ms per
observation): an entity is visible when the centre of its box lies inside
the head camera's view frustum and not below the table top -- from the head
camera above the table, the table occludes whatever has fallen beneath it.
"""

from __future__ import annotations

import numpy as np
import pybullet as p

from .. import layout
from ..ground import Body, Snapshot, joint_ranges, looks
from ..relations import ON_TABLE_TOL_M
from ..model import Model
from .scene import Scene

CONTACT_M = 0.001  # contact points further apart than this are not touching
SUPPORT_NORMAL_Z = 0.7  # contact normal within ~45 deg of vertical = support

# The head camera: above and behind the arm's base, looking at the table.
HEAD_EYE_OFFSET = (-0.20, 0.0, 0.75)  # from the arm's base (m)
HEAD_TARGET_AHEAD_M = 0.55  # looks at the table top this far in front of the base
HEAD_FOV_DEG = 75.0
HEAD_ASPECT = 4 / 3
HEAD_NEAR_M, HEAD_FAR_M = 0.05, 3.0


def head_camera(model: Model) -> tuple[list[float], list[float]]:
    """View and projection matrices (column-major, as PyBullet uses them) of the head camera."""
    bx, by = model.robot.x, model.robot.y
    top = model.table.height
    eye = (bx + HEAD_EYE_OFFSET[0], by + HEAD_EYE_OFFSET[1], top + HEAD_EYE_OFFSET[2])
    target = (bx + HEAD_TARGET_AHEAD_M, by, top)
    view = p.computeViewMatrix(eye, target, (0, 0, 1))
    proj = p.computeProjectionMatrixFOV(HEAD_FOV_DEG, HEAD_ASPECT, HEAD_NEAR_M, HEAD_FAR_M)
    return list(view), list(proj)


class Perceiving:
    """What perception is in every simulator backend, given the engine's few readings (a body's
    and a handle's box, the arm's force on a body, raw contacts, joint positions, a box's sides):
    the Snapshot, supports, what the head camera sees.  `scene` has `bodies` and `handles`."""

    def __init__(self, model: Model, scene):
        self.scene = scene
        self.table_top = model.table.height
        self.robot_base = (model.robot.x, model.robot.y)
        self.locations = {loc.name: (loc.x, loc.y) for loc in model.locations}
        self.regions = {r.name: (r.x0, r.y0, r.x1, r.y1) for r in model.regions}
        self.joint_ranges = joint_ranges(model)
        self.looks = looks(model)  # the scene's bodies are built in these shapes and colours
        view, proj = head_camera(model)
        self._camera = (np.array(proj).reshape(4, 4).T @ np.array(view).reshape(4, 4).T).tolist()  # world -> clip
        poses = layout.nominal_poses(model)
        static = {e.name for e in model.entities if e.static}
        self._fixed = frozenset(
            (n, poses[n].support) for n in static if poses[n].support == "table" or poses[n].support in static
        )

    # the engine's readings
    def body(self, name: str) -> Body:
        """Centre and bounding box of an entity (all its links)."""
        raise NotImplementedError

    def handle(self, name: str) -> Body:
        """Centre and box of the part of a mechanism a skill grasps or pokes (its `handle` link);
        a body without one is its own handle."""
        raise NotImplementedError

    def pressing(self, name: str) -> float:
        """Total normal force (N) the arm exerts on an entity now."""
        raise NotImplementedError

    def touches(self):
        """(a, b, nz) of every contact within CONTACT_M between two named bodies a != b (entity,
        "robot", "table" or "floor"), nz the normal's z pointing from b towards a."""
        raise NotImplementedError

    def joints(self) -> dict[tuple[str, str], float]:
        raise NotImplementedError

    def box_axes(self, name: str, link=None) -> list[tuple[float, float, float]] | None:
        """Horizontal half-extent vectors of a box-shaped entity's (or link's) sides that lie roughly
        flat (from its collision shape and orientation); None for other shapes."""
        raise NotImplementedError

    # what follows from them
    def bodies(self) -> dict[str, Body]:
        return {name: self.body(name) for name in self.scene.bodies}

    def contacts(self) -> tuple[frozenset[frozenset[str]], frozenset[tuple[str, str]]]:
        """Touching pairs and support pairs (a, b) = a rests on b."""
        entities = self.scene.bodies
        touching, supports = set(), set(self._fixed)
        for a, b, nz in self.touches():
            touching.add(frozenset((a, b)))
            if nz >= SUPPORT_NORMAL_Z and a in entities:
                supports.add((a, b))
            elif nz <= -SUPPORT_NORMAL_Z and b in entities:
                supports.add((b, a))
        touching.update(frozenset(s) for s in self._fixed)
        return frozenset(touching), frozenset(supports)

    def visible(self, bodies: dict[str, Body]) -> frozenset[str]:
        """Entities whose centre the head camera sees (frustum, not fallen below the table top)."""
        floor = self.table_top - ON_TABLE_TOL_M
        seen = []
        for name, b in bodies.items():
            x, y, z = b.pos
            cx, cy, cz, cw = (r[0] * x + r[1] * y + r[2] * z + r[3] for r in self._camera)
            if cw > 0 and abs(cx) <= cw and abs(cy) <= cw and abs(cz) <= cw and z >= floor:
                seen.append(name)
        return frozenset(seen)

    def snapshot(self, start: dict[str, tuple[float, float, float]]) -> Snapshot:
        bodies = self.bodies()
        touching, supports = self.contacts()
        return Snapshot(
            bodies=bodies,
            contacts=touching,
            supports=supports,
            joints=self.joints(),
            visible=self.visible(bodies),
            start=start,
            robot_base=self.robot_base,
            table_top=self.table_top,
            locations=self.locations,
            regions=self.regions,
            joint_ranges=self.joint_ranges,
            looks=self.looks,
        )

    def resting_on(self, support: str) -> tuple[str, ...]:
        """Entities resting on `support` now, sorted by name."""
        return tuple(sorted(a for a, b in self.contacts()[1] if b == support))


class Perception(Perceiving):
    """Builds Snapshots of one PyBullet scene; construction precomputes what never changes."""

    def __init__(self, model: Model, scene: Scene):
        super().__init__(model, scene)
        self.client = scene.client
        self._links = {
            name: tuple(range(-1, p.getNumJoints(b, physicsClientId=self.client))) for name, b in scene.bodies.items()
        }
        self._static: dict[str, Body] = {}
        self._static = {e.name: self.body(e.name) for e in model.entities if e.static and len(self._links[e.name]) == 1}

    def body(self, name: str) -> Body:
        """Centre and bounding box of an entity (all its links; a static one's never changes)."""
        if name in self._static:
            return self._static[name]
        b = self.scene.bodies[name]
        los, his = [], []
        for link in self._links[name]:
            lo, hi = p.getAABB(b, link, physicsClientId=self.client)
            los.append(lo)
            his.append(hi)
        lo = tuple(min(v[i] for v in los) for i in range(3))
        hi = tuple(max(v[i] for v in his) for i in range(3))
        return Body(tuple((lo[i] + hi[i]) / 2 for i in range(3)), lo, hi)

    def handle(self, name: str) -> Body:
        """Centre and box of the part of a mechanism a skill grasps or pokes (its `handle` link);
        a body without one is its own handle."""
        if name not in self.scene.handles:
            return self.body(name)
        lo, hi = p.getAABB(self.scene.bodies[name], self.scene.handles[name], physicsClientId=self.client)
        return Body(tuple((lo[i] + hi[i]) / 2 for i in range(3)), tuple(lo), tuple(hi))

    def pressing(self, name: str) -> float:
        """Total normal force (N) the arm exerts on an entity now."""
        contacts = p.getContactPoints(self.scene.robot, self.scene.bodies[name], physicsClientId=self.client)
        return sum(c[9] for c in contacts)

    def touches(self):
        names = self.scene.names
        for c in p.getContactPoints(physicsClientId=self.client):
            a, b = names.get(c[1]), names.get(c[2])
            if c[8] <= CONTACT_M and a is not None and b is not None and a != b:
                yield a, b, c[7][2]  # normal on b, pointing from b towards a

    def joints(self) -> dict[tuple[str, str], float]:
        return {
            key: p.getJointState(self.scene.bodies[key[0]], j, physicsClientId=self.client)[0]
            for key, j in self.scene.joints.items()
        }

    def box_axes(self, name: str, link: int = -1) -> list[tuple[float, float, float]] | None:
        body = self.scene.bodies[name]
        shape = p.getCollisionShapeData(body, link, physicsClientId=self.client)[0]
        if shape[2] != p.GEOM_BOX:
            return None
        if link == -1:
            _, q = p.getBasePositionAndOrientation(body, physicsClientId=self.client)
        else:
            q = p.getLinkState(body, link, physicsClientId=self.client)[5]
        m = np.array(p.getMatrixFromQuaternion(q)).reshape(3, 3)
        return [tuple(m[:, i] * shape[3][i] / 2) for i in range(3) if abs(m[2, i]) < SUPPORT_NORMAL_Z]
