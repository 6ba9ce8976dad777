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
    "s": (1.0, "time"),
    "Hz": (1.0, "frequency"),
    "N": (1.0, "force"),
    "kg": (1.0, "mass"),
}

PLATE_THICKNESS_M = 0.01
BUTTON_HOUSING_RATIO = 0.5  # housing height = s * ratio
BUTTON_PLUNGER_RATIO = 0.25  # plunger radius = s * ratio
BUTTON_PROTRUSION_M = 0.008  # plunger top above the housing at rest; closed Panda fingertips overhang the plunger
# and stop on the housing rim, so a press travels about 1 mm less than this (4 mm gave 3 mm: never pressed)


@dataclass(frozen=True)
class ShapeKind:
    """A shape of the language: its dimensions (metres, in the order the text gives them),
    its full height and footprint, and the joints perception reports for it.  A backend
    builds the body (PyBullet: `sim.scene.URDF`, checked against this table on import);
    `layout` stacks bodies with the height and footprint."""

    dims: tuple[str, ...]
    height: Callable[[dict[str, float]], float]
    footprint: Callable[[dict[str, float]], tuple[float, float]]
    joints: tuple[str, ...] = ()
    doc: str = ""
    round: bool = False  # its footprint is a disc: turning it about the vertical changes nothing


SHAPES: dict[str, ShapeKind] = {
    "box": ShapeKind(("sx", "sy", "sz"), lambda d: d["sz"], lambda d: (d["sx"], d["sy"]), doc="a cuboid"),
    "cylinder": ShapeKind(("r", "h"), lambda d: d["h"], lambda d: (2 * d["r"], 2 * d["r"]), doc="an upright cylinder",
                          round=True),
    "plate": ShapeKind(("sx", "sy"), lambda d: PLATE_THICKNESS_M, lambda d: (d["sx"], d["sy"]),
                       doc="a thin static box, PLATE_THICKNESS_M thick"),
    "button": ShapeKind(("s",), lambda d: d["s"] * BUTTON_HOUSING_RATIO + BUTTON_PROTRUSION_M,
                        lambda d: (d["s"], d["s"]), joints=("plunger",),
                        doc="a square housing with a spring-loaded plunger (joint `plunger`, its travel down)"),
}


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
