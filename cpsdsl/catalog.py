"""What the language knows is built in: relations, measures, skills, shapes, units.

Plain data, read by the checker (to validate user text), by `ground` (which
evaluates relations) and by the backends (which implement the skills: each
backend's skill table is checked against SKILLS when it is imported).  Keeping
the signatures here lets `lang` validate without importing a simulator.
Relations and measures are defined with their implementations in `relations`,
shapes with their geometry here.  Built-ins import nothing else of the project.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

from .relations import MEASURES, RELATIONS  # noqa: F401  (each one defined next to its implementation)

WORKSPACE_M = 5.0  # every coordinate a scenario declares (robot, table, places, entities) lies within this of the origin

COMPARISONS = ("<", "<=", ">", ">=")


@dataclass(frozen=True)
class SkillSig:
    roles: tuple[str, ...]
    params: dict[str, str]  # parameter name -> dimension ("speed", "angle", "length", ...)
    doc: str
    # role -> where the arm must get to its body (`layout.ENVELOPES`, checked by `cpsdsl check`):
    # "grasp" (taken in the hand; a static body cannot be, so it is not checked), "place" (the hand
    # goes there with or for something: the grasp envelope), "push"
    reach: dict[str, str] = field(default_factory=dict)


SKILLS: dict[str, SkillSig] = {
    "push": SkillSig(
        ("target",),
        {"rate": "speed", "orientation": "angle", "movement_magnitude": "length"},
        "closed gripper moves to a pre-contact point and drives through the target along the approach "
        "angle (0 = away from the robot, 90 = straight down, 180 = toward the robot), "
        "movement_magnitude past contact, at end-effector speed rate",
        {"target": "push"},
    ),
    "shake": SkillSig(
        ("target",),
        {"rate": "speed", "orientation": "angle", "movement_magnitude": "length"},
        "grasp the target from the approach angle, lift, oscillate with amplitude movement_magnitude "
        "at a frequency set by rate, place back",
        {"target": "grasp"},
    ),
    "pick_place": SkillSig(
        ("object", "onto"),
        {},
        "grasp the object from above and set it down on top of `onto`",
        {"object": "grasp", "onto": "place"},
    ),
    "uncover": SkillSig(
        ("container",),
        {},
        "lift whatever rests on the container and set it down on the table beside it (nothing to do if nothing rests on it)",
        {"container": "place"},
    ),
    "wait": SkillSig(
        (),
        {},
        "hold still for WAIT_S simulated seconds; the action's success is what the world shows afterwards",
    ),
    "pull": SkillSig(
        ("target",),
        {"rate": "speed", "orientation": "angle", "movement_magnitude": "length", "grip": "force"},
        "grasp the target's handle from above, the fingers closing across the pull at force grip, and drag it "
        "movement_magnitude along the approach angle (0 = toward the robot, 90 = straight up) at speed rate; "
        "what holds the handle is the grip's friction",
    ),
    "turn": SkillSig(
        ("target",),
        {"rate": "angular_speed", "angle": "angle", "grip": "force"},
        "grasp the target's handle from above at force grip and turn the hand by angle about the vertical "
        "(counter-clockwise seen from above) at angular speed rate; what turns the handle is the grip's friction",
    ),
    "press": SkillSig(
        ("target",),
        {"rate": "speed", "force": "force", "movement_magnitude": "length"},
        "closed gripper straight down onto the target's handle at speed rate, at most movement_magnitude past "
        "contact, and no harder than force: once the contact force reaches it the poke holds where it is",
    ),
    "motion": SkillSig(
        ("target",),
        {"x_from": "length", "y_from": "length", "z_from": "length", "x_to": "length", "y_to": "length", "z_to": "length",
         "opening": "length", "grip": "force", "rate": "speed"},
        "a new controller for searches to shape (issue 23): the fingertips go to the waypoint (x, y, z)_from, then "
        "in a straight line to (x, y, z)_to at speed rate, the fingers held `opening` apart at force grip. Waypoints are in the "
        "target's frame: x along the arm's base-to-target direction, y across it (to the left seen from the "
        "base), z up from the target's top, at its centre; defaults well above everything make it a no-op",
        {"target": "push"},
    ),
    "motion_with": SkillSig(
        ("target", "instrument"),
        {"x_from": "length", "y_from": "length", "z_from": "length", "x_to": "length", "y_to": "length", "z_to": "length",
         "grip": "force", "rate": "speed"},
        "the motion with a tool (issue 23): grasp the instrument (a stick lying on the table) by its end nearer the "
        "arm's base at force grip and lift it; then its far end, the hand's extension, goes to the waypoint "
        "(x, y, z)_from and in a straight line to (x, y, z)_to at speed rate, in the target's frame as for motion; "
        "then the stick is set down. The target may lie beyond the arm's reach, the instrument may not",
        {"instrument": "grasp"},
    ),
}

# Units a controller parameter may carry, with the factor to SI and the dimension.
UNITS: dict[str, tuple[float, str]] = {
    "m/s": (1.0, "speed"),
    "cm/s": (0.01, "speed"),
    "mm/s": (0.001, "speed"),
    "deg": (3.141592653589793 / 180.0, "angle"),
    "rad": (1.0, "angle"),
    "m": (1.0, "length"),
    "cm": (0.01, "length"),
    "mm": (0.001, "length"),
    "deg/s": (3.141592653589793 / 180.0, "angular_speed"),
    "rad/s": (1.0, "angular_speed"),
    "s": (1.0, "time"),
    "Hz": (1.0, "frequency"),
    "N": (1.0, "force"),
    "Nm": (1.0, "torque"),
    "N/m": (1.0, "stiffness"),
    "Nm/rad": (1.0, "angular_stiffness"),
    "Ns/m": (1.0, "damping"),
    "Nms/rad": (1.0, "angular_damping"),
    "kg": (1.0, "mass"),
}

PLATE_THICKNESS_M = 0.01
BUTTON_HOUSING_RATIO = 0.5  # housing height = s * ratio
BUTTON_PLUNGER_RATIO = 0.25  # plunger radius = s * ratio
BUTTON_PROTRUSION_M = 0.008  # plunger top above the housing at rest; closed Panda fingertips overhang the plunger
# and stop on the housing rim, so a press travels about 1 mm less than this (4 mm gave 3 mm: never pressed)


JOINT_KINDS = ("revolute", "prismatic")
# What each joint property measures, per joint kind: (dimension, SI unit) -- for checking a unit and for the docs.
JOINT_DIMENSIONS: dict[str, dict[str, tuple[str, str]]] = {
    "prismatic": {"limits": ("length", "m"), "friction": ("force", "N"), "damping": ("damping", "Ns/m"),
                  "spring": ("stiffness", "N/m"), "detent": ("force", "N")},
    "revolute": {"limits": ("angle", "rad"), "friction": ("torque", "Nm"), "damping": ("angular_damping", "Nms/rad"),
                 "spring": ("angular_stiffness", "Nm/rad"), "detent": ("torque", "Nm")},
}


@dataclass(frozen=True)
class JointDef:
    """A joint a shape has, with its defaults (SI: m or rad, N or Nm).

    The position is 0 at rest, positive the way the shape says (a plunger's
    travel down, a drawer's pull out).  friction: Coulomb friction of the joint;
    damping: resistance per unit of speed; spring: restoring stiffness toward
    rest; detent: the largest force that holds the joint at rest (it snaps back
    once that force is gone, as the button's plunger does)."""

    name: str
    kind: str  # one of JOINT_KINDS
    axes: tuple[str, ...]  # the axes (x, y, z of the mechanism's frame: x away from the robot, z up) it may
    # turn about or slide along, the default first
    lower: float
    upper: float
    friction: float = 0.0
    damping: float = 0.0
    spring: float = 0.0
    detent: float = 0.0
    doc: str = ""
    affords: tuple[str, ...] = ()  # the skills that operate it, in the symbolic backend's kinematics
    # (in PyBullet, physics decides what moves it)


@dataclass(frozen=True)
class ShapeKind:
    """A shape of the language: its dimensions (metres, in the order the text gives them),
    its full height and footprint, and the joints it has.  A backend
    builds the body (PyBullet: `sim.scene.URDF`, checked against this table on import);
    `layout` stacks bodies with the height and footprint.  A mechanism's sizes may be
    left out (`drawer()`: `defaults` gives them); one with a front (`faces_robot`) stands
    turned about the vertical so that its front faces the arm's base."""

    dims: tuple[str, ...]
    height: Callable[[dict[str, float]], float]
    footprint: Callable[[dict[str, float]], tuple[float, float]]
    joints: tuple[JointDef, ...] = ()
    doc: str = ""
    defaults: tuple[float, ...] = ()
    faces_robot: bool = False
    round: bool = False  # its footprint is a disc: turning it about the vertical changes nothing
    file: bool = False  # its body is read from a file (`asset("duck_vhacd.urdf", scale=0.08)`): the text gives
    # the file and a `scale`, and its dims are the box `cpsdsl check` measures in PyBullet (`cpsdsl.assets`)


BUTTON_DETENT_N = 8.0  # the plunger is held at rest with up to this force (PHYSICS-NOTES: 8 N)
BUTTON_TRAVEL_M = 0.010  # soft stop of the plunger (the arm's force can push past it)
TAB_LENGTH_M = 0.10  # a drawer's or door's pull tab sticks this far out of its front, toward the robot
TAB_WIDTH_M = 0.02
TAB_HEIGHT_M = 0.04  # its top is level with the top of the front
HANDLE_R_M = 0.012  # radius of a lever's grip
LEVER_BASE_RATIO = 0.5  # lever(s, h): the base is s x s x s * ratio, the stick h long on top of it
KNOB_BASE_M = 0.01  # thickness of the plate a knob turns on


def _deg(v: float) -> float:
    return v * 3.141592653589793 / 180.0


SHAPES: dict[str, ShapeKind] = {
    "box": ShapeKind(("sx", "sy", "sz"), lambda d: d["sz"], lambda d: (d["sx"], d["sy"]), doc="a cuboid"),
    "cylinder": ShapeKind(("r", "h"), lambda d: d["h"], lambda d: (2 * d["r"], 2 * d["r"]), doc="an upright cylinder",
                          round=True),
    "plate": ShapeKind(("sx", "sy"), lambda d: PLATE_THICKNESS_M, lambda d: (d["sx"], d["sy"]),
                       doc="a thin static box, PLATE_THICKNESS_M thick"),
    "button": ShapeKind(("s",), lambda d: d["s"] * BUTTON_HOUSING_RATIO + BUTTON_PROTRUSION_M,
                        lambda d: (d["s"], d["s"]),
                        joints=(JointDef("plunger", "prismatic", ("z",), 0.0, BUTTON_TRAVEL_M, detent=BUTTON_DETENT_N,
                                         doc="the plunger's travel down into the housing", affords=("press",)),),
                        doc="a square housing with a spring-loaded plunger (joint `plunger`, its travel down)"),
    "drawer": ShapeKind(("sx", "sy", "sz"), lambda d: d["sz"], lambda d: (d["sx"] + TAB_LENGTH_M, d["sy"]),
                        joints=(JointDef("slide", "prismatic", ("x",), 0.0, 0.12, friction=2.0,
                                         doc="how far the drawer is pulled out toward the robot", affords=("pull",)),),
                        faces_robot=True, defaults=(0.16, 0.20, 0.10),
                        doc="a cabinet with a drawer (joint `slide`, pulled out toward the robot) and a pull tab "
                            "sticking out of its front"),
    "door": ShapeKind(("sx", "sy", "sz"), lambda d: d["sz"], lambda d: (d["sx"] + TAB_LENGTH_M, d["sy"]),
                      joints=(JointDef("hinge", "revolute", ("z",), 0.0, _deg(90), friction=0.2,
                                       doc="the door's opening angle, swinging toward the robot", affords=("pull",)),),
                      faces_robot=True, defaults=(0.14, 0.20, 0.12),
                      doc="a cupboard whose front is a door on a vertical hinge at its left edge (joint `hinge`), "
                          "a pull tab near the free edge"),
    "lever": ShapeKind(("s", "h"), lambda d: d["s"] * LEVER_BASE_RATIO + d["h"],
                       lambda d: (d["s"], d["s"]),
                       joints=(JointDef("pivot", "revolute", ("y", "x"), _deg(-45), _deg(45), friction=0.05,
                                        spring=0.5, doc="the stick's tilt from upright, toward the robot (axis y) "
                                                        "or to its left (axis x)", affords=("pull",)),),
                       faces_robot=True, defaults=(0.06, 0.14),
                       doc="a block with an upright stick on a sprung pivot (joint `pivot`) and a grip on its end"),
    "knob": ShapeKind(("r", "h"), lambda d: KNOB_BASE_M + d["h"], lambda d: (3 * d["r"], 3 * d["r"]),
                      joints=(JointDef("dial", "revolute", ("z",), 0.0, _deg(270), friction=0.05,
                                       doc="the knob's rotation, counter-clockwise seen from above", affords=("turn",)),),
                      defaults=(0.025, 0.04),
                      doc="a round knob turning on a plate about the vertical (joint `dial`)"),
    "asset": ShapeKind(("sx", "sy", "sz"), lambda d: d["sz"], lambda d: (d["sx"], d["sy"]), file=True,
                       doc="a body read from a .urdf or .obj file, beside the scenario or in pybullet_data, "
                           "uniformly scaled by `scale`; its sizes are its measured bounding box"),
}
ASSET_SCALE = "scale"  # the one size-like argument of a file shape: a factor, not metres


# Named colours (RGBA).
COLORS: dict[str, tuple[float, float, float, float]] = {
    "red": (0.85, 0.1, 0.1, 1.0),
    "green": (0.1, 0.7, 0.2, 1.0),
    "blue": (0.15, 0.3, 0.9, 1.0),
    "white": (0.95, 0.95, 0.95, 1.0),
    "black": (0.05, 0.05, 0.05, 1.0),
    "grey": (0.5, 0.5, 0.5, 1.0),
    "yellow": (0.95, 0.85, 0.1, 1.0),
    "orange": (0.95, 0.5, 0.1, 1.0),
    "brown": (0.45, 0.3, 0.15, 1.0),
    "purple": (0.5, 0.2, 0.7, 1.0),
}

# Words that name the table / floor / robot where a relation allows them.
SUPPORT_WORDS = ("table", "floor")
ROBOT_WORD = "robot"

# The `wait` skill holds still this long (simulated seconds).
WAIT_S = 1.0
