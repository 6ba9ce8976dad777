"""Model -> PyBullet scene: floor, table, the Panda on its pedestal, and every entity.

The pedestal's top is the arm's base (`Model.robot_base`): level with the table
top, unless a novelty raised or lowered the table under the arm.

Entities are generated from jinja2 URDF templates (box, cylinder, plate,
button) into a private temporary directory (unique per process, removed once
loaded) and spawned at their nominal `layout` poses; the world then lets the
stack settle.  Mass, friction, restitution, colour and static/free come from
the model: a static entity has a fixed base.  Friction of a contact pair is
the product of the two bodies' values (Bullet's rule).
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass
from pathlib import Path

import jinja2
import pybullet as p
import pybullet_data

from .. import layout
from .. import catalog
from ..catalog import SHAPES
from ..model import Entity, Model

STEPS_PER_S = 240  # fixed time step 1/240 s (PHYSICS-NOTES: the light-cover fact depends on it; frozen)
TIME_STEP = 1.0 / STEPS_PER_S
GRAVITY = 9.81
SPAWN_GAP_M = 0.001  # bodies start this far above their support, then settle

PEDESTAL_M = 0.20  # the arm stands on a static block this wide, its top level with the table top

BUTTON_SPRING_N = 8.0  # plunger held at rest by a position motor of this force (PHYSICS-NOTES)
BUTTON_TRAVEL_M = 0.010  # soft stop of the plunger (the arm's force can push past it)
BUTTON_PLUNGER_MASS = 0.02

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
        plunger_rgba=_rgba((0.85, 0.1, 0.1, 1.0)), travel=BUTTON_TRAVEL_M,
    )
    return text, hh / 2


# shape kind -> (entity, dims, common template values) -> (URDF text, height of its base frame above its bottom);
# the joints of a shape (`catalog.SHAPES[kind].joints`) are its URDF's movable joints, in order
URDF = {"box": _box, "plate": _plate, "cylinder": _cylinder, "button": _button}
if set(URDF) != set(SHAPES):  # every shape of the language can be built (as Scenic checks its simulators)
    raise ImportError(f"sim.scene.URDF builds {sorted(URDF)}, but the shapes are {sorted(SHAPES)}")


def urdf(e: Entity) -> tuple[str, float]:
    """URDF text of an entity, and the height of its base frame above its bottom."""
    mass = 0.0 if e.static else e.mass
    return URDF[e.shape.kind](e, dict(e.shape.dims), {"name": e.name, "mass": mass, "rgba": _rgba(e.color)})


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
    with tempfile.TemporaryDirectory(prefix="cpsdsl-urdf-") as tmp:
        path = Path(tmp) / "table.urdf"
        path.write_text(table_text)
        table = p.loadURDF(str(path), (t.x, t.y, t.height / 2), useFixedBase=True, physicsClientId=client)
        p.changeDynamics(table, -1, lateralFriction=t.friction, physicsClientId=client)
        path = Path(tmp) / "pedestal.urdf"
        path.write_text(pedestal_text)
        pedestal = p.loadURDF(str(path), (base[0], base[1], base[2] / 2), useFixedBase=True, physicsClientId=client)
        for e in model.entities:
            text, base_z = urdf(e)
            path = Path(tmp) / f"{e.name}.urdf"
            path.write_text(text)
            pose = poses[e.name]
            bottom = pose.z - layout.height(e.shape) / 2
            gap = 0.0 if e.static else SPAWN_GAP_M * (1 + _stack_depth(model, e))
            body = p.loadURDF(
                str(path), (pose.x, pose.y, bottom + base_z + gap), p.getQuaternionFromEuler((0.0, 0.0, e.yaw)),
                useFixedBase=e.static, physicsClientId=client,
            )
            bodies[e.name] = body
            for link in range(-1, p.getNumJoints(body, physicsClientId=client)):
                p.changeDynamics(
                    body, link, lateralFriction=e.friction, restitution=e.restitution, physicsClientId=client
                )
            for index, joint in enumerate(SHAPES[e.shape.kind].joints):  # springs hold every joint at rest
                joints[(e.name, joint)] = index
                p.setJointMotorControl2(
                    body, index, p.POSITION_CONTROL, targetPosition=0.0, force=BUTTON_SPRING_N, physicsClientId=client
                )
    names = {robot: "robot", table: "table", pedestal: "table", floor: "floor"}  # the pedestal is furniture
    names.update({b: n for n, b in bodies.items()})
    return Scene(client, robot, table, floor, bodies, joints, names, base)


def _stack_depth(model: Model, e: Entity) -> int:
    """How many bodies `e` is stacked on (so each level of a stack gets its own spawn gap)."""
    depth = 0
    while e.placement.kind == "on" and depth < len(model.entities):
        e = model.entity(e.placement.ref)
        depth += 1
    return depth
