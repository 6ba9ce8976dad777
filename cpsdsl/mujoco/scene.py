"""Model -> MuJoCo scene: floor, table, the Panda on its pedestal, and every entity.

Every entity is the URDF the PyBullet backend loads (`sim.scene.urdf`), read by MuJoCo's own
URDF parser and placed where `sim.scene.spawn_pose` puts it; a free entity gets a free joint,
a static one is welded to the world.  The Panda is `pybullet_data`'s URDF, its `package://`
meshes resolved to that folder (10 bodies, 9 joints; collision meshes as their convex hulls).

Friction of a contact pair is the product of the two bodies' values, as Bullet has it (MuJoCo
would take the larger: a 0.05 cover on a 1.0 cup would grip like rubber).  So dynamic collision
is off and every pair of geoms that can touch is an explicit `pair` with its product: geoms of
different owners (an entity, the robot, the table with the pedestal, the floor), not both
welded to the world (Bullet makes no contacts between static bodies either) and not two of the
robot's (no self-collision, as in PyBullet).  A pair has no margin: MuJoCo 4.2 takes a pair's
`margin` as the distance at which it pushes and ignores its `gap`, so bodies would rest a margin
apart; contacts are then those of touching bodies (PyBullet's, those up to CONTACT_M apart).  The
robot's links have Bullet's default friction 0.5, its finger pads the URDF's 1.0 (with a little
torsional friction, FINGER_TORSION_M: MuJoCo's one contact point per pad would let a held box
pivot), the floor pybullet_data's plane's 1.0, the pedestal 0.5.

A region with a surface friction of its own (an icy patch) is a tile of the table top: the top
is cut along such regions' edges into flush boxes TABLE_TOP_M thick (`table_top`), each tile a
geom of the table with the region's friction or the table's, so a pair with a tile has the
product as anywhere else.  Where a body straddles a patch's edge its contacts on each tile have
that tile's friction; PyBullet instead gives the whole body the patch's while its centre is over
it (`sim.scene.Scene.apply_surfaces`), so a body wholly on a patch slides alike in both engines
and one half on it does not (docs/engines.md).

Bullet's motors are constraints with a force bound; MuJoCo's are actuators, stiff ones
explicitly integrated, and a velocity servo whose force is clamped loses its implicit damping
(measured: the fingers then chatter at +-0.8 m/s).  So a motor here is a position actuator with
its force limit: the arm's joints at the Panda's usual gains (ARM_KP), their references moved at
the joint's speed limit by the arm; the fingers, at each grip, stiff enough (`finger_gains`) to
push with that grip's full force on anything 2 x GRIP_TRAVEL wide or more (Bullet's finger motor
pushes with its force whatever the gap: with one stiffness for all grips, a 70 N grip on a 2 cm
tab pushed with 43 N), and bounded by the actuator's force range alone (MuJoCo's URDF reader makes
the finger joints' `effort` of 20 N their actuator force range, and capped every grip at 20 N:
the jammed drawer's 70 N pull held the tab with 20 N); a detent holding its joint at rest,
reaching the detent's force DETENT_TRAVEL from it (the button's plunger: PHYSICS-NOTES).
Joints take their springs (`stiffness`), damping and Coulomb friction (`frictionloss`) from
the model natively, the friction as hard as MuJoCo allows (FRICTION_SOLIMP: with the default
impedance a friction loss is soft, and a 70 N drawer crept open under the pads' 17 N).  Stiffness is integrated explicitly, so a light part gets the armature that
keeps its spring and detent stable at the time step (ARMATURE_STEPS).

Restitution, too, is Bullet's product of the two bodies' (the table, floor and robot have 0, so
only two bouncy entities bounce).  MuJoCo's contact is a spring-damper, critically damped by
default: a pair that bounces keeps the default stiffness and gets the damping ratio whose
half-cycle returns `e` of the speed (`damping_ratio`).  Not exact: the contact lets go when its
force reaches zero, a little before the spring is back at rest (measured: e = 0.25 comes out
0.33, 0.81 as 0.81).  A URDF asset is scaled as PyBullet's `globalScaling` scales it, every length
of the file, and has the entity's mass spread over its links as `sim.scene` does (`_fit_asset`).

The time step is PyBullet's 1/240 s (the arm's motions are timed in its steps), with the
implicit-fast integrator, elliptic friction cones (impratio IMPRATIO, for grasps) and several
contact points per convex pair (multi-CCD, on by default in MuJoCo 4); automatic reset on bad accelerations is off: a
diverged world must show as one (`ground.check_physical`), not start over silently.
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field

import mujoco
import numpy as np
import pybullet_data

from .. import layout
from ..model import Model
from ..sim import scene as sim_scene
from ..sim.robot import URDF as PANDA_URDF

TIME_STEP = sim_scene.TIME_STEP
GRAVITY = sim_scene.GRAVITY
IMPRATIO = 10.0
DEFAULT_FRICTION = 0.5  # Bullet's lateral friction of a link whose URDF names none
FLOOR_FRICTION = 1.0  # pybullet_data's plane.urdf
FINGER_FRICTION = 1.0  # the Panda URDF's finger pads
FINGER_TORSION_M = 0.005
FINGER_TIMECONST_STEPS = 2.0  # the pads' contacts as stiff as MuJoCo allows (time constant 2 steps)
FLOOR_RGBA = [0.75, 0.8, 0.9, 1.0]  # colours for the camera (`render`) only
TABLE_RGBA = [0.45, 0.3, 0.17, 1.0]
PATCH_RGBA = [0.75, 0.9, 1.0, 1.0]  # a region with its own friction, as PyBullet draws it
TABLE_TOP_M = 0.01  # thickness of the table top's tiles, where a region has its own friction
DETENT_TRAVEL = 0.002  # m or rad: a detent's actuator reaches its full force this far from rest
BOUNCE_TIMECONST_S = 0.02  # MuJoCo's default contact time constant: a bouncing pair keeps its stiffness
BOUNCE_ZETA_MIN = 1e-3  # the least damping ratio of a bouncing pair (restitution 0.997; 1 would be none)
FRICTION_SOLIMP = (0.999, 0.9999, 0.001, 0.5, 2.0)  # a joint's Coulomb friction as hard as MuJoCo allows
ARMATURE_STEPS = 2.0  # armature >= ARMATURE_STEPS * stiffness * dt^2: stiffness stays stable
ARM_KP = (4500.0,) * 4 + (2000.0,) * 3  # N m/rad of joints 1-7 (MuJoCo Menagerie's Panda), damping a tenth
ARM_ARMATURE = 0.1  # kg m^2 of each arm joint's motor (the Panda's rotors)
GRIP_TRAVEL = 0.005  # m: a finger pushes with the grip force this far short of its target
FINGER_KG = 0.1  # kg of a finger (the Panda URDF's)
ROBOT = "robot/"
FINGERS = ("panda_finger_joint1", "panda_finger_joint2")
TOOL_BODY = "panda_grasptarget"


@dataclass
class Scene:
    """The compiled model and the names perception reports its bodies by."""

    model: mujoco.MjModel
    bodies: dict[str, int]  # entity name -> its root body id
    links: dict[str, np.ndarray]  # entity name -> geom ids of all its bodies
    joints: dict[tuple[str, str], int]  # (entity, joint name) -> qpos address
    owner: list[str | None]  # geom id -> entity name, "robot", "table" or "floor"
    robot_base: tuple[float, float, float]
    limits: dict[str, tuple[float, float]]  # Panda joint name -> (effort, velocity) of its URDF
    handles: dict[str, int] = field(default_factory=dict)  # entity -> body id of its HANDLE_LINK


def _with_compiler(text: str, name: str) -> str:
    """URDF text that MuJoCo reads keeping every link a body (a handle, the tool point) and no visuals."""
    tagged, n = re.subn(r"(<robot\b[^>]*>)", r'\1<mujoco><compiler fusestatic="false" discardvisual="true"/></mujoco>',
                        text, count=1)
    if not n:
        raise ValueError(f"the URDF of {name} has no <robot> element")
    return tagged


def _panda() -> tuple[str, dict[str, tuple[float, float]]]:
    folder = f"{pybullet_data.getDataPath()}/{PANDA_URDF.rsplit('/', 1)[0]}"
    text = open(f"{pybullet_data.getDataPath()}/{PANDA_URDF}", encoding="utf-8").read()
    limits = {j.get("name"): (float(j.find("limit").get("effort")), float(j.find("limit").get("velocity")))
              for j in ET.fromstring(text).iter("joint") if j.find("limit") is not None}
    return _with_compiler(text.replace("package://", folder + "/"), "panda"), limits


def _yaw_quat(yaw: float) -> list[float]:
    return [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]


def build(model: Model) -> Scene:
    """The scene of `model`, compiled (bodies at their spawn poses, not yet settled)."""
    spec = mujoco.MjSpec()
    opt = spec.option
    opt.timestep = TIME_STEP
    opt.gravity = (0.0, 0.0, -GRAVITY)
    opt.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    opt.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    opt.impratio = IMPRATIO
    opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET
    friction: dict[str, float] = {}  # owner prefix of a body name -> friction of its geoms
    restitution: dict[str, float] = {}  # entity prefix -> its restitution (Bullet's default 0 elsewhere)

    floor = spec.worldbody.add_body(name="floor")
    floor.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 1], rgba=FLOOR_RGBA)
    t = model.table
    table = spec.worldbody.add_body(name="table", pos=[t.x, t.y, t.height / 2])
    cells = table_top(model)
    top = TABLE_TOP_M if cells else 0.0
    table.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[t.sx / 2, t.sy / 2, (t.height - top) / 2],
                   pos=[0.0, 0.0, -top / 2], rgba=TABLE_RGBA)
    surface: dict[str, float] = {}  # geom name -> friction of a table-top tile (a region's, or the table's)
    for k, (x0, y0, x1, y1, mu, region) in enumerate(cells):
        name = f"table_top{k}" + (f"_{region}" if region else "")
        table.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_BOX, size=[(x1 - x0) / 2, (y1 - y0) / 2, top / 2],
                       pos=[(x0 + x1) / 2 - t.x, (y0 + y1) / 2 - t.y, (t.height - top) / 2],
                       rgba=PATCH_RGBA if region else TABLE_RGBA)
        surface[name] = mu
    base = model.robot_base()
    half = sim_scene.PEDESTAL_M / 2
    pedestal = spec.worldbody.add_body(name="pedestal", pos=[base[0], base[1], base[2] / 2])
    pedestal.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[half, half, base[2] / 2])
    friction.update({"floor": FLOOR_FRICTION, "table": t.friction, "pedestal": DEFAULT_FRICTION})

    panda, limits = _panda()
    frame = spec.worldbody.add_frame(pos=list(base))
    frame.attach_body(mujoco.MjSpec.from_string(panda).worldbody.first_body(), ROBOT, "")
    friction[ROBOT] = DEFAULT_FRICTION

    poses = layout.nominal_poses(model)
    roots: dict[str, str] = {}
    for e in model.entities:
        text, base_z = sim_scene.urdf(e)
        at, yaw, scaling = sim_scene.spawn_pose(model, e, poses[e.name], base_z)
        child = mujoco.MjSpec.from_string(_with_compiler(text, e.name))
        if sim_scene.urdf_asset(e):
            _fit_asset(child, scaling, e.mass)
        frame = spec.worldbody.add_frame(pos=list(at), quat=_yaw_quat(yaw))
        root = frame.attach_body(child.worldbody.first_body(), f"{e.name}/", "")
        roots[e.name] = root.name
        if not e.static:
            root.add_freejoint()
        friction[f"{e.name}/"] = e.friction
        restitution[f"{e.name}/"] = e.restitution
        for j in e.joints:
            _mechanism_joint(spec, e.name, j)

    for b in spec.bodies:
        if b.name.startswith(ROBOT) and b.name != ROBOT + "panda_link0":
            b.gravcomp = 1.0  # the motors hold the arm up (within their torque: `actgravcomp` below)
    for i, j in enumerate(ROBOT + f"panda_joint{k}" for k in range(1, 8)):
        spec.joint(j).armature = ARM_ARMATURE
        act = spec.add_actuator(name=j, target=j, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_position(kp=ARM_KP[i], kv=ARM_KP[i] / 10)
        torque = limits[j[len(ROBOT):]][0] * model.robot.joint_torque  # as strong as the world's arm
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-torque, torque]
        spec.joint(j).actgravcomp = True  # as in PyBullet, holding the arm up spends the motor's torque
        spec.joint(j).actfrcrange = [-torque, torque]
    for f in FINGERS:
        act = spec.add_actuator(name=ROBOT + f, target=ROBOT + f, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_position(*finger_gains(model.robot.grip_force))
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-model.robot.grip_force, model.robot.grip_force]  # the arm sets each grip's force
        spec.joint(ROBOT + f).actfrclimited = mujoco.mjtLimited.mjLIMITED_FALSE  # not the URDF's 20 N: see above

    first = spec.compile()  # to know which bodies are welded to the world, before pairing geoms
    owners = [_owner(first.body(first.geom_bodyid[g]).name, model) for g in range(first.ngeom)]
    welded = [first.body_weldid[first.geom_bodyid[g]] == 0 for g in range(first.ngeom)]
    geoms = list(spec.geoms)
    for g, geom in enumerate(geoms):
        geom.name = geom.name or f"geom{g}"
        geom.contype = geom.conaffinity = 0
    mu = [surface.get(geoms[g].name, _friction(first.body(first.geom_bodyid[g]).name, friction))
          for g in range(first.ngeom)]
    bounce = [restitution.get(first.body(first.geom_bodyid[g]).name.split("/", 1)[0] + "/", 0.0)
              for g in range(first.ngeom)]
    fingers = {g for g in range(first.ngeom) if first.body(first.geom_bodyid[g]).name.endswith("finger")}
    for a in range(len(geoms)):
        for b in range(a + 1, len(geoms)):
            if owners[a] == owners[b] or (welded[a] and welded[b]):
                continue
            torsion = FINGER_TORSION_M if a in fingers or b in fingers else 0.0
            pair = spec.add_pair(geomname1=geoms[a].name, geomname2=geoms[b].name, condim=4 if torsion else 3,
                                 friction=[mu[a] * mu[b], mu[a] * mu[b], torsion, 0.0, 0.0])
            if torsion:
                pair.solref = [FINGER_TIMECONST_STEPS * TIME_STEP, 1.0]
            elif bounce[a] * bounce[b] > 0:
                zeta = max(damping_ratio(bounce[a] * bounce[b]), BOUNCE_ZETA_MIN)
                pair.solref = [BOUNCE_TIMECONST_S / zeta, zeta]  # the default stiffness, less damping
    m = spec.compile()

    bodies = {e.name: m.body(roots[e.name]).id for e in model.entities}
    links = {e.name: np.array([g for g in range(m.ngeom) if owners[g] == e.name], dtype=int) for e in model.entities}
    joints = {(e.name, j.name): int(m.jnt_qposadr[m.joint(f"{e.name}/{j.name}").id]) for e in model.entities
              for j in e.joints}
    handles = {e.name: m.body(f"{e.name}/{sim_scene.HANDLE_LINK}").id for e in model.entities
               if _has_body(m, f"{e.name}/{sim_scene.HANDLE_LINK}")}
    return Scene(m, bodies, links, joints, owners, base, limits, handles)


def _mechanism_joint(spec: mujoco.MjSpec, entity: str, j) -> None:
    """A mechanism's joint as the model declares it: spring, damping, friction, detent."""
    joint = spec.joint(f"{entity}/{j.name}")
    joint.stiffness = [j.spring, 0.0, 0.0]  # linear (MuJoCo 4 takes polynomial coefficients)
    joint.damping = [j.damping, 0.0, 0.0]
    joint.frictionloss = j.friction
    joint.solimp_friction = list(FRICTION_SOLIMP)
    kp = j.detent / DETENT_TRAVEL if j.detent > 0 else 0.0
    joint.armature = ARMATURE_STEPS * (kp + j.spring) * TIME_STEP**2
    if kp:
        act = spec.add_actuator(name=f"{entity}/{j.name}/detent", target=joint.name,
                                trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_position(kp=kp)
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-j.detent, j.detent]


def table_top(model: Model) -> list[tuple[float, float, float, float, float, str | None]]:
    """The table top's tiles when a region has a surface friction of its own, else none: the
    top cut along every such region's edges (clipped to the table) into rectangles, each (x0, y0,
    x1, y1, friction, region or None), a tile inside a region with its friction (the first
    region that holds it, as `sim.scene.Scene.apply_surfaces` takes the first), the others the
    table's.  Tiles flush with each other, so a body slides across their seams as on one top."""
    t = model.table
    patches = [r for r in model.regions if r.friction is not None]
    if not patches:
        return []
    lo_x, hi_x, lo_y, hi_y = t.x - t.sx / 2, t.x + t.sx / 2, t.y - t.sy / 2, t.y + t.sy / 2
    xs = sorted({lo_x, hi_x, *(min(max(v, lo_x), hi_x) for r in patches for v in (r.x0, r.x1))})
    ys = sorted({lo_y, hi_y, *(min(max(v, lo_y), hi_y) for r in patches for v in (r.y0, r.y1))})
    cells = []
    for x0, x1 in zip(xs, xs[1:]):
        for y0, y1 in zip(ys, ys[1:]):
            cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
            r = next((r for r in patches if r.x0 <= cx <= r.x1 and r.y0 <= cy <= r.y1), None)
            cells.append((x0, y0, x1, y1, t.friction if r is None else float(r.friction), r.name if r else None))
    return cells


def finger_gains(force: float) -> tuple[float, float]:
    """A finger's position gain and damping for a grip of `force`: the force GRIP_TRAVEL short of
    the target, critically damped on the finger."""
    kp = force / GRIP_TRAVEL
    return kp, 2 * math.sqrt(kp * FINGER_KG)


def damping_ratio(restitution: float) -> float:
    """The damping ratio of a contact's spring-damper whose half-cycle of a bounce ends at
    `restitution` times the speed it began with: e = exp(-zeta pi / sqrt(1 - zeta^2))."""
    if restitution <= 0:
        return 1.0  # critically damped: MuJoCo's default, no bounce
    log = math.log(restitution)
    return -log / math.sqrt(math.pi**2 + log**2)


def _fit_asset(child: mujoco.MjSpec, scale: float, mass: float) -> None:
    """A URDF asset as PyBullet loads it (`globalScaling`, then `sim.scene._spread_mass`): every
    length times `scale`, the entity's mass over the links in the proportions of the file's masses,
    each link's inertia following its mass and the square of the scale."""
    links = [b for b in child.bodies if b.name != "world"]
    total = sum(b.mass for b in links)
    for b in links:
        share = b.mass / total if total > 0 else 1 / len(links)
        grow = scale**2 * (mass * share / b.mass if b.mass > 0 else 1.0)
        b.pos = b.pos * scale
        b.ipos = b.ipos * scale
        b.mass = mass * share
        if math.isnan(b.fullinertia[0]):
            b.inertia = b.inertia * grow
        else:
            b.fullinertia = b.fullinertia * grow
    for g in child.geoms:
        g.pos = g.pos * scale
        if g.type != mujoco.mjtGeom.mjGEOM_MESH:
            g.size = g.size * scale
    for m in child.meshes:
        m.scale = m.scale * scale
    for j in child.joints:
        j.pos = j.pos * scale


def _has_body(m: mujoco.MjModel, name: str) -> bool:
    return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name) >= 0


def _owner(body: str, model: Model) -> str | None:
    if body.startswith(ROBOT):
        return "robot"
    if body in ("table", "pedestal"):
        return "table"  # the pedestal is furniture
    if body == "floor":
        return "floor"
    head = body.split("/", 1)[0]
    return head if any(e.name == head for e in model.entities) else None


def _friction(body: str, friction: dict[str, float]) -> float:
    if body.startswith(ROBOT):
        return FINGER_FRICTION if body.endswith("finger") else friction[ROBOT]
    if "/" in body:
        return friction[body.split("/", 1)[0] + "/"]
    return friction.get(body, DEFAULT_FRICTION)
