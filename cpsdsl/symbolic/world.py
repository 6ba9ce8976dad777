"""The symbolic backend of `cpsdsl.world.World`: kinematics instead of contact physics.

The state is what a `ground.Snapshot` is made of -- each entity's centre (its
box keeps the size the layout gives it), what it rests on, joint positions --
and the scenario's groundings are evaluated on it exactly as on PyBullet's.
Each skill moves bodies by a plain kinematic rule; what physics would decide
(too heavy to move, flung off the table) is declared in `symbolic.rules`.
A run takes milliseconds, so the agent loop, strategies and lessons can be
tested without a simulator; real-physics tests stay beside these.

Default kinematics (u = horizontal direction from the arm's base to the
target, theta = the approach angle as in `sim.skills`):

* push: a static body with a joint (a button) is pressed when the approach is
  steep (sin theta >= PRESS_SIN); a movable body and everything resting on it
  slides movement_magnitude * cos theta along u, then drops onto whatever is
  beneath its centre (another entity, the table, or the floor off the table);
  on a patch of the table with its own friction (a region's `friction`) it then
  coasts v^2 / (2 mu g) further (`_coast`).
* shake: a movable body is lifted LIFT_M and put back where it was; a static
  button is pressed from above as by push; another static body cannot be held.
* pick_place: the object (and what rests on it) is set on top of `onto`.
* uncover: whatever rests on the container goes to the table BESIDE_M from it.
* wait: nothing moves.
* pull: a joint the pull operates (`catalog.JointDef.affords`: a drawer's slide,
  a door's hinge, a lever's pivot) moves by the pull's horizontal part,
  movement_magnitude * cos theta (a revolute one by that over PULL_ARM_M, in
  rad); a movable body and its stack are dragged that far toward the robot and
  dropped; a static body without such a joint cannot be pulled.
* turn: a joint the turn operates (a knob's dial) turns by `angle`.
* press: a joint the press operates (a button's plunger) goes in by
  movement_magnitude, at most PRESS_TRAVEL_M.
* motion: the fingertip's stroke slides each movable body whose box it enters
  (by the stroke's horizontal part past the entry, then drops it), presses
  a static one it ends in going down, and tilts a lever it meets above its
  middle by the part of the stroke past the entry along the stick's tilt
  (`SymbolicWorld.tilt`), over PULL_ARM_M in rad; a pull tilts a lever by the
  hand's travel along the same direction (none for a lever turned sideways).
* motion_with: the same stroke made by the far end of an instrument held by
  its near end (a stick), so the hand stays the stick's length short of the
  waypoints; the stick is set down where its end stopped.

A moved joint stays within its limits, and one with a spring or a detent
springs back to rest once the latch feed has seen it moved.

Bodies pass through each other (no collisions besides support), targets more
than REACH_M from the arm's base or fallen below the table top cannot be
reached (a controller failure), `visible` is "not fallen below the table top"
(no camera frustum).  A skill takes SKILL_OVERHEAD_S plus its travel at its
rate in simulated time.  A body carried out of the workspace (a `travel` rule
with a large factor) makes the world diverge (`ground.check_physical`) as a
PyBullet world can: the skill fails with the reason, SKILL_OVERHEAD_S long,
and every observation raises WorldDiverged until the world is restored.
"""

from __future__ import annotations

import hashlib

import math
from dataclasses import dataclass
from pathlib import Path

from .. import catalog, layout
from ..ground import Body, Observer, Snapshot, WorldDiverged, joint_ranges, looks
from ..model import Model
from ..world import Observed, SkillResult, check_skills
from ..relations import ON_TABLE_TOL_M, REACH_M
from .rules import Rule, load_rules, outcome

PRESS_SIN = 0.7  # an approach at least this steep presses a button (about 45 deg from horizontal)
PRESS_TRAVEL_M = 0.008  # a press moves a plunger this far down (the PyBullet button's soft stop is 0.010)
PULL_ARM_M = 0.15  # a pull turns a revolute joint (a door, a lever) as if its handle were this far from the axis
LIFT_M = 0.10  # shake lifts its target this high
BESIDE_M = 0.15  # uncover puts the removed body this far from the container's centre
BESIDE_FREE_M = 0.10  # ... on a spot no other entity's centre is this close to
SKILL_OVERHEAD_S = 2.0  # simulated seconds a skill takes besides its travel (approach, grasp, way home)
APPROACH_SPEED = 0.10  # m/s for travel that no rate governs (as the arm's approach speed)
SUPPORT_TOL_M = 0.005  # a body rests on one whose top is this close below its bottom
GRAVITY = 9.81  # m/s^2, as sim.scene's
TOOL_HOLD_M = 0.03  # motion_with: the instrument is held this far in from its near end, steered this far in from its far one


class SkillFailure(Exception):
    """A controller failure of the symbolic skills."""


@dataclass(frozen=True)
class Token:
    pos: tuple
    support: tuple
    joints: tuple
    latched: frozenset
    start: tuple


class SymbolicWorld(Observed):
    """A world model's entities moved kinematically, observed through the groundings."""

    @classmethod
    def options(cls, backend: str, rules=None, gui: bool = False) -> dict:
        """Declared outcome `rules`, a YAML file (named in reports) or `Rule`s; no window."""
        super().options(backend, None, gui)  # refuses a window
        if rules is None:
            return {}
        if isinstance(rules, (str, Path)):
            return {"rules": load_rules(Path(rules)), "rules_file": Path(rules).name}
        return {"rules": tuple(rules)}

    def __init__(self, model: Model, rules: tuple[Rule, ...] = (), gui: bool = False, rules_file: str | None = None):
        """`rules_file`: the name the rules were read from, for reports (`describe`)."""
        if gui:
            raise ValueError("the symbolic backend has no GUI")
        self.model = model
        self.rules = tuple(rules)
        self.rules_file = rules_file
        self.sim_time = 0.0
        self.entities = {e.name: e for e in model.entities}
        poses = layout.nominal_poses(model)
        self.half: dict[str, tuple[float, float, float]] = {}
        self.pos: dict[str, tuple[float, float, float]] = {}
        self.support: dict[str, str] = {}
        for name, e in self.entities.items():
            lo, hi = layout.aabb(e, poses[name])
            self.half[name] = tuple((h - low) / 2 for low, h in zip(lo, hi))
            self.pos[name] = (poses[name].x, poses[name].y, poses[name].z)
            self.support[name] = poses[name].support
        self.joints = {key: 0.0 for key in joint_ranges(model)}
        self._looks = looks(model)
        self._touching: frozenset[str] = frozenset()  # entities the gripper touches (only while a skill runs)
        self.observer = Observer(model)
        self._start = dict(self.pos)
        self.snapshot()
        self._zero = self.save()

    # -- the World interface ---------------------------------------------------------
    def describe(self) -> dict[str, str]:
        """Kinematics plus declared rules: which rules (by name and content) decided the outcomes."""
        digest = hashlib.sha256(repr(self.rules).encode()).hexdigest()
        return {"backend": "symbolic", "engine": "cpsdsl symbolic kinematics and declared rules",
                "rules_file": self.rules_file or f"{len(self.rules)} rules given as objects", "rules_sha256": digest}

    def perceive(self) -> Snapshot:
        bodies = {n: _body(p, self.half[n]) for n, p in self.pos.items()}
        supports = frozenset(self.support.items())
        contacts = {frozenset(s) for s in supports} | {frozenset((n, catalog.ROBOT_WORD)) for n in self._touching}
        floor = self.model.table.height - ON_TABLE_TOL_M
        return Snapshot(
            bodies=bodies, contacts=frozenset(contacts), supports=supports, joints=dict(self.joints),
            visible=frozenset(n for n, b in bodies.items() if b.pos[2] >= floor), start=dict(self._start),
            robot_base=(self.model.robot.x, self.model.robot.y), table_top=self.model.table.height,
            locations={loc.name: (loc.x, loc.y) for loc in self.model.locations},
            regions={r.name: (r.x0, r.y0, r.x1, r.y1) for r in self.model.regions},
            joint_ranges=joint_ranges(self.model), looks=self._looks)

    def run_skill(self, skill: str, bound: dict[str, str], values: dict[str, float | str]) -> SkillResult:
        """The skill's kinematics under the first declared rule that matches, in one call."""
        rule = outcome(self.rules, skill, self.model, bound, values, self.joints)
        try:
            sim_s = SKILLS[skill](Context(self, rule), bound, values)
            ok, message = True, ""
        except SkillFailure as e:
            sim_s, ok, message = SKILL_OVERHEAD_S, False, str(e)
        except WorldDiverged as e:  # seen by the latch feed mid-skill (a `travel` rule flung a body away):
            # the action fails, as on PyBullet; the world stays diverged, so the agent's next observation
            # raises too and nothing is concluded from it (the episode is never solved)
            sim_s, ok, message = SKILL_OVERHEAD_S, False, str(e)
        finally:
            self._touching = frozenset()
        self.sim_time += sim_s
        return SkillResult(ok, sim_s, message)

    def save(self) -> Token:
        return Token(tuple(self.pos.items()), tuple(self.support.items()), tuple(self.joints.items()),
                     frozenset(self.observer.latched), tuple(self._start.items()))

    def restore(self, token: Token) -> None:
        self.pos, self.support, self.joints = dict(token.pos), dict(token.support), dict(token.joints)
        self.observer.latched.clear()
        self.observer.latched.update(token.latched)
        self._start = dict(token.start)

    def discard(self, token: Token) -> None:
        """Nothing to free: a token is plain data."""

    def reset(self) -> None:
        self.restore(self._zero)

    def close(self) -> None:
        """Nothing to close."""

    # -- kinematics ------------------------------------------------------------------------
    def feed(self) -> None:
        """Let latch memory see the state in the middle of a skill (a press, a lift)."""
        self.observer.observe(self.snapshot())

    def stack(self, name: str) -> list[str]:
        """`name` and everything resting on it, directly or not."""
        out = [name]
        for n in out:
            out.extend(m for m, s in sorted(self.support.items()) if s == n and m not in out)
        return out

    def shift(self, names, dx: float, dy: float, dz: float) -> None:
        for n in names:
            x, y, z = self.pos[n]
            self.pos[n] = (x + dx, y + dy, z + dz)

    def top(self, name: str) -> float:
        return self.pos[name][2] + self.half[name][2]

    def bottom(self, name: str) -> float:
        return self.pos[name][2] - self.half[name][2]

    def over(self, name: str, x: float, y: float) -> bool:
        (cx, cy, _), (hx, hy, _) = self.pos[name], self.half[name]
        return abs(x - cx) <= hx and abs(y - cy) <= hy

    def on_table(self, x: float, y: float) -> bool:
        t = self.model.table
        return abs(x - t.x) <= t.sx / 2 and abs(y - t.y) <= t.sy / 2

    def drop(self, name: str) -> None:
        """Let `name` (with its stack) come to rest on what is beneath its centre."""
        x, y, _ = self.pos[name]
        carried = self.stack(name)
        below = [n for n in self.pos if n not in carried and self.over(n, x, y)
                 and self.top(n) <= self.bottom(name) + SUPPORT_TOL_M]
        if below:
            support = max(below, key=lambda n: (self.top(n), n))
            level = self.top(support)
        elif self.on_table(x, y):
            support, level = "table", self.model.table.height
        else:
            support, level = "floor", 0.0
        self.support[name] = support
        self.shift(carried, 0.0, 0.0, level - self.bottom(name))

    def fall(self, name: str) -> None:
        """`name` and its stack leave the table: onto the floor beside the table's edge."""
        t = self.model.table
        x, y, _ = self.pos[name]
        ux, uy = _unit(x - t.x, y - t.y) if (x, y) != (t.x, t.y) else (1.0, 0.0)
        edge = max(t.sx, t.sy) / 2 + max(self.half[name][:2])  # off the table along the way out from its centre
        self.shift(self.stack(name), t.x + edge * ux - x, t.y + edge * uy - y, 0.0)
        self.support[name] = "floor"
        self.shift(self.stack(name), 0.0, 0.0, -self.bottom(name))

    def reach(self, name: str) -> None:
        """SkillFailure unless the arm can get to `name`."""
        if name not in self.pos:
            raise SkillFailure(f"{name} is not in the world")
        x, y, _ = self.pos[name]
        far = math.hypot(x - self.model.robot.x, y - self.model.robot.y) > REACH_M
        if far or self.bottom(name) < self.model.table.height - ON_TABLE_TOL_M:
            raise SkillFailure(f"{name} at ({x:.2f}, {y:.2f}) is out of reach")

    def radial(self, name: str) -> tuple[float, float]:
        x, y, _ = self.pos[name]
        return _unit(x - self.model.robot.x, y - self.model.robot.y)

    def tilt(self, name: str, joint) -> tuple[float, float] | None:
        """The horizontal direction in which a revolute joint on a horizontal axis (a lever's pivot)
        moves its stick's top as its position grows: toward the robot (axis y) or to the stick's left
        (axis x) in the mechanism's frame, which faces the arm's base turned by the entity's yaw (as
        `sim.scene` stands it); None for any other joint."""
        if joint.kind != "revolute" or joint.axis == "z":
            return None
        ux, uy = self.radial(name)
        yaw = self.entities[name].yaw
        c, s = math.cos(yaw), math.sin(yaw)
        fx, fy = c * ux - s * uy, s * ux + c * uy  # the mechanism's x (its front faces -x)
        return (-fx, -fy) if joint.axis == "y" else (-fy, fx)

    def press(self, name: str) -> None:
        """Press the plunger of `name` (a joint that `press` operates) for a moment; its detent brings it back."""
        self.actuate(name, "press", lambda j: PRESS_TRAVEL_M)

    def actuate(self, name: str, skill: str, travel) -> bool:
        """Move each joint of `name` that `skill` operates by `travel(joint)` (m or rad), within its
        limits; a sprung or detented one springs back once the latch feed has seen it.  False if
        nothing moved."""
        moved = False
        defs = {j.name: j for j in catalog.SHAPES[self.entities[name].shape.kind].joints}
        for j in self.entities[name].joints:
            if skill not in defs[j.name].affords:
                continue
            delta = travel(j)
            key = (name, j.name)
            self.joints[key] = min(max(self.joints[key] + delta, j.lower), j.upper)
            moved = True
        if moved:
            self._touching = frozenset((name,))
            self.feed()
            for j in self.entities[name].joints:
                if j.spring > 0 or j.detent > 0:
                    self.joints[(name, j.name)] = 0.0
        return moved


def _unit(dx: float, dy: float) -> tuple[float, float]:
    n = math.hypot(dx, dy) or 1.0
    return dx / n, dy / n


def _body(pos, half) -> Body:
    return Body(pos, tuple(p - h for p, h in zip(pos, half)), tuple(p + h for p, h in zip(pos, half)))


# --------------------------------------------------------------------------
# Skills: (context, roles, SI parameters) -> simulated seconds, the signature of sim.skills' skills


@dataclass(frozen=True)
class Context:
    """What a symbolic skill may use, as `sim.skills.Context` is what a physical one may: the
    world, and the declared rule that decides this step (None: the kinematics alone)."""

    world: SymbolicWorld
    rule: Rule | None


def _common(w: SymbolicWorld, name: str, rule: Rule | None) -> bool:
    """Outcomes every skill shares; True when the rule has decided everything."""
    if rule is None or rule.then in ("default", "travel"):
        return False
    if rule.then == "fail":
        raise SkillFailure(f"{name}: the controller failed (declared rule)")
    if rule.then == "fall":
        w.fall(name)
    elif rule.then == "press":
        w.press(name)
    return True  # stuck, fall, press


def _slide(w: SymbolicWorld, target: str, distance: float) -> None:
    """Slide the target, and whatever rests on it, `distance` away from the arm's base
    (negative: toward it), then let it drop onto what is under it."""
    ux, uy = w.radial(target)
    w.shift(w.stack(target), distance * ux, distance * uy, 0.0)
    w.feed()
    w.drop(target)


def push(ctx: Context, roles: dict[str, str], params: dict) -> float:
    w = ctx.world
    target = roles["target"]
    w.reach(target)
    theta, magnitude, rate = params["orientation"], params["movement_magnitude"], params["rate"]
    took = SKILL_OVERHEAD_S + magnitude / rate
    w._touching = frozenset((target,))
    if _common(w, target, ctx.rule):
        return took
    if w.entities[target].static:
        if math.sin(theta) >= PRESS_SIN:
            w.press(target)
        return took
    travel = magnitude * math.cos(theta) * (ctx.rule.factor if ctx.rule else 1.0)
    _slide(w, target, travel)
    coast = _coast(w, target, rate, travel >= 0)
    if coast > 0:
        _slide(w, target, coast if travel >= 0 else -coast)
    return took


def _coast(w: SymbolicWorld, target: str, speed: float, forward: bool) -> float:
    """How far a pushed body slides on once the stroke stops, on a patch of the table with its own
    friction (a region's `friction`): v^2 / (2 mu g), v the push's rate and mu the patch's friction
    times the body's (PyBullet's product of the two), until it leaves the patch, where the table's
    friction stops it (or the table ends).  0 on the table's own surface, where it is a millimetre
    at most at the rates the domains declare, which the kinematics leaves out."""
    x, y, _ = w.pos[target]
    patch = next((r for r in w.model.regions if r.friction is not None and r.x0 <= x <= r.x1 and r.y0 <= y <= r.y1), None)
    if patch is None or patch.friction is None or w.support.get(target) != "table":
        return 0.0
    ux, uy = (k if forward else -k for k in w.radial(target))
    # the distance along (ux, uy) to the patch's edge, and to the table's (past it, the body falls)
    t = w.model.table
    to_patch = min(_exit(x, patch.x0, patch.x1, ux), _exit(y, patch.y0, patch.y1, uy))
    to_table = min(_exit(x, t.x - t.sx / 2, t.x + t.sx / 2, ux), _exit(y, t.y - t.sy / 2, t.y + t.sy / 2, uy))
    mu = patch.friction * w.entities[target].friction
    coast = speed ** 2 / (2 * mu * GRAVITY) if mu > 0 else math.inf
    return min(coast, to_patch) if to_patch < to_table else min(coast, to_table + max(w.half[target][:2]))


def _exit(at: float, lo: float, hi: float, u: float) -> float:
    """How far from `at` along a direction whose component is `u` the interval [lo, hi] ends."""
    return (hi - at) / u if u > 1e-12 else (lo - at) / u if u < -1e-12 else math.inf


def shake(ctx: Context, roles: dict[str, str], params: dict) -> float:
    w = ctx.world
    target = roles["target"]
    w.reach(target)
    took = SKILL_OVERHEAD_S + 2 * LIFT_M / APPROACH_SPEED + 4 * params["movement_magnitude"] / params["rate"]
    w._touching = frozenset((target,))
    if _common(w, target, ctx.rule):
        return took
    if w.entities[target].static:
        if any(k[0] == target for k in w.joints) and math.sin(params["orientation"]) >= PRESS_SIN:
            w.press(target)
            return took
        raise SkillFailure(f"grasp of {target} missed: it is fixed in place")
    carried = w.stack(target)
    w.shift(carried, 0.0, 0.0, LIFT_M)
    w.feed()
    w.shift(carried, 0.0, 0.0, -LIFT_M)
    return took


def pick_place(ctx: Context, roles: dict[str, str], params: dict) -> float:
    w = ctx.world
    obj, onto = roles["object"], roles["onto"]
    w.reach(obj)
    w.reach(onto)
    took = SKILL_OVERHEAD_S + 2 * LIFT_M / APPROACH_SPEED
    if _common(w, obj, ctx.rule):
        return took
    if w.entities[obj].static or onto in w.stack(obj):
        raise SkillFailure(f"grasp of {obj} missed" if w.entities[obj].static else f"{obj} cannot go onto {onto}")
    ox, oy, _ = w.pos[onto]
    x, y, _ = w.pos[obj]
    carried = w.stack(obj)
    # set down over the target's centre, on whatever lies highest there: the target itself, or a body
    # that has come to rest on it (a cover pushed onto the burner takes the cup placed there)
    level = max(w.top(n) for n in w.pos if n not in carried and (n == onto or w.over(n, ox, oy)))
    w.shift(carried, ox - x, oy - y, level - w.bottom(obj))
    w.drop(obj)
    return took


def uncover(ctx: Context, roles: dict[str, str], params: dict) -> float:
    w = ctx.world
    container = roles["container"]
    w.reach(container)
    took = SKILL_OVERHEAD_S
    lids = [n for n, s in sorted(w.support.items()) if s == container]
    if not lids or _common(w, lids[0], ctx.rule):
        return took
    for lid in lids:
        x, y = _free_spot(w, container, lid)
        cx, cy, _ = w.pos[lid]
        w.shift(w.stack(lid), x - cx, y - cy, w.model.table.height - w.bottom(lid))
        w.support[lid] = "table"
        took += 2 * LIFT_M / APPROACH_SPEED
    return took


def _free_spot(w: SymbolicWorld, container: str, lid: str) -> tuple[float, float]:
    """A spot on the table BESIDE_M from the container, clear of other entities: sideways first."""
    cx, cy, _ = w.pos[container]
    ux, uy = w.radial(container)
    for dx, dy in ((-uy, ux), (uy, -ux), (-ux, -uy), (ux, uy)):
        x, y = cx + BESIDE_M * dx, cy + BESIDE_M * dy
        clear = all(math.hypot(x - p[0], y - p[1]) >= BESIDE_FREE_M for n, p in w.pos.items() if n != lid)
        if clear and w.on_table(x, y):
            return x, y
    raise SkillFailure(f"no free spot beside {container} for {lid}")


def wait(ctx: Context, roles: dict[str, str], params: dict) -> float:
    if ctx.rule is not None and ctx.rule.then == "fail":
        raise SkillFailure("wait: the controller failed (declared rule)")
    return catalog.WAIT_S


def pull(ctx: Context, roles: dict[str, str], params: dict) -> float:
    w = ctx.world
    target = roles["target"]
    w.reach(target)
    took = SKILL_OVERHEAD_S + params["movement_magnitude"] / params["rate"]
    w._touching = frozenset((target,))
    if _common(w, target, ctx.rule):
        return took
    along = params["movement_magnitude"] * math.cos(params["orientation"])
    ux, uy = w.radial(target)

    def travel(j) -> float:
        # the hand goes `along` toward the robot: a lever's stick follows as far as it lies its way
        if j.kind == "prismatic":
            return along
        tilt = w.tilt(target, j)
        return along / PULL_ARM_M if tilt is None else -along * (tilt[0] * ux + tilt[1] * uy) / PULL_ARM_M

    if w.actuate(target, "pull", travel):
        return took
    if w.entities[target].static:
        raise SkillFailure(f"{target} is fixed in place and has no joint: nothing to pull")
    _slide(w, target, -along)
    return took


def turn(ctx: Context, roles: dict[str, str], params: dict) -> float:
    w = ctx.world
    target = roles["target"]
    w.reach(target)
    took = SKILL_OVERHEAD_S + abs(params["angle"]) / params["rate"]
    w._touching = frozenset((target,))
    if not _common(w, target, ctx.rule):
        w.actuate(target, "turn", lambda j: params["angle"])
    return took


def press(ctx: Context, roles: dict[str, str], params: dict) -> float:
    w = ctx.world
    target = roles["target"]
    w.reach(target)
    took = SKILL_OVERHEAD_S + params["movement_magnitude"] / params["rate"]
    w._touching = frozenset((target,))
    if not _common(w, target, ctx.rule):
        depth = min(params["movement_magnitude"], PRESS_TRAVEL_M)
        w.actuate(target, "press", lambda j: depth)
    return took


def motion(ctx: Context, roles: dict[str, str], params: dict) -> float:
    w = ctx.world
    """The fingertip's stroke from the `_from` waypoint to the `_to` one (the target's frame, `catalog.SKILLS`),
    its outcome as `_stroke` says."""
    target = roles["target"]
    w.reach(target)
    a, b = _waypoints(w, target, params)
    took = SKILL_OVERHEAD_S + math.dist(a, b) / params["rate"]
    if not _common(w, target, ctx.rule):
        _stroke(w, a, b, ())
    return took


def motion_with(ctx: Context, roles: dict[str, str], params: dict) -> float:
    w = ctx.world
    """Tool use: the instrument (a movable box) is held TOOL_HOLD_M in from its end nearer the arm's
    base and its far end (TOOL_HOLD_M in from that end) makes the motion's stroke, so the hand stays
    the stick's length short of it: the hand must be within REACH_M, the target need not be.  The
    stick is then set down with that point at the stroke's end, and dropped."""
    target, tool = roles["target"], roles["instrument"]
    if target not in w.pos:
        raise SkillFailure(f"{target} is not in the world")
    w.reach(tool)
    if w.entities[tool].static:
        raise SkillFailure(f"grasp of {tool} missed: it is fixed in place")
    hx, hy, _ = w.half[tool]
    ux, uy = w.radial(tool)
    long = (math.copysign(hx, ux), 0.0) if hx >= hy else (0.0, math.copysign(hy, uy))
    k = 2 * (1 - TOOL_HOLD_M / max(hx, hy))  # the steered point is this many half-lengths beyond the hand
    a, b = _waypoints(w, target, params)
    for x, y, _ in (a, b):
        if math.hypot(x - k * long[0] - w.model.robot.x, y - k * long[1] - w.model.robot.y) > REACH_M:
            raise SkillFailure(f"motion_with: the hand cannot hold {tool}'s end at ({x:.2f}, {y:.2f})")
    took = SKILL_OVERHEAD_S + 2 * LIFT_M / APPROACH_SPEED + math.dist(a, b) / params["rate"]
    if _common(w, target, ctx.rule):
        return took
    _stroke(w, a, b, (tool,))
    sx, sy, _ = w.pos[tool]
    tip = 1 - TOOL_HOLD_M / max(hx, hy)
    w.shift(w.stack(tool), b[0] - tip * long[0] - sx, b[1] - tip * long[1] - sy, LIFT_M)
    w.drop(tool)
    return took


def _waypoints(w: SymbolicWorld, target: str, q: dict) -> tuple[tuple, tuple]:
    """The `_from` and `_to` waypoints in the world: the target's frame at its top's centre."""
    (x, y, _), (ux, uy), top = w.pos[target], w.radial(target), w.top(target)
    a, b = ((x + q[f"x_{e}"] * ux - q[f"y_{e}"] * uy, y + q[f"x_{e}"] * uy + q[f"y_{e}"] * ux, top + q[f"z_{e}"])
            for e in ("from", "to"))
    return a, b


def _stroke(w: SymbolicWorld, a, b, skip) -> None:
    """What a stroke from a to b does (bodies in `skip` aside): each movable body whose box it enters
    slides, with its stack, by the horizontal part of the stroke past the entry, then drops, as a
    push slides its target; a static one that it ends in going down is pressed, as by a press (if a
    joint of it affords one); a static one met above its middle (a lever's stick) is tilted."""
    for name in sorted(w.pos):
        if name in skip:
            continue
        lo = tuple(p - h for p, h in zip(w.pos[name], w.half[name]))
        hi = tuple(p + h for p, h in zip(w.pos[name], w.half[name]))
        t = _entry(a, b, lo, hi)
        if t is None:
            continue
        w._touching = frozenset((name,))
        if w.entities[name].static:
            if b[2] < a[2] and all(low <= v <= h for v, low, h in zip(b, lo, hi)):
                w.actuate(name, "press", lambda j: PRESS_TRAVEL_M)
            elif a[2] + t * (b[2] - a[2]) >= w.pos[name][2]:
                dx, dy = (1 - t) * (b[0] - a[0]), (1 - t) * (b[1] - a[1])
                w.actuate(name, "pull", lambda j: _along(w.tilt(name, j), dx, dy) / PULL_ARM_M)
            continue
        w.shift(w.stack(name), (1 - t) * (b[0] - a[0]), (1 - t) * (b[1] - a[1]), 0.0)
        w.feed()
        w.drop(name)


def _along(tilt, dx: float, dy: float) -> float:
    """How far a stroke (dx, dy) drives a joint that tilts along `tilt` (0 for a joint that does not tilt)."""
    return 0.0 if tilt is None else dx * tilt[0] + dy * tilt[1]


def _entry(a, b, lo, hi) -> float | None:
    """The fraction of the segment a-b at which it enters the box lo-hi (0 if it starts inside), or None."""
    enter, leave = 0.0, 1.0
    for pa, pb, low, high in zip(a, b, lo, hi):
        d = pb - pa
        if abs(d) < 1e-12:
            if not low <= pa <= high:
                return None
            continue
        t1, t2 = sorted(((low - pa) / d, (high - pa) / d))
        enter, leave = max(enter, t1), min(leave, t2)
    return enter if enter <= leave else None


SKILLS = {"push": push, "shake": shake, "pick_place": pick_place, "uncover": uncover, "wait": wait,
          "pull": pull, "turn": turn, "press": press, "motion": motion, "motion_with": motion_with}
check_skills("symbolic", SKILLS)
