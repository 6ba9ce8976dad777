"""The MuJoCo backend of `cpsdsl.world.World`: one `MjData` of the scene, its clock and skills.

The clock, a skill's budget, the latch feed and running a skill are `sim.world.Stepped`'s, the
skills `sim.skills`' (they read only `Perceiving` and move only the `Arm`): the same controllers,
another engine under them.  A step is `mj_step2` then `mj_step1`: the state's kinematics and
contacts are then those of its positions, as after restoring one (`mj_setState` of the whole
integration state -- positions, velocities, actuator state, controls, warm start -- then
`mj_step1`), so a state restored steps on bit for bit as the state reached.
"""

from __future__ import annotations

from importlib.metadata import version

import mujoco
import numpy as np

from ..diagnostics import InputError
from ..model import Model
from ..sim.skills import SKILLS as SIM_SKILLS
from ..sim.world import SETTLE_S, Stepped, Token
from ..world import check_skills
from . import scene as scene_mod
from .arm import Arm
from .perceive import Perception
from .render import Camera, NoCamera

SKILLS = SIM_SKILLS
check_skills("mujoco", SKILLS)
STATE = mujoco.mjtState.mjSTATE_INTEGRATION


def _unheard(message: str) -> None:
    """MuJoCo's warnings (a NaN in the state, mostly) would go to MUJOCO_LOG.TXT in the user's
    current folder; a world that diverged says so itself (`ground.WorldDiverged`)."""


mujoco.set_mju_user_warning(_unheard)


class MuJoCoWorld(Stepped):
    """A scene in its own `MjData`, with a clock, perception and skills."""

    arm: Arm  # MuJoCo's motors under the shared IK

    def __init__(self, model: Model):
        self.model = model
        self.scene = scene_mod.build(model)
        self.data = mujoco.MjData(self.scene.model)
        self._start_clock()
        self.arm = Arm(self.scene, self.data, self._step, model.robot)
        self.arm.set_home()
        mujoco.mj_step1(self.scene.model, self.data)
        for _ in range(round(SETTLE_S / scene_mod.TIME_STEP)):
            self._physics()
        self._state = np.empty(mujoco.mj_stateSize(self.scene.model, STATE))
        self._time_zero(Perception(model, self.scene, self.data))
        self._camera: Camera | None = None

    def picture(self, width: int, height: int) -> np.ndarray:
        """What the fixed camera sees now (`sim.render.camera_image` asks a world that has one),
        as an RGB array; InputError where this machine has no OpenGL for it."""
        if self._camera is None or (self._camera.width, self._camera.height) != (width, height):
            if self._camera is not None:
                self._camera.close()
            try:
                self._camera = Camera(self.scene.model, self.model, width, height)
            except NoCamera as e:
                raise InputError(f"the mujoco world's camera: {e}; install EGL or OSMesa (libegl1, libosmesa6), "
                                 f"or film with --backend pybullet") from None
        return self._camera.image(self.data)

    def _physics(self) -> None:
        self.arm.drive()
        mujoco.mj_step2(self.scene.model, self.data)
        mujoco.mj_step1(self.scene.model, self.data)

    def _step(self) -> None:
        self._physics()
        self._tick()

    def describe(self) -> dict[str, str]:
        """Contact physics, and which MuJoCo computed it."""
        return {"backend": "mujoco", "engine": f"MuJoCo {version('mujoco')} contact physics, "
                                                 f"time step 1/{round(1 / scene_mod.TIME_STEP)} s"}

    def save(self) -> Token:
        """An exact snapshot of the world (the clock is not part of it)."""
        mujoco.mj_getState(self.scene.model, self.data, self._state, STATE)
        return self._token(self._state.copy())

    def restore(self, token: Token) -> None:
        """Back to a saved world, latch memory and episode start included."""
        mujoco.mj_setState(self.scene.model, self.data, token.state, STATE)
        mujoco.mj_step1(self.scene.model, self.data)
        self._recall(token)

    def discard(self, token: Token) -> None:
        """Nothing to free: a token is an array."""

    def close(self) -> None:
        self.arm.close()
        if self._camera is not None:
            self._camera.close()
            self._camera = None
