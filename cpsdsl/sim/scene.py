"""Model -> PyBullet scene: floor, table, the Panda on its pedestal, and every entity.

The pedestal's top is the arm's base (`Model.robot_base`): level with the table
top, unless a novelty raised or lowered the table under the arm.

Entities are generated from jinja2 URDF templates (box, cylinder, plate,
button, and `mechanism` for drawer, door, lever and knob; an OBJ asset in
`assets.mesh_urdf`, which the checker measured it in) into a private
temporary directory (unique per process, removed once loaded) and spawned at
their nominal `layout` poses; a URDF asset is loaded from its checked text
(`assets.loadable`: its meshes by absolute path, so not from the current directory),
scaled as a whole, with the entity's mass spread over its links; the world
then lets the stack settle.  Mass, friction, restitution, colour and
static/free come from the model: a static entity has a fixed base.  Friction of a contact pair is the product of the
two bodies' values (Bullet's rule).

A joint has one motor in PyBullet, set here from the entity's `model.Joint`:
with a detent, a position motor holds it at rest with up to detent + friction
(the button's plunger, PHYSICS-NOTES); otherwise a velocity motor at zero speed
with up to `friction` is its Coulomb friction.
PyBullet has no joint springs, and its (URDF) damping is explicit: on a light
part, damping of 1 Nms/rad or more sent the joint to PyBullet's speed limit
(damping * dt / I > 2 diverges).  So `Scene.sprung` lists every joint with a
spring or damping, and before every step the world applies the spring's
-spring * q as a torque, and damping as the joint's motor: the motor that
holds it at rest (friction, or detent + friction) may use damping * |v| more,
v its speed the step before.  A motor is solved with the step's other forces
and never reverses the joint, so a heavily damped part creeps at the speed
where damping balances what drives it, as a damper does
(`Scene.apply_joint_forces`).  Like friction, it cannot hold against a finger
hooked behind the part.  Measured: the motors hold against forces on the
handle, among them the friction of finger pads, but not against a finger
hooked behind it, whose contact impulses moved a drawer as freely with 300 N
of joint friction as with 2 N; so a pull takes a drawer's or door's tab
across, between the pads (`sim.skills.pull`).
"""

from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import jinja2
import pybullet as p
import pybullet_data

from .. import assets, catalog, layout
from ..catalog import SHAPES
from ..model import Entity, Joint, Model, Region, Table

STEPS_PER_S = 240  # fixed time step 1/240 s (PHYSICS-NOTES: the light-cover fact depends on it; frozen)
TIME_STEP = 1.0 / STEPS_PER_S
GRAVITY = 9.81
SPAWN_GAP_M = 0.001  # bodies start this far above their support, then settle

PEDESTAL_M = 0.20  # the arm stands on a static block this wide, its top level with the table top
PATCH_SHOWN_M = 0.0005  # a patch's slab (drawn, never touched) lies this thin on the table top
ON_PATCH_M = 0.005  # a body whose bottom is this close to the table top, centre over a patch, slides on it

BUTTON_PLUNGER_MASS = 0.02
HANDLE_LINK = "handle"  # the link of a mechanism a skill grasps or pokes (the button's plunger)
PART_MASS = {"drawer": 0.4, "door": 0.3, "lever": 0.08, "knob": 0.05}  # kg of a mechanism's moving part
HANDLE_MASS = 0.03  # kg of a handle post fixed to a part
DOOR_THICKNESS_M = 0.015
LEVER_STICK_M = 0.016  # the stick's square section
LEVER_GRIP_M = 0.04  # length of the grip (the handle) on the stick's end
# a joint's axis in the mechanism's frame (x away from the robot), signed so that positive is the shape's way
AXIS_XYZ = {("drawer", "x"): "-1 0 0", ("door", "z"): "0 0 -1", ("lever", "y"): "0 -1 0", ("lever", "x"): "-1 0 0",
            ("knob", "z"): "0 0 1"}

_TEMPLATES = jinja2.Environment(
    loader=jinja2.FileSystemLoader(Path(__file__).parent / "templates"),
    undefined=jinja2.StrictUndefined,
    autoescape=False,
)


@dataclass(frozen=True)
class Scene:
    """Body ids of a built scene, and the names perception reports them by."""

    client: int
    robot: int
    table: int
    floor: int
    bodies: dict[str, int]  # entity name -> body id
    joints: dict[tuple[str, str], int]  # (entity, joint name) -> joint index
    names: dict[int, str]  # body id -> entity name, "robot", "table" or "floor"
    robot_base: tuple[float, float, float]
    handles: dict[str, int] = field(default_factory=dict)  # entity -> index of its HANDLE_LINK
    sprung: tuple[Sprung, ...] = ()  # every joint with a spring or damping
    patches: tuple[Region, ...] = ()  # the regions with their own friction
    surface: dict[int, tuple[float, int]] = field(default_factory=dict)  # movable body -> (its friction, links)
    table_top: float = 0.0
    table_friction: float = 0.0

    def apply_joint_forces(self) -> None:
        """The springs' torques and the dampers' motors for the next step (PyBullet clears torques after each)."""
        for j in self.sprung:
            q, v = p.getJointState(j.body, j.index, physicsClientId=self.client)[:2]
            if j.joint.spring:
                p.setJointMotorControl2(j.body, j.index, p.TORQUE_CONTROL, force=-j.joint.spring * q,
                                        physicsClientId=self.client)
            if j.joint.damping:
                _hold(j.body, j.index, j.joint, j.joint.damping * abs(v), self.client)

    def apply_surfaces(self) -> None:
        """The friction of a patch under each body that rests there, for the next step.  Bullet
        gives a contact the product of its two bodies' frictions, so a body whose centre is over a
        patch, its bottom on the table top, has its own friction scaled by patch / table while it is
        there: against the table it slides as on the patch (and grips the fingers that much less)."""
        for body, (own, links) in self.surface.items():
            (x, y, _), _ = p.getBasePositionAndOrientation(body, physicsClientId=self.client)
            bottom = p.getAABB(body, physicsClientId=self.client)[0][2]
            wanted = own
            for r in self.patches:
                if r.friction is not None and r.x0 <= x <= r.x1 and r.y0 <= y <= r.y1:
                    if bottom <= self.table_top + ON_PATCH_M and self.table_friction > 0:
                        wanted = own * r.friction / self.table_friction
                    break
            if not math.isclose(p.getDynamicsInfo(body, -1, physicsClientId=self.client)[1], wanted, rel_tol=1e-6):
                for link in range(-1, links):
                    p.changeDynamics(body, link, lateralFriction=wanted, physicsClientId=self.client)


@dataclass(frozen=True)
class Sprung:
    """A joint the world sets every step: its spring (toward rest) and its damping (against its speed)."""

    body: int
    index: int
    joint: Joint


def _hold(body: int, index: int, j: Joint, extra: float, client: int) -> None:
    """The joint's motor: held at rest with up to detent + friction (a detent, the button's
    plunger: PHYSICS-NOTES), else slowed with up to friction (Coulomb friction); `extra` more."""
    if j.detent > 0:
        p.setJointMotorControl2(body, index, p.POSITION_CONTROL, targetPosition=0.0,
                                force=j.detent + j.friction + extra, physicsClientId=client)
    else:
        p.setJointMotorControl2(body, index, p.VELOCITY_CONTROL, targetVelocity=0.0, force=j.friction + extra,
                                physicsClientId=client)


def _box_inertia(m: float, sx: float, sy: float, sz: float) -> tuple[float, float, float]:
    return (m / 12 * (sy**2 + sz**2), m / 12 * (sx**2 + sz**2), m / 12 * (sx**2 + sy**2))


def _cylinder_inertia(m: float, r: float, h: float) -> tuple[float, float, float]:
    side = m / 12 * (3 * r**2 + h**2)
    return (side, side, m * r**2 / 2)


def _rgba(c) -> str:
    return " ".join(f"{v:g}" for v in c)


def _box(e: Entity, d: dict, common: dict) -> tuple[str, float]:
    text = _TEMPLATES.get_template("box.urdf.j2").render(
        **common, sx=d["sx"], sy=d["sy"], sz=d["sz"], inertia=_box_inertia(common["mass"], d["sx"], d["sy"], d["sz"]))
    return text, d["sz"] / 2


def _plate(e: Entity, d: dict, common: dict) -> tuple[str, float]:
    t = catalog.PLATE_THICKNESS_M
    text = _TEMPLATES.get_template("plate.urdf.j2").render(
        **common, sx=d["sx"], sy=d["sy"], sz=t, inertia=_box_inertia(common["mass"], d["sx"], d["sy"], t))
    return text, t / 2


def _cylinder(e: Entity, d: dict, common: dict) -> tuple[str, float]:
    text = _TEMPLATES.get_template("cylinder.urdf.j2").render(
        **common, r=d["r"], h=d["h"], inertia=_cylinder_inertia(common["mass"], d["r"], d["h"]))
    return text, d["h"] / 2


def _button(e: Entity, d: dict, common: dict) -> tuple[str, float]:
    s, mass = d["s"], common["mass"]
    hh = s * catalog.BUTTON_HOUSING_RATIO
    r = s * catalog.BUTTON_PLUNGER_RATIO
    length = hh  # the plunger reaches down into the housing (no self-collision within a body)
    text = _TEMPLATES.get_template("button.urdf.j2").render(
        name=e.name, s=s, housing_h=hh, housing_mass=mass,
        housing_inertia=_box_inertia(mass, s, s, hh), rgba=common["rgba"],
        plunger_r=r, plunger_len=length, plunger_z=hh / 2 + catalog.BUTTON_PROTRUSION_M - length / 2,
        plunger_mass=BUTTON_PLUNGER_MASS, plunger_inertia=_cylinder_inertia(BUTTON_PLUNGER_MASS, r, length),
        plunger_rgba=_rgba((0.85, 0.1, 0.1, 1.0)), travel=e.joints[0].upper,
    )
    return text, hh / 2


def _box_geom(sx: float, sy: float, sz: float) -> str:
    return f'<box size="{sx:g} {sy:g} {sz:g}"/>'


def _cylinder_geom(r: float, h: float) -> str:
    return f'<cylinder radius="{r:g}" length="{h:g}"/>'


def _mechanism(e: Entity, common: dict, base: tuple[float, float, float], part: dict, handle: dict | None) -> str:
    """URDF of a base box, a part on the entity's one joint and (if given) a handle post fixed to the part.
    `part` and `handle` hold the geometry (`geom`, `xyz` from the joint's origin, `inertia`)."""
    j = e.joints[0]
    mass = PART_MASS[e.shape.kind]
    values = dict(
        name=e.name, rgba=common["rgba"], base_geom=_box_geom(*base), base_mass=common["mass"],
        base_inertia=_box_inertia(common["mass"], *base),
        part_name="part" if handle else HANDLE_LINK, part_geom=part["geom"], part_xyz=part["xyz"], part_mass=mass,
        part_inertia=part["inertia"](mass), part_rgba=_rgba(_shade(e.color)),
        joint=j.name, kind=j.kind, joint_xyz=part["joint_xyz"], axis=AXIS_XYZ[(e.shape.kind, j.axis)],
        lower=repr(j.lower), upper=repr(j.upper), handle_geom=None,
    )
    if handle:
        values.update(handle_geom=handle["geom"], handle_xyz=handle["xyz"], handle_mass=HANDLE_MASS,
                      handle_inertia=handle["inertia"](HANDLE_MASS), handle_rgba=_rgba((0.15, 0.15, 0.15, 1.0)))
    return _TEMPLATES.get_template("mechanism.urdf.j2").render(**values)


def _shade(c) -> tuple[float, float, float, float]:
    """A moving part's colour: the body's, a little darker, so the part stands out."""
    return (c[0] * 0.7, c[1] * 0.7, c[2] * 0.7, c[3])


def _post(x: float, y: float, z_bottom: float, z_top: float) -> dict:
    """A vertical handle post from z_bottom to z_top, at (x, y) of the joint's frame."""
    h = z_top - z_bottom
    r = catalog.HANDLE_R_M
    return {"geom": _cylinder_geom(r, h), "xyz": f"{x:g} {y:g} {z_bottom + h / 2:g}",
            "inertia": lambda m: _cylinder_inertia(m, r, h)}


def _tab(x_face: float, y: float, z_top: float) -> dict:
    """A pull tab: a bar sticking out of a face at x_face toward the robot (-x), its top at z_top.
    A pull grasps it across and drags along its length, so creeping pads slide along the tab
    instead of off a post."""
    lx, ly, lz = catalog.TAB_LENGTH_M, catalog.TAB_WIDTH_M, catalog.TAB_HEIGHT_M
    return {"geom": _box_geom(lx, ly, lz), "xyz": f"{x_face - lx / 2:g} {y:g} {z_top - lz / 2:g}",
            "inertia": lambda m: _box_inertia(m, lx, ly, lz)}


def _drawer(e: Entity, d: dict, common: dict) -> tuple[str, float]:
    sx, sy, sz = d["sx"], d["sy"], d["sz"]
    px, py, pz = 0.9 * sx, 0.8 * sy, 0.6 * sz  # the drawer inside the cabinet, its front flush with the cabinet's
    part = {"geom": _box_geom(px, py, pz), "xyz": f"{-sx / 2 + px / 2:g} 0 {-0.1 * sz:g}", "joint_xyz": "0 0 0",
            "inertia": lambda m: _box_inertia(m, px, py, pz)}
    return _mechanism(e, common, (sx, sy, sz), part, _tab(-sx / 2, 0.0, sz / 2)), sz / 2


def _door(e: Entity, d: dict, common: dict) -> tuple[str, float]:
    sx, sy, sz = d["sx"], d["sy"], d["sz"]
    t = DOOR_THICKNESS_M
    # hinged at the front's left edge (+y); the panel reaches to the right, its tab near the free edge
    part = {"geom": _box_geom(t, sy, sz), "xyz": f"0 {-sy / 2:g} 0", "joint_xyz": f"{-sx / 2 - t / 2:g} {sy / 2:g} 0",
            "inertia": lambda m: _box_inertia(m, t, sy, sz)}
    handle = _tab(-t / 2, -sy + catalog.TAB_WIDTH_M, sz / 2)
    return _mechanism(e, common, (sx, sy, sz), part, handle), sz / 2


def _lever(e: Entity, d: dict, common: dict) -> tuple[str, float]:
    s, h = d["s"], d["h"]
    bz = s * catalog.LEVER_BASE_RATIO
    w = LEVER_STICK_M
    part = {"geom": _box_geom(w, w, h), "xyz": f"0 0 {h / 2:g}", "joint_xyz": f"0 0 {bz / 2:g}",
            "inertia": lambda m: _box_inertia(m, w, w, h)}
    handle = _post(0.0, 0.0, h - LEVER_GRIP_M, h)
    return _mechanism(e, common, (s, s, bz), part, handle), bz / 2


def _knob(e: Entity, d: dict, common: dict) -> tuple[str, float]:
    r, h = d["r"], d["h"]
    t = catalog.KNOB_BASE_M
    part = {"geom": _cylinder_geom(r, h), "xyz": f"0 0 {h / 2:g}", "joint_xyz": f"0 0 {t / 2:g}",
            "inertia": lambda m: _cylinder_inertia(m, r, h)}
    return _mechanism(e, common, (3 * r, 3 * r, t), part, None), t / 2


def _asset(e: Entity, d: dict, common: dict) -> tuple[str, float]:
    """A URDF asset is loaded from its file's checked text (placed and scaled by `_urdf_asset_frame`);
    an OBJ gets a URDF of its own around it, the mesh's box centred on the link's frame, as the checker
    measured it."""
    a = e.shape.asset
    if urdf_asset(e):
        return assets.loadable(a), d["sz"] / 2 - a.offset[2]
    text = assets.mesh_urdf(e.name, Path(a.path), a.scale, common["mass"],
                            _box_inertia(common["mass"], d["sx"], d["sy"], d["sz"]), a.offset, e.color)
    return text, d["sz"] / 2


# shape kind -> (entity, dims, common template values) -> (URDF text; the height of its base frame above its
# bottom); the joints of a shape (`catalog.SHAPES[kind].joints`) are its URDF's movable joints, by name
URDF = {"box": _box, "plate": _plate, "cylinder": _cylinder, "button": _button,
        "drawer": _drawer, "door": _door, "lever": _lever, "knob": _knob, "asset": _asset}
if set(URDF) != set(SHAPES):  # every shape of the language can be built (as Scenic checks its simulators)
    raise ImportError(f"sim.scene.URDF builds {sorted(URDF)}, but the shapes are {sorted(SHAPES)}")


def urdf(e: Entity) -> tuple[str, float]:
    """URDF text of an entity, and the height of its base frame above its bottom."""
    mass = 0.0 if e.static else e.mass
    return URDF[e.shape.kind](e, dict(e.shape.dims), {"name": e.name, "mass": mass, "rgba": _rgba(e.color)})


def _patch(r: Region, t: Table, tmp: Path, client: int) -> None:
    """The slab that shows a region with its own friction on the table, where it lies on it.  Nothing collides with it: a slab proud of the table top, however thin, stops a
    box pushed against its edge; `Scene.apply_surfaces` gives the friction instead."""
    x0, y0 = max(r.x0, t.x - t.sx / 2), max(r.y0, t.y - t.sy / 2)
    x1, y1 = min(r.x1, t.x + t.sx / 2), min(r.y1, t.y + t.sy / 2)
    if x0 >= x1 or y0 >= y1:
        return
    path = tmp / f"patch-{r.name}.urdf"
    path.write_text(_TEMPLATES.get_template("box.urdf.j2").render(
        name=f"patch_{r.name}", mass=0.0, rgba=_rgba((0.75, 0.9, 1.0, 1.0)), sx=x1 - x0, sy=y1 - y0,
        sz=PATCH_SHOWN_M, inertia=(0.0, 0.0, 0.0)))
    at = ((x0 + x1) / 2, (y0 + y1) / 2, t.height + PATCH_SHOWN_M / 2)
    body = p.loadURDF(str(path), at, useFixedBase=True, physicsClientId=client)
    p.setCollisionFilterGroupMask(body, -1, 0, 0, physicsClientId=client)


def build(model: Model, client: int) -> Scene:
    """Load floor, table, arm and entities into `client` (bodies not yet settled)."""
    data = pybullet_data.getDataPath()
    floor = p.loadURDF(f"{data}/plane.urdf", physicsClientId=client)
    t = model.table
    table_text = _TEMPLATES.get_template("box.urdf.j2").render(
        name="table", mass=0.0, rgba=_rgba((0.6, 0.45, 0.3, 1.0)), sx=t.sx, sy=t.sy, sz=t.height,
        inertia=(0.0, 0.0, 0.0),
    )
    base = model.robot_base()
    pedestal_text = _TEMPLATES.get_template("box.urdf.j2").render(
        name="pedestal", mass=0.0, rgba=_rgba((0.3, 0.3, 0.3, 1.0)), sx=PEDESTAL_M, sy=PEDESTAL_M, sz=base[2],
        inertia=(0.0, 0.0, 0.0),
    )
    robot = p.loadURDF(f"{data}/franka_panda/panda.urdf", base, useFixedBase=True, physicsClientId=client)
    poses = layout.nominal_poses(model)
    bodies: dict[str, int] = {}
    joints: dict[tuple[str, str], int] = {}
    handles: dict[str, int] = {}
    sprung: list[Sprung] = []
    with tempfile.TemporaryDirectory(prefix="cpsdsl-urdf-") as tmp:
        path = Path(tmp) / "table.urdf"
        path.write_text(table_text)
        table = p.loadURDF(str(path), (t.x, t.y, t.height / 2), useFixedBase=True, physicsClientId=client)
        p.changeDynamics(table, -1, lateralFriction=t.friction, physicsClientId=client)
        path = Path(tmp) / "pedestal.urdf"
        path.write_text(pedestal_text)
        pedestal = p.loadURDF(str(path), (base[0], base[1], base[2] / 2), useFixedBase=True, physicsClientId=client)
        patches = tuple(r for r in model.regions if r.friction is not None)
        for r in patches:
            _patch(r, t, Path(tmp), client)
        for e in model.entities:
            source, base_z = urdf(e)
            from_file = urdf_asset(e)
            path = Path(tmp) / f"{e.name}.urdf"
            path.write_text(source)
            at, yaw, scaling = spawn_pose(model, e, poses[e.name], base_z)
            body = p.loadURDF(str(path), at, p.getQuaternionFromEuler((0.0, 0.0, yaw)), useFixedBase=e.static,
                              globalScaling=scaling, physicsClientId=client)
            if from_file and not e.static:
                _spread_mass(body, e.mass, client)
            bodies[e.name] = body
            for link in range(-1, p.getNumJoints(body, physicsClientId=client)):
                p.changeDynamics(
                    body, link, lateralFriction=e.friction, restitution=e.restitution, physicsClientId=client
                )
            index = {p.getJointInfo(body, i, physicsClientId=client)[1].decode(): i
                     for i in range(p.getNumJoints(body, physicsClientId=client))}
            links = {p.getJointInfo(body, i, physicsClientId=client)[12].decode(): i for i in index.values()}
            if HANDLE_LINK in links:
                handles[e.name] = links[HANDLE_LINK]
            for j in e.joints:
                i = joints[(e.name, j.name)] = index[j.name]
                _hold(body, i, j, 0.0, client)
                if j.spring > 0 or j.damping > 0:
                    sprung.append(Sprung(body, i, j))
    names = {robot: "robot", table: "table", pedestal: "table", floor: "floor"}  # the pedestal is furniture
    names.update({b: n for n, b in bodies.items()})
    surface = {bodies[e.name]: (e.friction, p.getNumJoints(bodies[e.name], physicsClientId=client))
               for e in model.entities if not e.static} if patches else {}
    return Scene(client, robot, table, floor, bodies, joints, names, base, handles, tuple(sprung), patches, surface,
                 t.height, t.friction)


def spawn_pose(model: Model, e: Entity, pose: layout.Pose, base_z: float) -> tuple[tuple[float, float, float], float, float]:
    """Where the base frame of `e`'s URDF (`base_z` above its bottom) goes at its nominal `pose`, its
    yaw, and the factor it is scaled by: a free body SPAWN_GAP_M per stack level above its support,
    a shape that faces the robot turned toward the arm's base, then by its own yaw."""
    base = model.robot_base()
    bottom = pose.z - layout.height(e.shape) / 2
    gap = 0.0 if e.static else SPAWN_GAP_M * (1 + _stack_depth(model, e))
    yaw = e.yaw
    if SHAPES[e.shape.kind].faces_robot:  # its front (-x) toward the arm's base, then turned by its yaw
        yaw += math.atan2(pose.y - base[1], pose.x - base[0])
    at = (pose.x, pose.y, bottom + base_z + gap)
    if urdf_asset(e):
        at, scaling = _urdf_asset_frame(e, at, yaw)
        return at, yaw, scaling
    return at, yaw, 1.0


def urdf_asset(e: Entity) -> bool:
    """Is `e` a URDF asset (its own base frame, scale and masses, unlike every generated body)?"""
    return e.shape.kind == "asset" and e.shape.asset.path.lower().endswith(".urdf")


def _urdf_asset_frame(e: Entity, centre: tuple[float, float, float], yaw: float) -> tuple[tuple[float, float, float], float]:
    """Where a URDF asset's base frame goes so that its box is centred over `centre` (turned by
    `yaw`), and the factor it is scaled by."""
    a = e.shape.asset
    (ox, oy, _), c, s = a.offset, math.cos(yaw), math.sin(yaw)
    return (centre[0] - (c * ox - s * oy), centre[1] - (s * ox + c * oy), centre[2]), a.scale


def _spread_mass(body: int, mass: float, client: int) -> None:
    """The entity's mass over a URDF asset's links, in the proportions of the file's masses."""
    links = range(-1, p.getNumJoints(body, physicsClientId=client))
    own = {link: p.getDynamicsInfo(body, link, physicsClientId=client)[0] for link in links}
    total = sum(own.values())
    for link, m in own.items():
        share = m / total if total > 0 else 1 / len(own)
        p.changeDynamics(body, link, mass=mass * share, physicsClientId=client)


def _stack_depth(model: Model, e: Entity) -> int:
    """How many bodies `e` is stacked on (so each level of a stack gets its own spawn gap)."""
    depth = 0
    while e.placement.kind == "on" and depth < len(model.entities):
        e = model.entity(e.placement.ref)
        depth += 1
    return depth
