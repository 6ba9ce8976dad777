"""Declared outcome rules of the symbolic backend: a small table per skill.

The symbolic world moves bodies kinematically (`symbolic.world`); what contact
physics would decide -- a cover too heavy for a slow push, a slippery one that
flies off the table -- is declared instead, as rules of the scenario's world:

    push:
      - when: {target.mass: ">= 3", rate: "< 50 cm/s"}
        then: stuck

The first rule of the skill whose conditions all hold decides the outcome;
no rule matching means the default kinematics.  A condition's subject is a
controller parameter (compared in SI; the value may carry a unit of
`catalog.UNITS`) or `<role>.<property>` of the entity bound to a role:
mass, friction, restitution, static, shape, type (true for subtypes) or name,
or `<role>.<joint>.<property>` of one of its joints (lower, upper, friction,
damping, spring, detent: plain numbers in SI; false for an entity without
that joint), or `<role>.<joint>.position`: where the joint stands when the
skill starts (m or rad), so an outcome may depend on a state an earlier step
changed (a drawer left ajar); a list of conditions on one subject must all hold
(`[">= 0.14 m", "<= 0.16 m"]`).
A parameter is compared with numbers, in a unit of its dimension (`rate` in
m/s, cm/s or mm/s; a bare number is SI), `mass` in kg or bare, `friction` and
`restitution` bare; `static` is true or false; shape, type and name are words.
Rules read the world model (the novelty applied), so one table serves the
original world and every novelty.  Written in YAML for the CLI (`--rules`)
or built as `Rule` objects in Python tests.
"""

from __future__ import annotations

import math
import re
import reprlib
from dataclasses import dataclass
from pathlib import Path

import yaml

from .. import catalog
from ..diagnostics import InputError
from ..io import NotReadable, load_yaml
from ..model import Joint, Model

# outcome -> what it does (the documentation of the table, and the check of a file)
OUTCOMES: dict[str, str] = {
    "default": "the skill's default kinematics",
    "stuck": "the skill runs its course but nothing moves",
    "fail": "a controller failure (a missed or lost grasp)",
    "fall": "the entity of the skill's first role, with whatever rests on it, falls off to the floor",
    "press": "the joints of the first role's entity are pressed for a moment (a button)",
    "travel": "a push carries its target `factor` times as far",
}
PROPERTIES = ("mass", "friction", "restitution", "static", "shape", "type", "name")
JOINT = "joint"  # the property kind of a `<role>.<joint>.<property>` subject
POSITION = "position"  # `<role>.<joint>.position`: the joint's current position, not a property of the model
NUMERIC = ("mass", "friction", "restitution", JOINT)  # compared with numbers; shape, type and name with words
PROPERTY_DIMENSIONS = {"mass": "mass", "friction": None, "restitution": None}  # None: a plain number, no unit
CHOICE = "choice"  # the dimension of a skill parameter that takes words (as `lang.check.actions.CHOICE`)
OPS = ("<=", ">=", "==", "!=", "<", ">")
_COND = re.compile(r"^\s*(?P<op><=|>=|==|!=|<|>)?\s*(?:(?P<num>[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)"
                   r"\s*(?P<unit>[A-Za-z/]+)?|(?P<word>[A-Za-z_][\w-]*))\s*$")


@dataclass(frozen=True)
class Condition:
    subject: str  # a controller parameter, or "<role>.<property>"
    op: str
    value: float | str | bool

    def holds(self, model: Model, roles: dict[str, str], params: dict[str, float | str],
              joints: dict[tuple[str, str], float] | None = None) -> bool:
        """`joints`: the world's joint positions now, by (entity, joint), for a `.position` subject."""
        if self.subject.count(".") == 2:
            role, joint, prop = self.subject.split(".")
            entity = next(e for e in model.entities if e.name == roles[role])
            j = next((j for j in entity.joints if j.name == joint), None)
            if j is None:
                return False
            actual = (joints or {}).get((entity.name, joint), 0.0) if prop == POSITION else getattr(j, prop)
        elif "." in self.subject:
            role, prop = self.subject.split(".", 1)
            entity = next(e for e in model.entities if e.name == roles[role])
            if prop == "type":
                is_type = model.is_subtype(entity.type, str(self.value))
                return is_type if self.op == "==" else not is_type
            actual = entity.shape.kind if prop == "shape" else getattr(entity, prop)
        else:
            actual = params[self.subject]
        if self.op in ("==", "!="):
            return (actual == self.value) == (self.op == "==")
        if isinstance(actual, str) or isinstance(self.value, str):
            return False
        return {"<": actual < self.value, "<=": actual <= self.value,
                ">": actual > self.value, ">=": actual >= self.value}[self.op]


@dataclass(frozen=True)
class Rule:
    skill: str
    when: tuple[Condition, ...]
    then: str = "default"
    factor: float = 1.0  # for `travel`

    def matches(self, model: Model, roles: dict[str, str], params: dict[str, float | str],
                joints: dict[tuple[str, str], float] | None = None) -> bool:
        return all(c.holds(model, roles, params, joints) for c in self.when)


def outcome(rules: tuple[Rule, ...], skill: str, model: Model, roles: dict[str, str],
            params: dict[str, float | str], joints: dict[tuple[str, str], float] | None = None) -> Rule | None:
    """The first rule of `skill` whose conditions hold, or None (default kinematics); `joints`:
    the joint positions as the skill starts (a `.position` condition reads them)."""
    return next((r for r in rules if r.skill == skill and r.matches(model, roles, params, joints)), None)


def load_rules(path: Path) -> tuple[Rule, ...]:
    """Rules from a YAML file (see the module docstring); InputError naming the file and entry."""
    try:
        doc = load_yaml(path)  # no Python tags, no aliases (an alias bomb), too deep nesting a YAMLError
    except NotReadable as e:  # a FIFO, /dev/zero, a file too large
        raise InputError(str(e)) from None
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as e:
        raise InputError(f"{path}: not a rules file ({' '.join(str(e).split())})") from None
    if not isinstance(doc, dict):
        raise InputError(f"{path}: expected a mapping of skill name -> list of rules")
    rules = []
    for skill, entries in doc.items():
        where = f"{path}: skill `{skill}`"
        if skill not in catalog.SKILLS:
            raise InputError(f"{where}: not a skill (skills: {', '.join(catalog.SKILLS)})")
        if not isinstance(entries, list):
            raise InputError(f"{where}: expected a list of rules")
        for i, entry in enumerate(entries, 1):
            rules.append(_rule(skill, entry, f"{where}, rule {i}"))
    return tuple(rules)


def _rule(skill: str, entry, where: str) -> Rule:
    if not isinstance(entry, dict) or set(entry) - {"when", "then", "factor"} or "then" not in entry:
        raise InputError(f"{where}: expected `when: {{...}}`, `then: <outcome>` and, for travel, `factor`")
    then = entry["then"]
    if not isinstance(then, str) or then not in OUTCOMES:
        raise InputError(f"{where}: unknown outcome {_brief(then)}: `then` is one of {', '.join(OUTCOMES)}")
    factor = entry.get("factor", 1.0)
    if isinstance(factor, bool) or not isinstance(factor, (int, float)) or not 0 <= factor <= 100:
        raise InputError(f"{where}: factor must be a number in [0, 100], not {_brief(factor)}")
    when = entry.get("when")
    if when is None:
        when = {}
    if not isinstance(when, dict) or not all(isinstance(k, str) for k in when):
        raise InputError(f"{where}: `when` maps a subject to a condition, e.g. `target.mass: \">= 3\"`")
    sig = catalog.SKILLS[skill]
    conditions = []
    for subject, value in when.items():
        items = value if isinstance(value, list) else [value]
        if not items:
            raise InputError(f"{where}: `{subject}: []`: expected a condition or a list of conditions")
        for item in items:
            if isinstance(item, (int, float, str)):  # bool is an int: true or false
                conditions.append(_condition(subject, item, sig, where))
            else:
                raise InputError(f"{where}: `{subject}: {_brief(value)}`: a condition is a string such as "
                                 f"\"< 0.5\", a number, true or false, or a list of those")
    return Rule(skill, tuple(conditions), then, float(factor))


def _brief(value) -> str:
    """A value for a message: its repr, cut short (a file's list may be long, or deep)."""
    return reprlib.repr(value)


def _condition(subject: str, text: bool | int | float | str, sig: catalog.SkillSig, where: str) -> Condition:
    if subject.count(".") == 2:
        role, _, prop = subject.split(".")
        if role not in sig.roles or prop not in (*Joint.PROPERTIES, POSITION):
            raise InputError(f"{where}: `{subject}` is not <role>.<joint>.<property> (roles: {', '.join(sig.roles)}; "
                             f"joint properties: {', '.join((*Joint.PROPERTIES, POSITION))})")
        prop, dimension = JOINT, None  # a plain number in SI, whatever the joint's kind
    elif "." in subject:
        role, prop = subject.split(".", 1)
        if role not in sig.roles or prop not in PROPERTIES:
            raise InputError(f"{where}: `{subject}` is not <role>.<property> (roles: {', '.join(sig.roles)}; "
                             f"properties: {', '.join(PROPERTIES)})")
        dimension = PROPERTY_DIMENSIONS.get(prop, CHOICE)  # static, shape, type, name: no number
    elif subject not in sig.params:
        raise InputError(f"{where}: `{subject}` is neither a parameter of the skill "
                         f"({', '.join(sig.params) or 'none'}) nor <role>.<property>")
    else:
        prop, dimension = None, sig.params[subject]
    if isinstance(text, bool):
        if prop != "static":
            raise InputError(f"{where}: `{subject}: {text}`: only `static` is true or false")
        return Condition(subject, "==", text)
    if isinstance(text, (int, float)):
        if not math.isfinite(text):
            raise InputError(f"{where}: `{subject}: {text}`: not a finite number")
        text = f"== {text!r}"
    m = _COND.match(text)
    if not m:
        raise InputError(f"{where}: `{subject}: {_brief(text)}` is not a condition such as \"< 0.5\" or \"== lid\"")
    op, word, unit = m["op"] or "==", m["word"], m["unit"]
    if word is not None:
        if op not in ("==", "!="):
            raise InputError(f"{where}: `{subject}: {text}` compares a word; use == or !=")
        if prop is None and dimension != CHOICE:
            raise InputError(f"{where}: `{subject}: {text}`: {subject} is {_an(dimension)}, a number "
                             f"(e.g. `{subject}: \"< 3 {_unit_of(dimension)}\"`), not a word")
        if prop in NUMERIC or (prop == "static") != (word in ("true", "false")):
            raise InputError(f"{where}: `{subject}: {text}`: {subject} is "
                             f"{'a number' if prop in NUMERIC else 'true or false' if prop == 'static' else 'a name'}")
        return Condition(subject, op, {"true": True, "false": False}.get(word, word))
    if prop is not None and prop not in NUMERIC:
        raise InputError(f"{where}: `{subject}: {text}`: {subject} is {'true or false' if prop == 'static' else 'a name'}, "
                         f"not a number")
    if dimension == CHOICE:
        raise InputError(f"{where}: `{subject}: {text}`: {subject} is a choice of words, not a number")
    number = float(m["num"])
    if not math.isfinite(number):
        raise InputError(f"{where}: `{subject}: {text}`: not a finite number")
    if unit is not None:
        if unit not in catalog.UNITS:
            raise InputError(f"{where}: unknown unit `{unit}` (units: {', '.join(catalog.UNITS)})")
        factor, measures = catalog.UNITS[unit]
        if measures != dimension:  # as the scenario checker checks a controller parameter's unit
            raise InputError(f"{where}: `{subject}: {text}`: `{unit}` measures {measures}, but {subject} is "
                             + (f"{_an(dimension)} (units: {_units(dimension)})" if dimension
                                else "a plain number (no unit)"))
        number *= factor
    return Condition(subject, op, number)


def _an(dimension: str) -> str:
    return f"{'an' if dimension[:1] in 'aeiou' else 'a'} {dimension}"


def _units(dimension: str) -> str:
    return ", ".join(u for u, (_, dim) in catalog.UNITS.items() if dim == dimension)


def _unit_of(dimension: str) -> str:
    """The first catalogued unit of a dimension (for examples in messages)."""
    return next((u for u, (_, dim) in catalog.UNITS.items() if dim == dimension), "")
