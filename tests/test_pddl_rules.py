"""One PDDL checker, two renderings: each rule the reader and the validator share (`validate.Problem`)
is seen by both, the reader as its first located error with a hint, the validator in its list."""

from __future__ import annotations

from dataclasses import replace

import pytest

from cpsdsl.pddl import ir
from cpsdsl.pddl.read import PDDLError, read_text
from cpsdsl.pddl.validate import domain_findings, domain_problems

pytestmark = pytest.mark.unit

BASE = """(define (domain d)
  (:requirements :strips :typing :action-costs)
  (:types block)
  (:constants table - block)
  (:predicates (on ?x - block ?y - block) (clear ?x - block))
  (:functions (total-cost) - number)
  (:action move
    :parameters (?x - block ?y - block)
    :precondition (and (clear ?x) (on ?x table))
    :effect (and (on ?x ?y) (increase (total-cost) 1))))
"""

X, Y = ("?x", "block"), ("?y", "block")
PRE = ir.And((ir.Atom("clear", ("?x",)), ir.Atom("on", ("?x", "table"))))


def _move(params=(X, Y), pre=PRE, cost=ir.Atom("total-cost")):
    return ir.ActionIR("move", params, pre, ir.And((ir.Atom("on", ("?x", "?y")), ir.Increase(cost, 1.0))))


# rule: (the slip in the text, the same slip in the IR (its fields replaced), the reader's message
#        at line:col, the validator's line)
CASES = {
    "unknown-type": (
        ("(?x - block ?y", "(?x - blok ?y"), {"actions": (_move(params=(("?x", "blok"), Y)),)},
        "8:23: error: unknown type `blok`", "action move: parameter `?x`: type `blok` is not declared"),
    "undeclared": (
        ("(and (clear ?x)", "(and (clearr ?x)"), {"actions": (_move(pre=ir.And((ir.Atom("clearr", ("?x",)), PRE.items[1]))),)},
        "9:25: error: unknown predicate `clearr`", "action move: (clearr ?x): `clearr` is not a declared predicate"),
    "arity": (
        ("(and (clear ?x)", "(and (clear ?x ?y)"), {"actions": (_move(pre=ir.And((ir.Atom("clear", ("?x", "?y")), PRE.items[1]))),)},
        "9:25: error: `clear` takes 1 argument(s), 2 given", "action move: (clear ?x ?y): `clear` takes 1 argument(s), 2 given"),
    "undeclared function": (
        ("(increase (total-cost)", "(increase (total-costs)"), {"actions": (_move(cost=ir.Atom("total-costs")),)},
        "10:40: error: unknown function `total-costs`", "action move: (total-costs): `total-costs` is not a declared function"),
    "unbound-name": (
        ("(on ?x table)", "(on ?x tabel)"), {"actions": (_move(pre=ir.And((PRE.items[0], ir.Atom("on", ("?x", "tabel"))))),)},
        "9:42: error: unknown constant `tabel`",
        "action move: (on ?x tabel): `tabel` is neither a parameter of the action nor a declared constant"),
    "unbound-variable": (
        ("(and (clear ?x)", "(and (clear ?z)"), {"actions": (_move(pre=ir.And((ir.Atom("clear", ("?z",)), PRE.items[1]))),)},
        "9:31: error: variable `?z` is not a parameter of `move`",
        "action move: (clear ?z): `?z` is neither a parameter of the action nor bound by an enclosing quantifier"),
    "not-a-variable": (
        ("(?x - block ?y", "(x - block ?y"), {"actions": (_move(params=(("x", "block"), Y)),)},
        "8:18: error: parameter `x` is not a variable", "action move: parameter `x` is not a variable; write `?x`"),
    "variable-twice": (
        ("?y - block)\n", "?x - block)\n"), {"actions": (_move(params=(X, X)),)},
        "8:29: error: parameter `?x` is listed twice", "action move: parameter `?x` appears 2 times"),
    "action-twice": (
        ("1))))", "1)))\n  (:action move :effect (clear table)))"), {"actions": (_move(), ir.ActionIR("move", (), None, ir.Atom("clear", ("table",))),)},
        "11:12: error: action `move` is defined twice", "action move: defined 2 times"),
    "type-cycle": (
        ("(:types block)", "(:types block - box box - block)"), {"types": (("block", "box"), ("box", "block"))},
        "3:11: error: type `block` is its own ancestor: block - box - block", "type `box` is its own ancestor"),
}


def test_the_base_domain_is_clean_in_both():
    d = read_text(BASE)
    assert domain_problems(d) == []
    assert d.actions == (_move(),)


@pytest.mark.parametrize("rule", sorted(CASES))
def test_each_shared_rule_is_seen_by_the_reader_and_by_the_validator(rule):
    (old, new), fields, located, listed = CASES[rule]
    assert old in BASE
    with pytest.raises(PDDLError) as e:
        read_text(BASE.replace(old, new, 1), "d.pddl")
    assert e.value.render().splitlines()[0] == "d.pddl:" + located
    slipped = replace(read_text(BASE), **fields)
    assert listed in domain_problems(slipped)
    kind = rule.split()[0]
    assert kind in {p.kind for p in domain_findings(slipped)}
