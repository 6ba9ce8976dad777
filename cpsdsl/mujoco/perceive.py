"""Perception in MuJoCo: the engine's readings `sim.perceive.Perceiving` turns into a Snapshot.

A body's box is the union of its geoms' world boxes (each geom's local box, `geom_aabb`, turned
by its orientation), as PyBullet's `getAABB` of every link; contacts are MuJoCo's (of touching bodies: the scene's pairs have no margin); the force the arm presses
with is the contact solver's normal force on the arm's contacts with the body.  The readings are
of the state after the world's last `mj_step1`, which stepping and restoring both end with.
"""

from __future__ import annotations

import mujoco
import numpy as np

from ..ground import Body
from ..model import Model
from ..sim.perceive import CONTACT_M, SUPPORT_NORMAL_Z, Perceiving
from .scene import Scene


class Perception(Perceiving):
    """Snapshots of one MuJoCo scene."""

    def __init__(self, model: Model, scene: Scene, data: mujoco.MjData):
        super().__init__(model, scene)
        self.m, self.d = scene.model, data
        self._force = np.zeros(6)

    def _box(self, geoms: np.ndarray) -> Body:
        m, d = self.m, self.d
        aabb = m.geom_aabb[geoms]
        rot = d.geom_xmat[geoms].reshape(-1, 3, 3)
        centre = d.geom_xpos[geoms] + np.einsum("gij,gj->gi", rot, aabb[:, :3])
        half = np.einsum("gij,gj->gi", np.abs(rot), aabb[:, 3:])
        lo, hi = (centre - half).min(axis=0), (centre + half).max(axis=0)
        return Body(tuple(float(v) for v in (lo + hi) / 2), tuple(float(v) for v in lo), tuple(float(v) for v in hi))

    def body(self, name: str) -> Body:
        return self._box(self.scene.links[name])

    def handle(self, name: str) -> Body:
        if name not in self.scene.handles:
            return self.body(name)
        return self._box(np.flatnonzero(self.m.geom_bodyid == self.scene.handles[name]))

    def pressing(self, name: str) -> float:
        """The rest of the forward pass (actuation, acceleration, constraint forces) for the state
        at hand; the next step computes the same again, so asking changes nothing."""
        m, d = self.m, self.d
        mujoco.mj_fwdActuation(m, d)
        mujoco.mj_fwdAcceleration(m, d)
        mujoco.mj_fwdConstraint(m, d)
        owner, total = self.scene.owner, 0.0
        for i in range(d.ncon):
            g1, g2 = d.contact.geom[i]
            if {owner[g1], owner[g2]} == {"robot", name} and d.contact.efc_address[i] >= 0:
                mujoco.mj_contactForce(m, d, i, self._force)
                total += self._force[0]
        return total

    def touches(self):
        owner, contact = self.scene.owner, self.d.contact
        for i in range(self.d.ncon):
            g1, g2 = contact.geom[i]
            a, b = owner[g1], owner[g2]
            if contact.dist[i] <= CONTACT_M and a is not None and b is not None and a != b:
                yield a, b, -float(contact.frame[i][2])  # MuJoCo's normal points from geom1 (a) to geom2 (b)

    def joints(self) -> dict[tuple[str, str], float]:
        return {key: float(self.d.qpos[adr]) for key, adr in self.scene.joints.items()}

    def box_axes(self, name: str, link=-1) -> list[tuple[float, float, float]] | None:
        body = self.scene.bodies[name] if link in (-1, None) else link
        geoms = np.flatnonzero(self.m.geom_bodyid == body)
        if not len(geoms) or self.m.geom_type[geoms[0]] != mujoco.mjtGeom.mjGEOM_BOX:
            return None
        g = geoms[0]
        rot = self.d.geom_xmat[g].reshape(3, 3)
        half = self.m.geom_size[g]
        return [tuple(float(v) for v in rot[:, i] * half[i]) for i in range(3) if abs(rot[2, i]) < SUPPORT_NORMAL_Z]
