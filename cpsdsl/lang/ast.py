"""The abstract syntax of one source file: frozen dataclasses with source spans.

Names are not resolved here (that is `check`'s job); the AST says only what
was written and where, so that every later diagnostic can point at it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Union

from ..model import Span


@dataclass(frozen=True)
class Name:
    value: str
    span: Span


@dataclass(frozen=True)
class Number:
    value: float
    span: Span


@dataclass(frozen=True)
class ParamA:
    name: Name
    type: Name


# ---- grounding formulas ----------------------------------------------------
@dataclass(frozen=True)
class GConstA:
    value: bool
    span: Span


@dataclass(frozen=True)
class GCallA:
    """A relation or predicate applied to arguments; which one, `check` decides."""

    name: Name
    args: tuple[Union[Name, Number], ...]


@dataclass(frozen=True)
class GCompareA:
    call: GCallA
    op: str
    value: Number


@dataclass(frozen=True)
class GNotA:
    body: "GNode"
    span: Span


@dataclass(frozen=True)
class GLatchedA:
    body: "GNode"
    span: Span


@dataclass(frozen=True)
class GAndA:
    items: tuple["GNode", ...]


@dataclass(frozen=True)
class GOrA:
    items: tuple["GNode", ...]


@dataclass(frozen=True)
class GQuantA:
    kind: str  # "exists" | "forall"
    var: ParamA
    body: "GNode"
    span: Span


GNode = Union[GConstA, GCallA, GCompareA, GNotA, GLatchedA, GAndA, GOrA, GQuantA]


def children(g: GNode) -> tuple[GNode, ...]:
    """The sub-nodes of a grounding node, in order, for `model.walk(g, children)`.

    A comparison's one child is its call; calls and constants have none.
    """
    if isinstance(g, (GAndA, GOrA)):
        return g.items
    if isinstance(g, (GNotA, GLatchedA, GQuantA)):
        return (g.body,)
    if isinstance(g, GCompareA):
        return (g.call,)
    return ()


# ---- declarations ----------------------------------------------------------
@dataclass(frozen=True)
class TypeDecl:
    name: Name
    parent: Name | None


@dataclass(frozen=True)
class PredicateDecl:
    name: Name
    params: tuple[ParamA, ...]
    grounding: GNode


@dataclass(frozen=True)
class PSpecA:
    name: Name
    kind: str  # "continuous" | "discrete"
    default: Union[Number, Name]
    lower: Number | None = None
    upper: Number | None = None
    unit: Name | None = None
    choices: tuple[Name, ...] = ()


@dataclass(frozen=True)
class ControllerA:
    skill: Name
    roles: tuple[tuple[Name, Name], ...]
    params: tuple[PSpecA, ...]


@dataclass(frozen=True)
class LiteralA:
    predicate: Name
    args: tuple[Name, ...]
    positive: bool


@dataclass(frozen=True)
class ActionDecl:
    name: Name
    params: tuple[ParamA, ...]
    controller: ControllerA
    pre: tuple[LiteralA, ...]
    eff: tuple[LiteralA, ...]


@dataclass(frozen=True)
class RobotA:
    name: Name
    at: tuple[Number, ...] | None


@dataclass(frozen=True)
class TableA:
    props: tuple[tuple[str, tuple[Number, ...], Span], ...]


@dataclass(frozen=True)
class LocationA:
    name: Name
    coord: tuple[Number, ...]
    span: Span


@dataclass(frozen=True)
class RegionA:
    name: Name
    lo: tuple[Number, ...]
    hi: tuple[Number, ...]
    span: Span
    friction: Number | None = None  # the table's surface has this friction there (an icy patch)


@dataclass(frozen=True)
class ShapeA:
    kind: Name
    args: tuple[tuple[Name | None, Number], ...]
    file: Name | None = None  # the quoted file of `asset("duck.urdf", ...)`, without its quotes


@dataclass(frozen=True)
class JointProp:
    """One property in a joint's `{ }`: `revolute`, `axis x`, `limits [0, 90] deg`, `friction 2 N`..."""

    key: str  # revolute prismatic axis limits friction damping spring detent
    values: tuple[Union[Number, Name], ...]  # the numbers (or the axis name)
    unit: Name | None
    span: Span


@dataclass(frozen=True)
class JointA:
    name: Name
    props: tuple[JointProp, ...]


@dataclass(frozen=True)
class EntityProp:
    key: str  # mass friction restitution color_name color_rgb static yaw at_location at_xy on joint
    value: Union[Number, Name, tuple[Number, ...], JointA, None]
    span: Span
    unit: Name | None = None  # yaw's


@dataclass(frozen=True)
class EntityDecl:
    name: Name
    type: Name
    shape: ShapeA
    props: tuple[EntityProp, ...]


@dataclass(frozen=True)
class InitDecl:
    facts: tuple[LiteralA, ...]


@dataclass(frozen=True)
class GoalDecl:
    literals: tuple[LiteralA, ...]


@dataclass(frozen=True)
class SetPropA:
    """`E.P = v [unit]`, `E.P *= k`, `E.P = (x, y)` or `E.P = NAME`, and of one of an entity's
    joints: `E.J.P = v` (SI units); E is an entity, `table` or `robot`."""

    entity: Name
    prop: Name
    value: Union[Number, tuple[Number, ...], Name]
    scale: bool
    unit: Name | None = None
    joint: Name | None = None


@dataclass(frozen=True)
class AddEntityA:
    entity: EntityDecl


@dataclass(frozen=True)
class RemoveEntityA:
    name: Name


@dataclass(frozen=True)
class RedefineA:
    name: Name
    params: tuple[ParamA, ...]
    grounding: GNode


@dataclass(frozen=True)
class ControllerChangeA:
    action: Name
    param: Name
    value: Number
    scale: bool
    unit: Name | None = None


ChangeA = Union[SetPropA, AddEntityA, RemoveEntityA, RedefineA, ControllerChangeA, LocationA, RegionA]


@dataclass(frozen=True)
class NoveltyDecl:
    name: Name
    description: str
    changes: tuple[ChangeA, ...]


@dataclass(frozen=True)
class JitterDecl:
    entity: Name
    prop: Name
    amount: Number
    percent: bool


@dataclass(frozen=True)
class Header:
    """`domain NAME` or `scenario NAME`."""

    kind: str
    name: Name


@dataclass(frozen=True)
class Use:
    name: Name


Item = Union[
    Header, Use, TypeDecl, PredicateDecl, ActionDecl, RobotA, TableA, LocationA, RegionA,
    EntityDecl, InitDecl, GoalDecl, NoveltyDecl, JitterDecl,
]


@dataclass(frozen=True)
class Module:
    """One parsed file."""

    file: str
    items: tuple[Item, ...]

    @property
    def header(self) -> Header | None:
        return next((i for i in self.items if isinstance(i, Header)), None)

    @property
    def uses(self) -> tuple[Use, ...]:
        return tuple(i for i in self.items if isinstance(i, Use))
