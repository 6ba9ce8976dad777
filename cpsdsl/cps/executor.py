"""Judge an executed action: expected effects versus the observed change.

The paper assumes "an action executor model which can determine whether its
action has succeeded or failed".  Here that model is the PDDL action itself:
after the skill ran, every expected add must be observed and every expected
delete must be observed gone.  Whatever else changed is recorded as
unexpected -- the raw material of the inheritance and novelty conditions.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..ground import Score
from ..model import Fact, Literal


@dataclass(frozen=True)
class Change:
    """How the observed world moved across one action."""

    added: frozenset[Fact]
    deleted: frozenset[Fact]

    @staticmethod
    def between(before: frozenset[Fact], after: frozenset[Fact]) -> "Change":
        return Change(after - before, before - after)

    def touches(self, objects: set[str]) -> "Change":
        """Only the changed atoms that mention one of `objects`."""
        return Change(
            frozenset(f for f in self.added if objects & set(f.args)),
            frozenset(f for f in self.deleted if objects & set(f.args)),
        )

    def __bool__(self) -> bool:
        return bool(self.added or self.deleted)


@dataclass(frozen=True)
class Verdict:
    """The executor's judgement of one action."""

    ok: bool
    missing: tuple[str, ...]  # expected effects not observed, as text
    unexpected: Change  # changes not among the expected effects
    controller_ok: bool
    message: str


def ground_literals(lits: tuple[Literal, ...], params: tuple[str, ...], args: tuple[str, ...]) -> tuple[Literal, ...]:
    """Action literals with parameter names replaced by the step's arguments."""
    binding = dict(zip(params, args))
    return tuple(Literal(lit.predicate, tuple(binding.get(a, a) for a in lit.args), lit.positive) for lit in lits)


def effects_met(effects: tuple[Literal, ...], after: frozenset[Fact]) -> tuple[str, ...]:
    """The effects that do not hold in `after` (empty = all met)."""
    missing = []
    for e in effects:
        holds = Fact(e.predicate, e.args) in after
        if holds != e.positive:
            missing.append(literal_text(e))
    return tuple(missing)


def judge(effects: tuple[Literal, ...], before: frozenset[Fact], after: frozenset[Fact],
          controller_ok: bool = True, message: str = "") -> Verdict:
    """Did the action do what its PDDL says?  (`effects` already grounded.)"""
    missing = effects_met(effects, after)
    change = Change.between(before, after)
    expected_add = {Fact(e.predicate, e.args) for e in effects if e.positive}
    expected_del = {Fact(e.predicate, e.args) for e in effects if not e.positive}
    unexpected = Change(change.added - expected_add, change.deleted - expected_del)
    return Verdict(controller_ok and not missing, missing, unexpected, controller_ok, message)


def scored(literals: tuple[Literal, ...], scores: dict[Fact, Score]) -> list[dict]:
    """Each literal's margin as the trace writes it (`scores` from `World.scores` of their
    atoms): the effect, its margin (None where there is nothing to measure), the relation or
    comparison that decides it and its measured value."""
    out = []
    for lit in literals:
        s = scores[Fact(lit.predicate, lit.args)]
        s = s if lit.positive else s.negated()
        out.append({"effect": literal_text(lit), "margin": _number(s.margin), "at": s.at, "value": _number(s.value)})
    return out


def margin_text(m: dict) -> str:
    """One scored effect as people read it: `cooking(cup) (joint(r_btn, plunger) >= 0.004
    at 0.0021, margin -0.0019)`."""
    if m["margin"] is None:
        return f"{m['effect']} ({m['at']}: nothing to measure)"
    at = m["at"] if m["value"] is None else f"{m['at']} at {m['value']:.4g}"
    return f"{m['effect']} ({at}, margin {m['margin']:+.4g})"


def _number(x: float | None) -> float | None:
    return round(x, 6) if x is not None and math.isfinite(x) else None


def literal_text(lit: Literal) -> str:
    atom = f"{lit.predicate}({', '.join(lit.args)})"
    return atom if lit.positive else f"not {atom}"


def parse_literal(text: str) -> Literal:
    """The literal that `literal_text` wrote: a trace's `pred(a, b)` or `not pred(a, b)` read back."""
    positive = not text.startswith("not ")
    predicate, _, args = (text if positive else text[4:]).partition("(")
    args = args.removesuffix(")")
    return Literal(predicate, tuple(a.strip() for a in args.split(",")) if args else (), positive)


def fact_text(f: Fact) -> str:
    return f"{f.predicate}({', '.join(f.args)})"
