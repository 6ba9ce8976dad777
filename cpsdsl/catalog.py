"""What the language knows is built in: relations, measures, skills, shapes, units.

Plain data, read by the checker (to validate user text), by `ground` (which
evaluates relations) and by `sim.skills` (which implements the skills).  Keeping
the signatures here lets `lang` validate without importing the simulator.
"""

from __future__ import annotations

from dataclasses import dataclass

WORKSPACE_M = 5.0  # every coordinate a scenario declares (robot, table, places, entities) lies within this of the origin

# Argument kinds of built-in relations:
#   "entity"  an entity (or a variable bound to one)
#   "place"   an entity or a named location
#   "region"  a named region or an entity (its footprint)
#   "support" an entity, or the words `table` / `floor`
#   "other"   an entity or the word `robot`
#   "number"  a number (metres unless the relation says otherwise)
#   "word"    a bare name, e.g. a joint name


@dataclass(frozen=True)
class RelationSig:
    args: tuple[str, ...]
    doc: str
    example: str


RELATIONS: dict[str, RelationSig] = {
    "near": RelationSig(
        ("entity", "place", "number"),
        "horizontal distance between the entity's centre and the place is at most tol (m)",
        "near(o, l, 0.05)",
    ),
    "resting_on": RelationSig(
        ("entity", "support"),
        "the entity is supported from below by the other body: they touch and the contact normal points up",
        "resting_on(k, c)",
    ),
    "above": RelationSig(
        ("entity", "entity"),
        "the entity's bottom is at or above the other's top and its centre lies over the other's footprint",
        "above(k, c)",
    ),
    "touching": RelationSig(
        ("entity", "other"),
        "the two bodies have at least one contact point (`robot` = any link of the arm)",
        "touching(o, robot)",
    ),
    "inside": RelationSig(
        ("entity", "region"),
        "the entity's centre lies inside the region's rectangle (or the entity's footprint)",
        "inside(o, workspace)",
    ),
    "within_reach": RelationSig(
        ("entity",),
        "the entity is on the table top (not fallen below it) and its centre is within REACH_M of the arm's base",
        "within_reach(k)",
    ),
    "visible": RelationSig(
        ("entity",),
        "the entity's centre lies inside the head camera's view frustum and it has not fallen below the table top "
        "(a geometric rule: a rendered mask would cost milliseconds per observation)",
        "visible(o)",
    ),
    "lifted": RelationSig(
        ("entity", "number"),
        "the entity's centre is at least d (m) above where it was at the start of the episode",
        "lifted(c, 0.03)",
    ),
    "moved": RelationSig(
        ("entity", "number"),
        "the entity's centre is at least d (m) away from where it was at the start of the episode",
        "moved(o, 0.02)",
    ),
}


@dataclass(frozen=True)
class MeasureSig:
    args: tuple[str, ...]
    unit: str
    doc: str
    example: str


MEASURES: dict[str, MeasureSig] = {
    "joint": MeasureSig(
        ("entity", "word"),
        "m or rad",
        "position of a joint of an articulated entity; a button's `plunger` is its travel down from rest",
        "joint(b, plunger) >= 0.004",
    ),
    "distance": MeasureSig(
        ("entity", "place"),
        "m",
        "3-D distance between the entity's centre and a place (locations lie on the table top)",
        "distance(o, loc_a) > 0.2",
    ),
    "height": MeasureSig(
        ("entity",),
        "m",
        "height of the entity's centre above the table top (negative once fallen off)",
        "height(o) < 0",
    ),
}

COMPARISONS = ("<", "<=", ">", ">=")


@dataclass(frozen=True)
class SkillSig:
    roles: tuple[str, ...]
    params: dict[str, str]  # parameter name -> dimension ("speed", "angle", "length", ...)
    doc: str


SKILLS: dict[str, SkillSig] = {
    "push": SkillSig(
        ("target",),
        {"rate": "speed", "orientation": "angle", "movement_magnitude": "length"},
        "closed gripper moves to a pre-contact point and drives through the target along the approach "
        "angle (0 = away from the robot, 90 = straight down, 180 = toward the robot), "
        "movement_magnitude past contact, at end-effector speed rate",
    ),
    "shake": SkillSig(
        ("target",),
        {"rate": "speed", "orientation": "angle", "movement_magnitude": "length"},
        "grasp the target from the approach angle, lift, oscillate with amplitude movement_magnitude "
        "at a frequency set by rate, place back",
    ),
    "pick_place": SkillSig(
        ("object", "onto"),
        {},
        "grasp the object from above and set it down on top of `onto`",
    ),
    "uncover": SkillSig(
        ("container",),
        {},
        "lift whatever rests on the container and set it down on the table beside it (nothing to do if nothing rests on it)",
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

# Shapes of entities: dimension names (metres) in order.
SHAPES: dict[str, tuple[str, ...]] = {
    "box": ("sx", "sy", "sz"),
    "cylinder": ("r", "h"),
    "plate": ("sx", "sy"),
    "button": ("s",),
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
