"""The arm: a Franka Panda with joint motors at its URDF limits, moved by IK.

Every motion is a straight Cartesian line of the tool point (the Panda's
`panda_grasptarget`, between the finger pads) at a given speed, tracked by
position-controlled joints whose force and speed are the URDF limits -- so a
push against something heavy really stalls.  IK runs every `IK_EVERY` steps
(it dominates the cost of a skill) and its target never leads the actual tool
point by more than `LEAD_M`: a stalled arm then keeps pressing instead of
winding its target up (PHYSICS-NOTES, pitfalls).  Bodies are never
teleported; joint states are set only at time zero.

Reachability is checked on a kinematic twin of the arm in a separate
physics client, so asking "can I get there?" never moves the real arm.
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np
import pybullet as p
import pybullet_data

from ..model import Robot
from .scene import STEPS_PER_S

URDF = "franka_panda/panda.urdf"
ARM_JOINTS = tuple(range(7))
FINGER_JOINTS = (9, 10)
TOOL_LINK = 11  # panda_grasptarget
HOME_Q = (0.0, -0.6, 0.0, -2.4, 0.0, 1.8, math.pi / 4)  # tool 0.37 m ahead, 0.42 m up, pointing down, yaw 0

IK_EVERY = 4  # steps between IK updates (1/60 s): IK dominates the cost of a skill
IK_ITERATIONS = 20  # fewer (5) changes how a stalled push bends the wrist: the heavy cover then slides off
LEAD_M = 0.05  # the IK target never runs further ahead of the tool than this
TRANSIT_SPEED = 0.30  # m/s, free-space moves between skill phases
APPROACH_SPEED = 0.10  # m/s, last centimetres before touching or grasping
CLEAR_Z_M = 0.20  # tool height above the table top for free-space moves
REACHED_M = 0.005  # a move has arrived when the tool is this close
SETTLE_MAX_S = 1.0  # longest wait for a move to arrive after its path ended
REACH_TOL_M = 0.01  # kinematic twin: an IK solution further off than this is unreachable

FINGER_OPEN_M = 0.04  # per finger (URDF limit)
GRIP_S = 0.8  # time given to the fingers to open or close fully
# the grip force, the fingers' closing speed and the arm's torque and speed limits are the world's
# (`model.Robot`: the Panda's own unless a novelty changed them)
GRIP_FORCE_N = Robot.grip_force  # per finger, the Panda's own (URDF effort limit; PHYSICS-NOTES: held at 20 N)
TIP_BELOW_TOOL_M = 0.011  # fingertip bottom below the tool point (measured on the URDF)


def down(yaw: float) -> tuple[float, float, float, float]:
    """Orientation of a hand pointing straight down, turned by `yaw` about the vertical."""
    return p.getQuaternionFromEuler((math.pi, 0.0, yaw))


def yaw_for_axis(axis_angle: float) -> float:
    """Hand yaw whose fingers close along the horizontal direction `axis_angle`.

    The fingers close along the hand's y axis, which points at yaw - 90 deg;
    the gripper is symmetric, so of the two solutions the one nearest the home
    yaw (0) is taken, keeping joint 7 inside its range.
    """
    yaw = axis_angle + math.pi / 2
    return (yaw + math.pi / 2) % math.pi - math.pi / 2


class Arm:
    """The Panda in the world's client, stepped by the world's clock."""

    def __init__(self, client: int, body: int, base: tuple[float, float, float], step: Callable[[], None],
                 limits: Robot):
        self.client = client
        self.body = body
        self.step = step
        self.limits = limits
        info = [p.getJointInfo(body, j, physicsClientId=client) for j in range(p.getNumJoints(body, physicsClientId=client))]
        movable = [i for i in info if i[2] != p.JOINT_FIXED]
        self._lower = [i[8] for i in movable]
        self._upper = [i[9] for i in movable]
        self._ranges = [u - lo for lo, u in zip(self._lower, self._upper)]
        self._rest = list(HOME_Q) + [FINGER_OPEN_M] * len(FINGER_JOINTS)
        self._force = [info[j][10] * limits.joint_torque for j in ARM_JOINTS]
        self._speed = [info[j][11] * limits.joint_speed for j in ARM_JOINTS]
        self._finger_speed = info[FINGER_JOINTS[0]][11]
        self.yaw = 0.0
        self.fingers = 0.0  # commanded opening per finger
        self._twin_client = p.connect(p.DIRECT)
        self._twin = p.loadURDF(
            f"{pybullet_data.getDataPath()}/{URDF}", base, useFixedBase=True, physicsClientId=self._twin_client
        )

    # -- time zero -----------------------------------------------------------
    def set_home(self) -> None:
        """Put the arm at its home pose, fingers closed (time zero only)."""
        for j, q in zip(ARM_JOINTS, HOME_Q):
            p.resetJointState(self.body, j, q, physicsClientId=self.client)
        for j in FINGER_JOINTS:
            p.resetJointState(self.body, j, 0.0, physicsClientId=self.client)
        self.home = self.tool()
        self.yaw = 0.0
        self._command(HOME_Q)
        self.set_fingers(0.0)

    # -- state ---------------------------------------------------------------
    def tool(self) -> np.ndarray:
        """Actual position of the tool point (forward kinematics of the current joint state)."""
        s = p.getLinkState(self.body, TOOL_LINK, computeForwardKinematics=True, physicsClientId=self.client)
        return np.array(s[4])

    def finger_gap(self) -> float:
        """Distance between the finger pads (m)."""
        return sum(p.getJointState(self.body, j, physicsClientId=self.client)[0] for j in FINGER_JOINTS)

    def command_state(self) -> tuple:
        """What the motors are told, for saving alongside the physics state."""
        return (self._q, self.yaw, self.fingers, self._finger_cmd_speed, self._finger_force)

    def restore_commands(self, state: tuple) -> None:
        """Re-issue exactly the motor commands saved with `command_state`."""
        q, self.yaw, fingers, speed, force = state
        self._command(q)
        self._fingers(fingers, speed, force)

    # -- motors --------------------------------------------------------------
    def _command(self, q) -> None:
        self._q = tuple(q[j] for j in ARM_JOINTS)
        for j in ARM_JOINTS:
            p.setJointMotorControl2(
                self.body, j, p.POSITION_CONTROL, targetPosition=q[j], force=self._force[j],
                maxVelocity=self._speed[j], physicsClientId=self.client,
            )

    def set_fingers(self, opening: float, force: float = GRIP_FORCE_N) -> None:
        """Fingers toward `opening` at `force` per finger (a skill's grip, GRIP_FORCE_N being the
        Panda's own), as strong as the world's gripper allows (`Robot.grip_force` against the
        Panda's); closing at the world's grip speed, opening at the URDF's."""
        self._fingers(opening, self.limits.grip_speed if opening < self.fingers else self._finger_speed,
                      force * self.limits.grip_force / GRIP_FORCE_N)

    def _fingers(self, opening: float, speed: float, force: float) -> None:
        self.fingers = opening
        self._finger_cmd_speed = speed
        self._finger_force = force
        for j in FINGER_JOINTS:
            p.setJointMotorControl2(
                self.body, j, p.POSITION_CONTROL, targetPosition=opening, force=force, maxVelocity=speed,
                physicsClientId=self.client,
            )

    def _aim(self, point: np.ndarray, yaw: float) -> None:
        """Command the joints toward `point`, at most LEAD_M ahead of the tool."""
        tool = self.tool()
        lead = point - tool
        n = float(np.linalg.norm(lead))
        if n > LEAD_M:
            point = tool + lead * (LEAD_M / n)
        self._command(self._solve(point, yaw))

    def _solve(self, point: np.ndarray, yaw: float):
        """Joint positions that put the tool at `point` pointing down at `yaw`, from the arm's state."""
        return p.calculateInverseKinematics(
            self.body, TOOL_LINK, point.tolist(), down(yaw), lowerLimits=self._lower, upperLimits=self._upper,
            jointRanges=self._ranges, restPoses=self._rest, maxNumIterations=IK_ITERATIONS, physicsClientId=self.client,
        )

    # -- motions -------------------------------------------------------------
    def move(self, target, speed: float, yaw: float | None = None, hold_s: float = 0.0, settle: bool = True,
             until: Callable[[], bool] | None = None) -> float:
        """Straight line of the tool from where it is to `target` at `speed` (m/s).

        After the path: hold `hold_s` pressing toward the target, then (if
        `settle`) wait up to SETTLE_MAX_S for arrival.  Returns the remaining
        distance to the target -- a stalled push simply ends short.  When
        `until()` turns true (asked at every IK update) the path ends there: the
        target becomes where the tool is (a poke that has reached its force).
        """
        target = np.asarray(target, dtype=float)
        start = self.tool()
        yaw0 = self.yaw
        yaw1 = yaw0 if yaw is None else yaw
        n = max(1, math.ceil(float(np.linalg.norm(target - start)) / speed * STEPS_PER_S))
        for k in range(1, n + 1):
            if k % IK_EVERY == 0 or k == n:
                if until is not None and until():
                    target = self.tool()
                    break
                s = k / n
                self._aim(start + s * (target - start), yaw0 + s * (yaw1 - yaw0))
            self.step()
        self.yaw = yaw1
        k = 0
        limit = round((hold_s + (SETTLE_MAX_S if settle else 0.0)) * STEPS_PER_S)
        while k < limit:
            if k % IK_EVERY == 0:
                if k >= hold_s * STEPS_PER_S and np.linalg.norm(self.tool() - target) < REACHED_M:
                    break
                self._aim(target, yaw1)
            self.step()
            k += 1
        return float(np.linalg.norm(self.tool() - target))

    def rotate(self, yaw: float, rate: float) -> None:
        """Turn the hand about the vertical to `yaw` at `rate` (rad/s), the tool point held where it is."""
        point = self.tool()
        yaw0 = self.yaw
        n = max(1, math.ceil(abs(yaw - yaw0) / rate * STEPS_PER_S))
        for k in range(1, n + 1):
            if k % IK_EVERY == 0 or k == n:
                self._aim(point, yaw0 + k / n * (yaw - yaw0))
            self.step()
        self.yaw = yaw

    def hold(self, seconds: float) -> None:
        for _ in range(round(seconds * STEPS_PER_S)):
            self.step()

    def grip(self, closed: bool, force: float = GRIP_FORCE_N) -> None:
        """Close (at `force` per finger, see `set_fingers`) or open the fingers and give them time to get there."""
        self.set_fingers(0.0 if closed else FINGER_OPEN_M, force)
        self.hold(GRIP_S)

    def travel(self, target, yaw: float, table_top: float) -> None:
        """Free-space move: up to the clear height, across above `target`, down onto it."""
        target = np.asarray(target, dtype=float)
        clear = table_top + CLEAR_Z_M
        tool = self.tool()
        if tool[2] < clear - REACHED_M:
            self.move((tool[0], tool[1], clear), TRANSIT_SPEED)
        self.move((target[0], target[1], max(clear, target[2])), TRANSIT_SPEED, yaw)
        self.move(target, APPROACH_SPEED)

    def go_home(self, table_top: float) -> None:
        """Retreat straight up, then back to the home pose."""
        tool = self.tool()
        clear = table_top + CLEAR_Z_M
        if tool[2] < clear - REACHED_M:
            self.move((tool[0], tool[1], clear), TRANSIT_SPEED)
        self.move(self.home, TRANSIT_SPEED, 0.0)

    # -- kinematics ------------------------------------------------------------
    def reachable(self, target, yaw: float) -> bool:
        """Can the tool reach `target` pointing down at `yaw`? (kinematic twin, no collisions)."""
        c, twin = self._twin_client, self._twin
        for j, q in zip(ARM_JOINTS, HOME_Q):
            p.resetJointState(twin, j, q, physicsClientId=c)
        q = p.calculateInverseKinematics(
            twin, TOOL_LINK, list(target), down(yaw), lowerLimits=self._lower, upperLimits=self._upper,
            jointRanges=self._ranges, restPoses=self._rest, maxNumIterations=200, residualThreshold=1e-6,
            physicsClientId=c,
        )
        for j in ARM_JOINTS:
            p.resetJointState(twin, j, q[j], physicsClientId=c)
        s = p.getLinkState(twin, TOOL_LINK, computeForwardKinematics=True, physicsClientId=c)
        return math.dist(s[4], target) < REACH_TOL_M

    def close(self) -> None:
        p.disconnect(self._twin_client)
