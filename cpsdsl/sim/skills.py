"""The action controllers: parameterised skills of `catalog.SKILLS`.

A skill reads only the world's geometry (through `Perception`) and moves the
arm (through `Arm`).  It never sees the novelty or what the outcome should
be: whether an action worked is judged afterwards from what the world shows.
A skill raises `SkillFailure` only for a controller failure -- a target the
arm cannot reach, a grasp that closed on nothing or lost its object.

Directions: `u` is the horizontal unit vector from the arm's base to the
object; an approach angle theta moves along d = cos(theta) u - sin(theta) z,
so 0 is away from the robot, 90 straight down, 180 toward the robot.  A pull
drags along -d: 0 toward the robot, 90 straight up.

The mechanism skills (pull, turn, press) act on the target's handle
(`Perception.handle`: a drawer's or door's pull tab, a lever's grip, a knob, a
button's plunger).  A pull grasps a drawer's or door's tab across and drags
along it, a turn grips a knob: both hold by the friction of the finger pads,
so whether a jammed drawer or a stiff knob follows the hand is decided by
contact physics and the grip force (measured: a drawer follows while its
joint friction stays below about 2 * grip).  A lever's round grip is hooked
instead (the pads slip off a post pulled across them), which drives the pivot
past its joint friction whatever the grip.  press stops advancing once the
arm's contact force on the target reaches its `force`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..catalog import WAIT_S
from ..ground import Body
from ..world import check_skills
from .perceive import Perception
from .robot import APPROACH_SPEED, GRIP_FORCE_N, GRIP_S, TIP_BELOW_TOOL_M, Arm, yaw_for_axis

PRE_CONTACT_M = 0.05  # push: start this far before the contact surface (PHYSICS-NOTES)
PUSH_HOLD_S = 0.5  # push: keep pressing at the end of the stroke
PUSH_PAD_M = 0.006  # push: a sideways push touches with the finger pad this far above the fingertip
PRE_GRASP_M = 0.06  # grasp: start the approach this far back along the approach direction
GRASP_DEPTH_M = 0.02  # grasp: finger pads close this far below the object's top ...
GRASP_FLOOR_M = 0.004  # ... but keep the fingertips this far above the object's bottom
GRASP_MIN_GAP_M = 0.004  # closed fingers closer than this hold nothing: grasp missed
LIFT_M = 0.10  # shake / pick_place: lift this high before moving the object
HELD_MIN_RISE_M = 0.03  # a lifted object that rose less than this has slipped out
PLACE_GAP_M = 0.005  # set an object down from this high above its support
SHAKE_CYCLES = 1  # shake: full oscillation cycles (centre, +A, -A, centre)
BESIDE_M = 0.15  # uncover: put the removed body this far from the container
BESIDE_FREE_M = 0.10  # uncover: a spot is free if no other entity centre is this close
PULL_HOLD_S = 0.3  # pull: keep pulling at the end of the stroke
TURN_HOLD_S = 0.3  # turn: keep the hand turned this long before letting go
TURN_CENTRE_YAW = 0.0  # turn: the hand's yaw half-way through a turn (joint 7 has about +-2.9 rad around it)
PRESS_HOLD_S = 0.5  # press: keep pressing at the end of the stroke
MOTION_HOLD_S = 0.3  # motion: keep pressing toward the `_to` waypoint at the end of the stroke
TOOL_HOLD_M = 0.03  # motion_with: grasp the instrument this far in from its end nearer the arm's base, and
# steer the point this far in from its far end
DOWN = np.array([0.0, 0.0, -1.0])


class SkillFailure(Exception):
    """A controller failure: unreachable target, missed or lost grasp."""


@dataclass
class Context:
    """What a skill may use: the arm and the world's geometry."""

    arm: Arm
    see: Perception


def _radial(ctx: Context, pos) -> np.ndarray:
    bx, by = ctx.see.robot_base
    phi = math.atan2(pos[1] - by, pos[0] - bx)
    return np.array([math.cos(phi), math.sin(phi), 0.0])


def _direction(u: np.ndarray, theta: float) -> np.ndarray:
    return math.cos(theta) * u + np.array([0.0, 0.0, -math.sin(theta)])


def _entry(body: Body, d: np.ndarray) -> np.ndarray:
    """Where a line along d through the body's centre enters its bounding box."""
    c = np.array(body.pos)
    half = (np.array(body.hi) - np.array(body.lo)) / 2
    t = min(half[i] / abs(d[i]) for i in range(3) if abs(d[i]) > 1e-9)
    return c - t * d


def _tangential_yaw(u: np.ndarray) -> float:
    """Yaw whose fingers close across the radial direction."""
    return yaw_for_axis(math.atan2(u[1], u[0]) + math.pi / 2)


def _grasp_yaw(ctx: Context, name: str, u: np.ndarray) -> float:
    """Close the fingers across the narrower flat-lying side of a box; across u for round bodies."""
    sides = ctx.see.box_axes(name)
    if not sides:
        return _tangential_yaw(u)
    side = min(sides, key=lambda v: math.hypot(v[0], v[1]))
    return yaw_for_axis(math.atan2(side[1], side[0]))


def _grasp_point(body: Body) -> np.ndarray:
    z = max(body.hi[2] - GRASP_DEPTH_M, body.lo[2] + TIP_BELOW_TOOL_M + GRASP_FLOOR_M)
    return np.array([body.pos[0], body.pos[1], z])


def _require(ctx: Context, points, yaw: float, what: str) -> None:
    for pt in points:
        if not ctx.arm.reachable(pt, yaw):
            raise SkillFailure(f"{what}: target ({pt[0]:.2f}, {pt[1]:.2f}, {pt[2]:.2f}) unreachable")


def _body(ctx: Context, name: str) -> Body:
    if name not in ctx.see.scene.bodies:
        raise SkillFailure(f"{name} is not in the world")
    return ctx.see.body(name)


def push(ctx: Context, roles: dict[str, str], params: dict[str, float]) -> None:
    """Closed gripper from PRE_CONTACT_M before the contact surface, through it by
    movement_magnitude along the approach angle at end-effector speed `rate`."""
    body = _body(ctx, roles["target"])
    u = _radial(ctx, body.pos)
    theta = params["orientation"]
    d = _direction(u, theta)
    # a sideways push meets the body with the finger pad, a push from above with the fingertip
    lift = np.array([0.0, 0.0, TIP_BELOW_TOOL_M - PUSH_PAD_M * abs(math.cos(theta))])
    contact = _entry(body, d) + lift
    pre = contact - PRE_CONTACT_M * d
    end = contact + params["movement_magnitude"] * d
    yaw = _tangential_yaw(u)
    _require(ctx, (pre, contact), yaw, "push")
    ctx.arm.grip(closed=True)
    ctx.arm.travel(pre, yaw, ctx.see.table_top)
    ctx.arm.move(end, params["rate"], hold_s=PUSH_HOLD_S, settle=False)


def _grasp(ctx: Context, name: str, theta: float) -> tuple[np.ndarray, np.ndarray]:
    """Approach `name` along theta with open fingers and close them on it; returns (grasp point, approach)."""
    body = _body(ctx, name)
    u = _radial(ctx, body.pos)
    d = _direction(u, theta)
    g = _grasp_point(body)
    _close_on(ctx, name, g, d, _grasp_yaw(ctx, name, u))
    return g, d


def _close_on(ctx: Context, name: str, g: np.ndarray, d: np.ndarray, yaw: float, force: float = GRIP_FORCE_N) -> None:
    """Come to the grasp point `g` along `d` with open fingers at `yaw` and close them at `force` per finger."""
    pre = g - PRE_GRASP_M * d
    _require(ctx, (pre, g), yaw, "grasp")
    ctx.arm.grip(closed=False)
    ctx.arm.travel(pre, yaw, ctx.see.table_top)
    ctx.arm.move(g, APPROACH_SPEED)
    ctx.arm.grip(closed=True, force=force)
    if ctx.arm.finger_gap() < GRASP_MIN_GAP_M:
        raise SkillFailure(f"grasp of {name} missed")


def _hold_here(ctx: Context) -> np.ndarray:
    """Aim the arm where the tool is now, and return that point: a handle held by the fingers cannot
    follow the few millimetres the approach stopped short, and pressing on toward them would spend
    the grip's friction on pushing the handle down."""
    here = ctx.arm.tool()
    ctx.arm.move(here, APPROACH_SPEED)
    return here


def _handle(ctx: Context, name: str) -> Body:
    _body(ctx, name)  # the entity must be there
    return ctx.see.handle(name)


def shake(ctx: Context, roles: dict[str, str], params: dict[str, float]) -> None:
    """Grasp along the approach angle, lift, oscillate horizontally with amplitude
    movement_magnitude at speed `rate` (frequency rate / 4A), put it back where it was."""
    name = roles["target"]
    g, d = _grasp(ctx, name, params["orientation"])
    top = g + np.array([0.0, 0.0, LIFT_M])
    ctx.arm.move(top, APPROACH_SPEED)
    u = _radial(ctx, g)
    a = params["movement_magnitude"]
    for _ in range(SHAKE_CYCLES):
        for point in (top + a * u, top - a * u, top):
            ctx.arm.move(point, params["rate"], settle=False)
    ctx.arm.move(top, APPROACH_SPEED)
    ctx.arm.move(g, APPROACH_SPEED)
    ctx.arm.grip(closed=False)
    ctx.arm.move(g - PRE_GRASP_M * d, APPROACH_SPEED)


def _carry(ctx: Context, name: str, x: float, y: float, support_top: float) -> None:
    """Grasp `name` from above and set it down with its bottom on `support_top` at (x, y)."""
    before = ctx.see.body(name)
    g, _ = _grasp(ctx, name, math.pi / 2)
    ctx.arm.move(g + np.array([0.0, 0.0, LIFT_M]), APPROACH_SPEED)
    held = ctx.see.body(name)
    if held.lo[2] - before.lo[2] < HELD_MIN_RISE_M:
        raise SkillFailure(f"{name} slipped out of the grasp")
    tool = ctx.arm.tool()
    offset = tool - np.array([held.pos[0], held.pos[1], held.lo[2]])
    place = np.array([x, y, support_top + PLACE_GAP_M]) + offset
    _require(ctx, (place,), ctx.arm.yaw, "place")
    ctx.arm.travel(place, ctx.arm.yaw, ctx.see.table_top)
    ctx.arm.grip(closed=False)
    ctx.arm.move(place + np.array([0.0, 0.0, LIFT_M]), APPROACH_SPEED)


def pick_place(ctx: Context, roles: dict[str, str], params: dict[str, float]) -> None:
    """Grasp the object from above and set it down on top of `onto`, centred."""
    onto = _body(ctx, roles["onto"])
    _carry(ctx, roles["object"], onto.pos[0], onto.pos[1], onto.hi[2])


def uncover(ctx: Context, roles: dict[str, str], params: dict[str, float]) -> None:
    """Lift whatever rests on the container and set it down on the table beside it."""
    name = roles["container"]
    c = _body(ctx, name)
    for k in ctx.see.resting_on(name):
        x, y = _free_spot(ctx, name, c)
        _carry(ctx, k, x, y, ctx.see.table_top)


def _free_spot(ctx: Context, container: str, c: Body) -> tuple[float, float]:
    """First spot BESIDE_M from the container (toward the robot, then to either side) clear of other entities."""
    u = _radial(ctx, c.pos)
    t = np.array([-u[1], u[0], 0.0])
    centre = np.array(c.pos)
    others = [b.pos for n, b in ctx.see.bodies().items() if n != container]
    for direction in (-u, t, -t, u):
        spot = centre + BESIDE_M * direction
        if all(math.hypot(spot[0] - o[0], spot[1] - o[1]) >= BESIDE_FREE_M for o in others):
            return float(spot[0]), float(spot[1])
    raise SkillFailure(f"no free spot beside {container}")


def pull(ctx: Context, roles: dict[str, str], params: dict[str, float]) -> None:
    """Grasp the handle from above at `grip` -- a pull tab across, a round grip (a lever's) from both
    sides along the pull, so the far finger hooks behind it -- and drag it movement_magnitude along
    -d(orientation) (0 = toward the robot, 90 = up) at `rate`, then let go."""
    name = roles["target"]
    h = _handle(ctx, name)
    u = _radial(ctx, h.pos)
    g = _grasp_point(h)
    hook = ctx.see.box_axes(name, ctx.see.scene.handles.get(name, -1)) is None
    _close_on(ctx, name, g, DOWN, yaw_for_axis(math.atan2(u[1], u[0])) if hook else _tangential_yaw(u), params["grip"])
    held = _hold_here(ctx)
    theta = params["orientation"]
    way = -math.cos(theta) * u + np.array([0.0, 0.0, math.sin(theta)])
    ctx.arm.move(held + params["movement_magnitude"] * way, params["rate"], hold_s=PULL_HOLD_S, settle=False)
    ctx.arm.grip(closed=False)


def turn(ctx: Context, roles: dict[str, str], params: dict[str, float]) -> None:
    """Grasp the handle from above at `grip` and turn the hand counter-clockwise by `angle` at `rate`
    (the turn centred on TURN_CENTRE_YAW, in the wrist's range), then let go."""
    name = roles["target"]
    h = _handle(ctx, name)
    angle = params["angle"]
    start = TURN_CENTRE_YAW - angle / 2
    _close_on(ctx, name, _grasp_point(h), DOWN, start, params["grip"])
    _hold_here(ctx)
    ctx.arm.rotate(start + angle, params["rate"])
    ctx.arm.hold(TURN_HOLD_S)
    ctx.arm.grip(closed=False)


def press(ctx: Context, roles: dict[str, str], params: dict[str, float]) -> None:
    """Closed gripper from PRE_CONTACT_M above the handle's top straight down at `rate`, at most
    movement_magnitude past it; once the contact force on the target reaches `force` the poke holds there."""
    name = roles["target"]
    h = _handle(ctx, name)
    top = np.array([h.pos[0], h.pos[1], h.hi[2] + TIP_BELOW_TOOL_M])
    pre = top - PRE_CONTACT_M * DOWN
    yaw = _tangential_yaw(_radial(ctx, h.pos))
    _require(ctx, (pre, top), yaw, "press")
    ctx.arm.grip(closed=True)
    ctx.arm.travel(pre, yaw, ctx.see.table_top)
    force = params["force"]
    ctx.arm.move(top + params["movement_magnitude"] * DOWN, params["rate"], hold_s=PRESS_HOLD_S, settle=False,
                 until=lambda: ctx.see.pressing(name) >= force)


def _waypoints(ctx: Context, body: Body, params: dict[str, float]) -> tuple[np.ndarray, np.ndarray]:
    """The `_from` and `_to` waypoints in the world: the target's frame (`catalog.SKILLS`) at its top's centre."""
    u = _radial(ctx, body.pos)
    across = np.array([-u[1], u[0], 0.0])
    top = np.array([body.pos[0], body.pos[1], body.hi[2]])
    a, b = (top + params[f"x_{end}"] * u + params[f"y_{end}"] * across + np.array([0.0, 0.0, params[f"z_{end}"]])
            for end in ("from", "to"))
    return a, b


def motion(ctx: Context, roles: dict[str, str], params: dict[str, float]) -> None:
    """The fingertips to the `_from` waypoint (a free-space travel), then straight to `_to` at `rate`,
    the fingers `opening` apart at `grip`; waypoints in the target's frame (see `catalog.SKILLS`).
    What the stroke does to whatever it meets is contact physics, as for a push."""
    body = _body(ctx, roles["target"])
    a, b = (w + np.array([0.0, 0.0, TIP_BELOW_TOOL_M]) for w in _waypoints(ctx, body, params))
    yaw = _tangential_yaw(_radial(ctx, body.pos))
    _require(ctx, (a, b), yaw, "motion")
    ctx.arm.set_fingers(params["opening"] / 2, params["grip"])
    ctx.arm.hold(GRIP_S)
    ctx.arm.travel(a, yaw, ctx.see.table_top)
    ctx.arm.move(b, params["rate"], hold_s=MOTION_HOLD_S, settle=False)


def _stick(ctx: Context, name: str, away_from) -> tuple[Body, np.ndarray]:
    """The instrument and its long horizontal half-extent, pointing away from the point `away_from`."""
    body = _body(ctx, name)
    sides = ctx.see.box_axes(name)
    if not sides:
        raise SkillFailure(f"{name} is no stick: not a box lying flat")
    half = np.array(max(sides, key=lambda v: math.hypot(v[0], v[1])))
    half[2] = 0.0
    return body, (half if np.dot(half, np.array(body.pos) - np.asarray(away_from)) >= 0 else -half)


def motion_with(ctx: Context, roles: dict[str, str], params: dict[str, float]) -> None:
    """Tool use: grasp the instrument from above TOOL_HOLD_M in from its end nearer the arm's base at
    `grip`, lift it, then move the underside of its far end (TOOL_HOLD_M in from it) along the motion's stroke (the hand follows,
    offset by where the stick's far end is in the grasp, as measured once it is lifted); let go at
    the end.  Whether the stick stays in the grasp and what its end does is contact physics."""
    target, tool = _body(ctx, roles["target"]), roles["instrument"]
    base = np.array([*ctx.see.robot_base, 0.0])
    stick, half = _stick(ctx, tool, base)
    length = float(np.linalg.norm(half))
    g = _grasp_point(stick) - half * (1.0 - TOOL_HOLD_M / length)
    _close_on(ctx, tool, g, DOWN, _grasp_yaw(ctx, tool, _radial(ctx, stick.pos)), params["grip"])
    ctx.arm.move(ctx.arm.tool() + np.array([0.0, 0.0, LIFT_M]), APPROACH_SPEED)
    held, half = _stick(ctx, tool, ctx.arm.tool())
    if held.lo[2] - stick.lo[2] < HELD_MIN_RISE_M:
        raise SkillFailure(f"{tool} slipped out of the grasp")
    tip = np.array(held.pos) + half * (1.0 - TOOL_HOLD_M / length)
    tip[2] = held.lo[2]
    offset = tip - ctx.arm.tool()
    a, b = (w - offset for w in _waypoints(ctx, target, params))
    _require(ctx, (a, b), ctx.arm.yaw, "motion_with")
    ctx.arm.travel(a, ctx.arm.yaw, ctx.see.table_top)
    ctx.arm.move(b, params["rate"], hold_s=MOTION_HOLD_S, settle=False)
    ctx.arm.grip(closed=False)


def wait(ctx: Context, roles: dict[str, str], params: dict[str, float]) -> None:
    """Hold still for WAIT_S simulated seconds."""
    ctx.arm.hold(WAIT_S)


Skill = Callable[[Context, dict[str, str], dict[str, float]], None]

SKILLS: dict[str, Skill] = {
    "push": push,
    "shake": shake,
    "pick_place": pick_place,
    "uncover": uncover,
    "wait": wait,
    "pull": pull,
    "turn": turn,
    "press": press,
    "motion": motion,
    "motion_with": motion_with,
}
check_skills("pybullet", SKILLS)
