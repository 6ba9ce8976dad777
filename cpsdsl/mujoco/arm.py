"""The Panda in MuJoCo: `sim.robot.Arm`'s motions on MuJoCo's motors, with an IK of its own.

The motions (straight Cartesian lines of the tool point, the target's bounded lead, holds,
grips, travels) are `sim.robot.Arm`'s; what differs is below them.  A joint is a position
actuator at the URDF's effort limit (times the world's `Robot.joint_torque`), its reference
moving toward the commanded angle at no more than the URDF's speed limit (times
`Robot.joint_speed`) -- PyBullet's motor with `maxVelocity`; a finger likewise, at the grip's
force and speed.  The motors hold the arm up against gravity within that torque, as PyBullet's
do (MuJoCo's gravity compensation through the actuators, `actgravcomp`): a wrist that holds the
hand up has that much less to push with.

IK is damped least squares on the tool body's Jacobian (`mj_jacBody`), position and the
hand pointing down at a yaw, pulled in the null space toward the home pose (PyBullet's
`restPoses`), on a twin `MjData` of the same model so asking never moves the arm.
"""

from __future__ import annotations

import math
from typing import Callable

import mujoco
import numpy as np

from ..model import Robot
from ..sim import robot as sim_robot
from .scene import FINGERS, ROBOT, TIME_STEP, TOOL_BODY, Scene, finger_gains

IK_DAMPING = 0.01  # damped least squares: lambda
IK_REST_GAIN = 0.05  # null-space pull toward the home pose, per iteration
REACH_ITERATIONS = 200
IK_TOLERANCE = 1e-4  # m, rad: close enough to stop iterating (PyBullet's residual threshold)


def _down(yaw: float) -> np.ndarray:
    """Rotation matrix of `sim.robot.down(yaw)`, the hand pointing straight down turned by `yaw`."""
    x, y, z, w = sim_robot.down(yaw)  # Bullet's quaternion order; MuJoCo's puts w first
    mat = np.zeros(9)
    mujoco.mju_quat2Mat(mat, np.array([w, x, y, z]))
    return mat.reshape(3, 3)


class Arm(sim_robot.Arm):
    """The Panda of a MuJoCo scene, stepped by the world's clock."""

    def __init__(self, scene: Scene, data: mujoco.MjData, step: Callable[[], None], limits: Robot):
        m = self.m = scene.model
        self.d = data
        self.step = step
        self.limits = limits
        arm = [m.joint(f"{ROBOT}panda_joint{k}") for k in range(1, 8)]
        fingers = [m.joint(ROBOT + f) for f in FINGERS]
        self._qadr = np.array([j.qposadr[0] for j in arm])
        self._dofs = np.array([j.dofadr[0] for j in arm])
        self._fadr = np.array([j.qposadr[0] for j in fingers])
        self._acts = np.array([m.actuator(f"{ROBOT}panda_joint{k}").id for k in range(1, 8)])
        self._facts = np.array([m.actuator(ROBOT + f).id for f in FINGERS])
        self._lower = m.jnt_range[[j.id for j in arm], 0].copy()
        self._upper = m.jnt_range[[j.id for j in arm], 1].copy()
        self._rest = np.array(sim_robot.HOME_Q)
        self._speed = np.array([scene.limits[f"panda_joint{k}"][1] for k in range(1, 8)]) * limits.joint_speed
        self._finger_speed = scene.limits[FINGERS[0]][1]
        self._tool = m.body(ROBOT + TOOL_BODY).id
        self._twin = mujoco.MjData(m)
        self._jacp = np.zeros((3, m.nv))
        self._jacr = np.zeros((3, m.nv))
        self.yaw = 0.0
        self.fingers = 0.0

    # -- time zero -----------------------------------------------------------
    def set_home(self) -> None:
        """Put the arm at its home pose, fingers closed, the motors' references there (time zero only)."""
        self.d.qpos[self._qadr] = sim_robot.HOME_Q
        self.d.qpos[self._fadr] = 0.0
        self.d.ctrl[self._acts] = sim_robot.HOME_Q
        self.d.ctrl[self._facts] = 0.0
        mujoco.mj_kinematics(self.m, self.d)
        self.home = self.tool()
        self.yaw = 0.0
        self._command(sim_robot.HOME_Q)
        self.set_fingers(0.0)

    # -- state ---------------------------------------------------------------
    def tool(self) -> np.ndarray:
        return self.d.xpos[self._tool].copy()

    def finger_gap(self) -> float:
        return float(self.d.qpos[self._fadr].sum())

    # -- motors --------------------------------------------------------------
    def _command(self, q) -> None:
        self._q = tuple(float(q[j]) for j in sim_robot.ARM_JOINTS)

    def _fingers(self, opening: float, speed: float, force: float) -> None:
        self.fingers = opening
        self._finger_cmd_speed = speed
        self._finger_force = force
        self.m.actuator_forcerange[self._facts] = (-force, force)
        kp, kv = finger_gains(force)
        self.m.actuator_gainprm[self._facts, 0] = kp
        self.m.actuator_biasprm[self._facts, 1:3] = (-kp, -kv)

    def drive(self) -> None:
        """Before a step: each motor's reference a step closer to its command, at its speed limit."""
        ctrl = self.d.ctrl
        ctrl[self._acts] += np.clip(np.array(self._q) - ctrl[self._acts], -self._speed * TIME_STEP,
                                    self._speed * TIME_STEP)
        step = self._finger_cmd_speed * TIME_STEP
        ctrl[self._facts] += np.clip(self.fingers - ctrl[self._facts], -step, step)

    # -- kinematics ------------------------------------------------------------
    def _solve(self, point: np.ndarray, yaw: float):
        return self._ik(self.d.qpos, point, yaw, sim_robot.IK_ITERATIONS)

    def _ik(self, seed: np.ndarray, point, yaw: float, iterations: int) -> np.ndarray:
        """Joint angles from `seed` (a whole qpos) toward the tool at `point` pointing down at `yaw`."""
        m, d = self.m, self._twin
        d.qpos[:] = seed
        goal = _down(yaw)
        point = np.asarray(point, dtype=float)
        q = d.qpos[self._qadr].copy()
        eye = np.eye(7)
        for _ in range(iterations):
            mujoco.mj_kinematics(m, d)
            e = goal @ d.xmat[self._tool].reshape(3, 3).T  # the rotation still to go; its axis x angle, small:
            err = np.array([*(point - d.xpos[self._tool]),
                            (e[2, 1] - e[1, 2]) / 2, (e[0, 2] - e[2, 0]) / 2, (e[1, 0] - e[0, 1]) / 2])
            if np.abs(err).max() < IK_TOLERANCE:
                break
            mujoco.mj_comPos(m, d)
            mujoco.mj_jacBody(m, d, self._jacp, self._jacr, self._tool)
            jac = np.vstack([self._jacp[:, self._dofs], self._jacr[:, self._dofs]])
            inv = jac.T @ np.linalg.solve(jac @ jac.T + IK_DAMPING**2 * np.eye(6), np.eye(6))
            dq = inv @ err + (eye - inv @ jac) @ (IK_REST_GAIN * (self._rest - q))
            q = np.clip(q + dq, self._lower, self._upper)
            d.qpos[self._qadr] = q
        return q

    def reachable(self, target, yaw: float) -> bool:
        """Can the tool reach `target` pointing down at `yaw`? (the twin, from home, no collisions)."""
        seed = self.d.qpos.copy()
        seed[self._qadr] = sim_robot.HOME_Q
        self._ik(seed, target, yaw, REACH_ITERATIONS)
        mujoco.mj_kinematics(self.m, self._twin)
        return math.dist(self._twin.xpos[self._tool], target) < sim_robot.REACH_TOL_M

    def close(self) -> None:
        """Nothing to release: the twin is freed with the world."""
