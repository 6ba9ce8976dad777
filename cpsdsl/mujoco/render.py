"""The fixed camera in MuJoCo: `sim.render`'s view of the workspace, drawn offscreen by OpenGL.

The camera is PyBullet's (`sim.render`: the same look-at point, distance, vertical field of
view, and its yaw and pitch as MuJoCo's azimuth and elevation -- a PyBullet yaw of 0 looks along
+y, a MuJoCo azimuth of 90 does), so `--record` and `replay` film the same shot in both engines.
MuJoCo draws with OpenGL; headless, that is EGL (a GPU's, or Mesa's software one) or OSMesa,
tried in that order whatever MUJOCO_GL says (it is read once, when mujoco is imported, and its
default needs a display).  Where neither gives a context, the camera says so (`NoCamera`).
"""

from __future__ import annotations

import importlib

import mujoco
import numpy as np

from ..model import Model
from ..sim import render as sim_render

GL_BACKENDS = ("egl", "osmesa")
PYBULLET_YAW_TO_AZIMUTH_DEG = 90.0
HEADLIGHT_AMBIENT, HEADLIGHT_DIFFUSE = 0.45, 0.6  # the scene has no lights of its own
MAX_GEOMS = 10_000  # of the drawn scene: the Panda's meshes, the table and a few dozen entities


class NoCamera(RuntimeError):
    """No OpenGL context for MuJoCo's offscreen camera here."""


def _context(width: int, height: int):
    tried = []
    for name in GL_BACKENDS:
        try:
            ctx = importlib.import_module(f"mujoco.{name}").GLContext(width, height)
            ctx.make_current()
            return ctx
        except Exception as e:  # noqa: BLE001 -- a missing library shows as ImportError, OSError or a GL error
            tried.append(f"{name}: {str(e).splitlines()[0] if str(e) else type(e).__name__}")
    raise NoCamera("no OpenGL context for MuJoCo's offscreen camera (" + "; ".join(tried) + ")")


class Camera:
    """Pictures of one MuJoCo scene from the fixed camera, `width` x `height` pixels."""

    def __init__(self, m: mujoco.MjModel, model: Model, width: int, height: int):
        self.m, self.width, self.height = m, width, height
        m.vis.global_.offwidth = max(m.vis.global_.offwidth, width)
        m.vis.global_.offheight = max(m.vis.global_.offheight, height)
        m.vis.global_.fovy = sim_render.CAMERA_FOV_DEG
        m.vis.headlight.ambient[:] = HEADLIGHT_AMBIENT
        m.vis.headlight.diffuse[:] = HEADLIGHT_DIFFUSE
        self._gl = _context(width, height)
        self._con = mujoco.MjrContext(m, mujoco.mjtFontScale.mjFONTSCALE_100)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._con)
        self._scene = mujoco.MjvScene(m, maxgeom=MAX_GEOMS)
        self._option = mujoco.MjvOption()
        cam = self._cam = mujoco.MjvCamera()
        cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        cam.lookat[:] = (model.robot.x + sim_render.CAMERA_TARGET_AHEAD_M, model.robot.y,
                         model.table.height + sim_render.CAMERA_TARGET_UP_M)
        cam.distance = sim_render.CAMERA_DISTANCE_M
        cam.azimuth = sim_render.CAMERA_YAW_DEG + PYBULLET_YAW_TO_AZIMUTH_DEG
        cam.elevation = sim_render.CAMERA_PITCH_DEG
        self._view = mujoco.MjrRect(0, 0, width, height)
        self._rgb = np.empty((height, width, 3), dtype=np.uint8)

    def image(self, data: mujoco.MjData) -> np.ndarray:
        """What the camera sees of `data` now, as an RGB array (height, width, 3)."""
        self._gl.make_current()
        mujoco.mjv_updateScene(self.m, data, self._option, None, self._cam, mujoco.mjtCatBit.mjCAT_ALL, self._scene)
        mujoco.mjr_render(self._view, self._scene, self._con)
        mujoco.mjr_readPixels(self._rgb, None, self._view, self._con)
        return np.flipud(self._rgb).copy()  # OpenGL's rows run bottom-up

    def close(self) -> None:
        self._con.free()
        self._gl.free()
