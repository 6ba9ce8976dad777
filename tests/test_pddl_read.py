"""The PDDL reader: fixtures, round trips, located errors, limits, and independent tools."""

from __future__ import annotations

import shutil
import subprocess
import sys
from dataclasses import replace
from functools import lru_cache
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cpsdsl.pddl import ir
from cpsdsl.pddl.render import render_domain, render_problem
from cpsdsl.pddl.planner import fast_downward_script
from cpsdsl.pddl.read import MAX_NESTING, MAX_NUMBER, SUBSET, PDDLError, read_file, read_text
from conftest import ROOT

pytestmark = pytest.mark.unit

DATA = Path(__file__).parent / "data" / "pddl"
GOOD = sorted(DATA.glob("*.pddl")) + sorted(DATA.glob("runs/*/*.pddl"))
PROBLEMS = {p.name for p in GOOD if "-p1" in p.name}


def render(x) -> str:
    return render_domain(x) if isinstance(x, ir.DomainIR) else render_problem(x)


def canonical(x):
    return ir.canonical_domain(x) if isinstance(x, ir.DomainIR) else ir.canonical_problem(x)


@pytest.mark.parametrize("path", GOOD, ids=lambda p: str(p.relative_to(DATA)))
def test_fixture_reads_as_its_kind(path):
    x = read_file(path)
    assert isinstance(x, ir.ProblemIR if path.name in PROBLEMS else ir.DomainIR)


@pytest.mark.parametrize("path", GOOD, ids=lambda p: str(p.relative_to(DATA)))
def test_round_trip_through_the_printer(path):
    x = read_file(path)
    text = render(x)
    assert canonical(read_text(text)) == canonical(x)
    assert render(read_text(text)) == text  # the canonical text is a fixed point


def test_case_comments_and_order_do_not_change_the_ir():
    def bare(d):
        return canonical(replace(d, comment=(), actions=tuple(replace(a, comment=()) for a in d.actions)))

    assert bare(read_file(DATA / "blocksworld-reordered.pddl")) == bare(read_file(DATA / "blocksworld.pddl"))


def test_typed_lists_constants_quantifiers_and_conditional_effects():
    d = read_file(DATA / "briefcase.pddl")
    assert d.requirements == (":typing", ":adl")
    assert d.constants == (("case", "portable"), ("home", "place"))
    move = next(a for a in d.actions if a.name == "move")
    assert move.params == (("?from", "place"), ("?to", "place"))
    assert ir.Not(ir.Eq("?from", "?to")) in ir.conjuncts(move.pre)
    forall = next(c for c in ir.conjuncts(move.eff) if isinstance(c, ir.Forall))
    assert forall == ir.Forall(
        (("?o", "portable"),),
        ir.When(ir.Atom("in", ("?o",)), ir.And((ir.Atom("at", ("?o", "?to")), ir.Not(ir.Atom("at", ("?o", "?from")))))),
    )
    lock = next(a for a in d.actions if a.name == "lock")
    assert lock.params == () and isinstance(lock.pre, ir.Or)


def test_types_functions_costs_and_metric():
    d = read_file(DATA / "logistics.pddl")
    assert dict(d.types) == {
        "truck": "vehicle", "airplane": "vehicle", "package": "physobj", "vehicle": "physobj",
        "airport": "location", "location": "object", "city": "object", "physobj": "object",
    }
    assert d.functions == (("total-cost", ()), ("road-length", (("?from", "location"), ("?to", "location"))))
    drive = next(a for a in d.actions if a.name == "drive")
    assert ir.Increase(ir.Atom("total-cost"), ir.Atom("road-length", ("?from", "?to"))) in ir.conjuncts(drive.eff)
    p = read_file(DATA / "logistics-p1.pddl")
    assert p.metric == "minimize (total-cost)"
    assert ir.InitNum(ir.Atom("road-length", ("home2", "port2")), 5.0) in p.init
    assert ("home1", "location") in p.objects and ("port1", "airport") in p.objects


def test_untyped_names_get_object_and_fractions_survive():
    p = read_text("(define (problem q) (:domain d) (:objects a b) (:init (= (f a) 2.5)) (:goal (and)) (:metric maximize (- (f a) 1)))")
    assert p.objects == (("a", "object"), ("b", "object"))
    assert p.init == (ir.InitNum(ir.Atom("f", ("a",)), 2.5),)
    assert p.metric == "maximize (- (f a) 1)"
    assert "(= (f a) 2.5)" in render_problem(p)


def test_no_requirements_means_strips():
    d = read_text("(define (domain d) (:predicates (p)) (:action a :parameters () :effect (p)))")
    assert d.requirements == (":strips",)
    assert "(:requirements :strips)" in render_domain(d)


def test_provenance_comments_stay_on_their_action():
    d = read_file(DATA / "kitchen.learned.pddl")
    comments = {a.name: a.comment for a in d.actions}
    assert comments["push_rate_76_5"] == ("learned: parent=push param=rate value=76.5 mode=focused episode=2 seed=0",)
    assert comments["push"] == ()
    assert d.comment == ("domain kitchen, learned by cpsdsl (hand-written fixture in that shape)",)
    assert "  ; learned: parent=push param=rate value=76.5" in render_domain(d)


# ---------------------------------------------------------------- errors

BAD = [
    ("unclosed-action.pddl", "8:3: error: unexpected `(`", "a `)` may be missing: `(:action a` at 4:3 is still open"),
    ("unexpected-eof.pddl", "6:17: error: unexpected end of file", "1 `(` never closed; the innermost is `(define (domain broken)` at 1:1"),
    ("extra-paren.pddl", "6:3: error: unexpected `(`", "the definition was already closed by the `)` at 5:17; is there one `)` too many?"),
    ("misspelled-keyword.pddl", "5:5: error: unexpected `:precondtion`", "did you mean `:precondition`?"),
    ("unknown-predicate.pddl", "7:20: error: unknown predicate `claer`", "did you mean `clear`?"),
    ("unbound-variable.pddl", "7:26: error: variable `?y` is not a parameter of `unstack`", "add it to `:parameters`, or bind it with `exists`/`forall`"),
    ("either-type.pddl", "4:28: error: `either` types are not supported", "declare a common supertype and use it instead"),
    ("numeric-condition.pddl", "7:20: error: `>=` is not supported: numeric conditions are outside the subset cpsdsl reads", SUBSET),
    ("unknown-type.pddl", "4:28: error: unknown type `blok`", "did you mean `block`?"),
    ("wrong-arity.pddl", "3:40: error: `on` takes 2 argument(s), 1 given", None),
    ("stray-character.pddl", "4:19: error: unexpected `{oops}`", None),
    ("no-goal.pddl", "4:19: error: problem `p1` has no `(:goal ...)`", "add the goal before the final `)`"),
]


@pytest.mark.parametrize("name, first_line, hint", BAD, ids=[b[0] for b in BAD])
def test_malformed_files_give_located_worded_errors(name, first_line, hint):
    path = DATA / "bad" / name
    with pytest.raises(PDDLError) as e:
        read_file(path)
    text = e.value.render()
    assert text.splitlines()[0] == f"{path}:{first_line}"
    assert e.value.diagnostic.hint == hint
    assert "^" in text  # the source line with a caret


def test_every_malformed_fixture_is_in_the_table():
    assert {p.name for p in (DATA / "bad").glob("*.pddl")} == {b[0] for b in BAD}


def test_errors_in_other_places():
    cases = {
        "(define (domain d) (:predicates (p)) (:predicates (q)))": "1:38: error: a second `:predicates` section in this domain",
        "(define (domain d) (:types - t))": "1:30: error: `- t` has nothing before it to type",
        "(define (domain d) (:predicates (p x)))": "1:36: error: parameter `x` is not a variable",
        "(define (domain d) (:predicates (p)) (:action a :parameters () :effect (p)) (:action A :effect (p)))": "1:86: error: action `a` is defined twice",
        "(define (domain d) (:predicates (p ?x)) (:action a :parameters () :effect (p k)))": "1:78: error: unknown constant `k`",
        "(define (domain d) (:functions (f) - object))": "1:38: error: functions of type `object` are not supported",
        "(define (domain d) (:predicates (p)) (:action a :effect (and (p) (decrease (c) 1))))": "1:67: error: `decrease` is not supported: numeric effects other than `increase` are outside the subset cpsdsl reads",
        "   \n": "1:1: error: the file is empty",
    }
    for text, expected in cases.items():
        with pytest.raises(PDDLError) as e:
            read_text(text, "t.pddl")
        assert e.value.render().splitlines()[0] == "t.pddl:" + expected, text


# What an exit-code sweep found read without a word: names declared twice, parameters
# listed twice, a function's arity, a negative cost, a type cycle, an unknown requirement,
# a number no float holds, raw NULs in a message.  (file:line:col message, hint)
SWEEP = {
    "(define (problem q) (:domain d) (:objects a b - t a - t) (:goal (and)))":
        ("1:51: error: object `a` is declared twice", "the first declaration is at 1:43"),
    "(define (domain d) (:types t) (:constants k j - t k) (:predicates (p)))":
        ("1:51: error: constant `k` is declared twice", "the first declaration is at 1:43"),
    "(define (domain d) (:types a b - object a))":
        ("1:41: error: type `a` is declared twice", "the first declaration is at 1:28"),
    "(define (domain d) (:functions (f) (g ?x) (f ?y)))":
        ("1:44: error: function `f` is declared twice", "the first declaration is at 1:33"),
    "(define (domain d) (:predicates (p ?x) (q) (P ?y)))":
        ("1:45: error: predicate `p` is declared twice", "the first declaration is at 1:34"),
    "(define (domain d) (:predicates (p ?x ?y ?x)))":
        ("1:42: error: parameter `?x` is listed twice", "the first `?x` is at 1:36; give each its own name"),
    "(define (domain d) (:predicates (p ?x)) (:action a :parameters (?x ?X) :effect (p ?x)))":
        ("1:68: error: parameter `?x` is listed twice", "the first `?x` is at 1:65; give each its own name"),
    "(define (domain d) (:predicates (p ?x)) (:action a :precondition (exists (?y ?y) (p ?y))))":
        ("1:78: error: quantified variable `?y` is listed twice", "the first `?y` is at 1:75; give each its own name"),
    "(define (domain d) (:predicates (p ?x)) (:action a :effect (forall (?y ?z ?y) (p ?y))))":
        ("1:75: error: quantified variable `?y` is listed twice", "the first `?y` is at 1:69; give each its own name"),
    "(define (domain d) (:predicates (p)) (:functions (total-cost)) (:action a :parameters (?x) :effect (increase (total-cost ?x) 1)))":
        ("1:111: error: `total-cost` takes 0 argument(s), 1 given", "write `(total-cost)`"),
    "(define (domain d) (:predicates (p)) (:functions (total-cost) (dist ?a ?b)) (:action a :parameters (?x) :effect (and (p) (increase (total-cost) (dist ?x)))))":
        ("1:146: error: `dist` takes 2 argument(s), 1 given", None),
    "(define (domain d) (:predicates (p)) (:functions (total-cost) (dist ?a)) (:action a :effect (increase (total-cost) (dist k))))":
        ("1:122: error: unknown constant `k`", "declare it in `(:constants ...)`, or make it a parameter `?k`"),
    "(define (domain d) (:predicates (p)) (:functions (total-cost)) (:action a :effect (increase (total-cost) -3)))":
        ("1:106: error: a negative action cost `-3`: action costs must be non-negative",
         "`:action-costs` allows only costs of 0 or more; a free action costs 0"),
    "(define (domain d) (:types a - a))":
        ("1:28: error: type `a` is declared as its own parent", "a type's parent is another type, or `object`"),
    "(define (domain d) (:types x - object a - b b - c c - a))":
        ("1:39: error: type `a` is its own ancestor: a - b - c - a",
         "a type hierarchy cannot loop; make one of these a subtype of `object` or of another type"),
    "(define (domain d) (:requirements :strips :typeing))":
        ("1:43: error: unknown requirement `:typeing`", "did you mean `:typing`?"),
    "(define (problem q) (:domain d) (:init (= (total-cost) " + "9" * 330 + ")) (:goal (and)))":
        ("1:56: error: the number `" + "9" * 37 + "...` is too large",
         "cpsdsl reads numbers up to 2^53 = 9007199254740992 in size, which print back exactly"),
    "(define (problem q) (:domain d) (:init (= (f) 9007199254740993)) (:goal (and)))":  # would read as 2^53
        ("1:47: error: the number `9007199254740993` is too large",
         "cpsdsl reads numbers up to 2^53 = 9007199254740992 in size, which print back exactly"),
    "(define (problem q) (:domain d) (:goal (and)) (:metric minimize (+ (total-cost) 1" + "0" * 400 + ")))":
        ("1:81: error: the number `1" + "0" * 36 + "...` is too large",
         "cpsdsl reads numbers up to 2^53 = 9007199254740992 in size, which print back exactly"),
    "(define (domain d) (:predicates (p\x00\x07)))":
        ("1:35: error: unexpected `\\x00\\x07`", "this does not look like a PDDL text file: it holds unprintable characters"),
    "(define (domain d) (:predicates (p)) (:action a \x1b[31m))":
        ("1:49: error: unexpected `\\x1b[31m`", "this does not look like a PDDL text file: it holds unprintable characters"),
}


@pytest.mark.parametrize("text", SWEEP, ids=range(len(SWEEP)))
def test_what_the_sweep_found_is_a_located_error(text):
    first_line, hint = SWEEP[text]
    with pytest.raises(PDDLError) as e:
        read_text(text, "t.pddl")
    assert e.value.render().splitlines()[0] == "t.pddl:" + first_line
    assert e.value.diagnostic.hint == hint


def test_an_unknown_requirement_far_from_any_lists_the_known_ones():
    with pytest.raises(PDDLError) as e:
        read_text("(define (domain d) (:requirements :strips :teleportation) (:predicates (p)))", "t.pddl")
    assert e.value.render().splitlines()[0] == "t.pddl:1:43: error: unknown requirement `:teleportation`"
    assert e.value.diagnostic.hint.startswith("the known requirements are :strips :typing ")
    assert ":action-costs" in e.value.diagnostic.hint


def test_no_message_carries_a_raw_unprintable_character():
    for text in ("(define (domain d) (:predicates (p\x00\x00)))", "(define (domain d)\n  (:predicates (p)) \x00",
                 "(define (domain d) (:action\x01 a))", "(\x7f"):
        with pytest.raises(PDDLError) as e:
            read_text(text, "t.pddl")
        lines = e.value.render().splitlines()
        assert all(line.isprintable() for line in lines), lines  # the source line shows them as spaces
        assert "\\x" in lines[0], lines[0]


def test_what_the_sweep_refuses_stops_short_of_valid_pddl():
    p = read_text(f"(define (problem q) (:domain d) (:init (= (f) {MAX_NUMBER}) (= (g) -2.5) (= (h) 0.000001)) (:goal (and)))")
    assert [f.value for f in p.init] == [float(MAX_NUMBER), -2.5, 1e-6]
    assert f"(= (f) {MAX_NUMBER})" in render_problem(p)  # the same digits back
    d = read_text("(define (domain d) (:requirements :ADL :action-costs :non-deterministic) (:types c - b b - a a)"
                  " (:predicates (p ?x - a)) (:functions (total-cost) - number)"
                  " (:action free :parameters (?x - c) :precondition (forall (?y - a) (p ?y))"
                  " :effect (and (p ?x) (increase (total-cost) 0))))")
    assert dict(d.types) == {"a": "object", "b": "a", "c": "b"}
    assert ir.Increase(ir.Atom("total-cost"), 0.0) in ir.conjuncts(d.actions[0].eff)


SWEEP_FIXTURES = {
    "duplicate-object.pddl": "4:17: error: object `a` is declared twice",
    "duplicate-constant.pddl": "5:41: error: constant `table` is declared twice",
    "duplicate-type.pddl": "4:39: error: type `block` is declared twice",
    "duplicate-function.pddl": "5:38: error: function `total-cost` is declared twice",
    "duplicate-parameter.pddl": "5:30: error: parameter `?x` is listed twice",
    "duplicate-quantified-variable.pddl": "6:34: error: quantified variable `?x` is listed twice",
    "function-arity.pddl": "7:70: error: `total-cost` takes 0 argument(s), 1 given",
    "negative-cost.pddl": "6:69: error: a negative action cost `-1`: action costs must be non-negative",
    "type-cycle.pddl": "4:11: error: type `a` is its own ancestor: a - b - a",
    "type-own-parent.pddl": "4:11: error: type `block` is declared as its own parent",
    "unknown-requirement.pddl": "3:26: error: unknown requirement `:teleportation`",
    "overflow-number.pddl": "5:32: error: the number `" + "9" * 37 + "...` is too large",
    "nul-bytes.pddl": "2:18: error: unexpected `\\x00\\x00`",
}


@pytest.mark.parametrize("name", SWEEP_FIXTURES)
def test_the_sweep_fixtures_are_located_errors(name):
    path = ROOT / "tests" / "data" / "bad" / "pddl" / name
    with pytest.raises(PDDLError) as e:
        read_file(path)
    assert e.value.render().splitlines()[0] == f"{path}:{SWEEP_FIXTURES[name]}"


def test_a_lone_cost_effect_is_printed_inside_and():
    d = read_text("(define (domain d) (:requirements :action-costs) (:predicates (p)) (:functions (total-cost))"
                  " (:action a :parameters () :precondition (p) :effect (and (increase (total-cost) 10))))")
    text = render_domain(d)
    assert "    :effect (and (increase (total-cost) 10))\n" in text
    assert render_domain(read_text(text)) == text


@pytest.mark.integration
def test_an_action_without_eff_is_planned_in_the_learned_domain(tmp_path):
    """A scenario action with `pre` and no `eff` gets only its cost in the learned domain:
    `(increase (total-cost) 10)` alone, which Fast Downward's translator refused bare."""
    from conftest import strict_domain, strict_problem
    from cpsdsl.cps.kb import TOTAL_COST, KnowledgeBase
    from cpsdsl.lang import load
    from cpsdsl.pddl.compile import initial_facts, problem_ir
    from cpsdsl.pddl.planner import plan

    shutil.copytree(ROOT / "domains", tmp_path / "domains")
    kitchen = tmp_path / "domains" / "kitchen.cpsd"
    kitchen.write_text(kitchen.read_text() + "\naction look(o: item)\n  controller wait\n  pre reachable(o)\n")
    (tmp_path / "s.cps").write_text((ROOT / "scenarios" / "heavy_cover.cps").read_text())
    model = load(str(tmp_path / "s.cps"))
    assert model.action("look").eff == ()
    d = KnowledgeBase.from_model(model).domain(costs=True)
    p = problem_ir(model, initial_facts(model, None), constants=d.constants, metric="minimize (total-cost)",
                   init_extra=(ir.InitNum(TOTAL_COST, 0.0),))
    domain_text, problem_text = render_domain(d), render_problem(p)
    assert "  (:action look\n    :parameters (?o - item)\n    :precondition (reachable ?o)\n" \
           "    :effect (and (increase (total-cost) 10))\n" in domain_text
    (tmp_path / "domain.pddl").write_text(domain_text)
    (tmp_path / "problem.pddl").write_text(problem_text)
    assert "look" in {a.name for a in strict_domain(tmp_path / "domain.pddl").actions}
    assert strict_problem(tmp_path / "problem.pddl").name == p.name
    found = plan(domain_text, problem_text)
    assert [s.name for s in found.steps] == ["push"] and found.cost == 10


def test_deep_nesting_is_refused_not_a_recursion_error():
    depth = 100_000
    text = "(define (domain d) (:predicates (p)) (:action a :precondition " + "(not " * depth + "(p)" + ")" * depth + "))"
    with pytest.raises(PDDLError) as e:
        read_text(text, "deep.pddl")
    assert e.value.diagnostic.message == f"parentheses nested more than {MAX_NESTING} deep"


def test_nesting_at_the_limit_is_read():
    depth = MAX_NESTING - 4  # define, action, and the atom's own parentheses
    text = "(define (domain d) (:predicates (p)) (:action a :precondition " + "(not " * depth + "(p)" + ")" * depth + "))"
    d = read_text(text)
    assert ir.sexpr(d.actions[0].pre).count("(not") == depth


def calls(read, *args) -> int:
    """How many Python and C functions `read(*args)` calls: a measure of its work that is the same
    on every machine and under any load (a wall-clock time is neither), and grows as the time does."""
    count = 0

    def profile(frame, event, arg):
        nonlocal count
        count += event in ("call", "c_call")

    sys.setprofile(profile)
    try:
        read(*args)
    finally:
        sys.setprofile(None)
    return count


def test_large_inputs_are_read_in_linear_time():
    def problem(n):
        objects = " ".join(f"o{i}" for i in range(n))
        init = " ".join(f"(p o{i} o{i + 1})" for i in range(n))
        return f"(define (problem big) (:domain d) (:objects {objects}) (:init {init}) (:goal (and {init})))"

    for n in (500, 2_000):
        p = read_text(problem(n))
        assert len(p.init) == n and len(p.goal.items) == n
    work = [calls(read_text, problem(n)) for n in (500, 2_000)]
    assert work[1] < 4.5 * work[0]  # four times the input, four times the work: not sixteen


def test_long_lines_and_words_stay_fast_and_short():
    note = "; note" + " " * 200_000 + "x\n(define (domain d) (:predicates (p)))"
    d = read_text(note)
    assert d.comment == ("note" + " " * 200_000 + "x",)
    with pytest.raises(PDDLError) as e:
        read_text("(" + "a" * 200_000, "long.pddl")
    assert e.value.diagnostic.message == "unexpected `" + "a" * 37 + "...`"
    # a long line or word is read in work that does not grow with its length (no backtracking over it)
    assert calls(read_text, note) < 2 * calls(read_text, "; note x\n(define (domain d) (:predicates (p)))")
    assert calls(lambda: pytest.raises(PDDLError, read_text, "(" + "a" * 200_000, "long.pddl")) < \
        2 * calls(lambda: pytest.raises(PDDLError, read_text, "(" + "a" * 20, "long.pddl"))


def test_not_utf8_is_a_located_error(tmp_path):
    path = tmp_path / "latin1.pddl"
    path.write_bytes(b"(define (domain d)\n  ; caf\xe9\n)")
    with pytest.raises(PDDLError) as e:
        read_file(path)
    assert (e.value.diagnostic.line, e.value.diagnostic.col) == (2, 8)
    path.write_bytes(b"\xef\xbb\xbf(define (domain d) (:predicates (p)))")  # a byte-order mark is fine
    assert read_file(path).name == "d"


TOKENS = ["(", ")", " ", "?x", "a", "-", "=", "and", "not", "forall", "when", ":action", ":effect", ":types", ":init", "1", ";c\n", "either", "(total-cost)"]


@settings(max_examples=300, deadline=None)
@given(st.sampled_from(GOOD), st.lists(st.tuples(st.integers(0, 10**5), st.integers(0, 5), st.sampled_from(TOKENS)), max_size=4))
def test_damaged_files_give_pddl_errors_and_nothing_else(path, edits):
    text = path.read_text()
    for pos, cut, token in edits:
        pos %= len(text)
        text = text[:pos] + token + text[pos + cut :]
    try:
        read_text(text, "damaged.pddl")
    except PDDLError as e:
        assert e.render().startswith("damaged.pddl:")


# ---------------------------------------------------------------- generated domains

VARS = [f"?v{i}" for i in range(3)]
TYPES = (("t0", "object"), ("t1", "t0"), ("t2", "object"))
PREDICATES = (("p", ()), ("q", (("?a", "t0"),)), ("r", (("?a", "t1"), ("?b", "t2"))))


@lru_cache(maxsize=None)
def formulas(scope: frozenset[str], depth: int = 0) -> st.SearchStrategy:
    """Preconditions over the fixed predicates, arguments drawn from variables in scope and constant k.
    One strategy per (scope, depth), built once: a strategy built anew at every draw cost most of
    the test's time (hypothesis validates each new one)."""
    terms = st.sampled_from(sorted(scope) + ["k"])
    atom = st.one_of([st.tuples(*[terms] * len(p[1])).map(lambda args, p=p: ir.Atom(p[0], args)) for p in PREDICATES])
    choices = [atom, st.tuples(terms, terms).map(lambda t: ir.Eq(*t))]
    if depth < 3:
        sub = formulas(scope, depth + 1)
        var = f"?q{depth}"
        choices += [
            sub.map(ir.Not),
            st.lists(sub, min_size=1, max_size=3).map(lambda xs: ir.And(tuple(xs))),
            st.lists(sub, min_size=1, max_size=3).map(lambda xs: ir.Or(tuple(xs))),
            st.tuples(sub, sub).map(lambda t: ir.Imply(*t)),
            st.tuples(st.sampled_from(["Exists", "Forall"]), formulas(scope | {var}, depth + 1)).map(
                lambda t, var=var: getattr(ir, t[0])(((var, "t0"),), t[1])
            ),
        ]
    return st.one_of(choices)


@lru_cache(maxsize=None)
def effects(scope: frozenset[str]) -> st.SearchStrategy:
    literals = formulas(scope, depth=3).filter(lambda f: isinstance(f, ir.Atom))
    literal = st.one_of(literals, literals.map(ir.Not))
    items = st.lists(st.one_of(literal, st.tuples(formulas(scope, 2), literal).map(lambda t: ir.When(*t))), min_size=1, max_size=4)
    return items.map(lambda xs: ir.And(tuple(xs)))


@st.composite
def domains(draw):
    actions = []
    for i in range(draw(st.integers(1, 3))):
        params = tuple((v, draw(st.sampled_from([t for t, _ in TYPES]))) for v in VARS[: draw(st.integers(0, 3))])
        scope = frozenset(v for v, _ in params)
        actions.append(ir.ActionIR(f"act{i}", params, draw(st.none() | formulas(scope)), draw(effects(scope)), comment=draw(st.sampled_from([(), ("learned: parent=act0",)]))))
    d = ir.DomainIR("gen", (), TYPES, (("k", "t0"),), PREDICATES, (), tuple(actions), comment=("generated",))
    return replace(d, requirements=ir.requirements(d))


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(domains())
def test_generated_domains_round_trip(d):
    assert ir.canonical_domain(read_text(render_domain(d))) == ir.canonical_domain(d)


# ---------------------------------------------------------------- independent tools


# `pddl` 0.5 wants :numeric-fluents for a cost taken from a function such as
# (road-length ?from ?to); Fast Downward refuses that requirement and plans the
# domain as it is (test below), so logistics is left out here.
@pytest.mark.parametrize("path", [p for p in GOOD if p.name != "logistics.pddl"], ids=lambda p: str(p.relative_to(DATA)))
def test_printed_fixtures_are_accepted_by_the_pddl_package(path, tmp_path):
    from conftest import strict_domain, strict_problem

    x = read_file(path)
    out = tmp_path / path.name
    out.write_text(render(x))
    parsed = (strict_problem if isinstance(x, ir.ProblemIR) else strict_domain)(out)
    assert parsed.name == x.name


@pytest.mark.parametrize(
    "domain, problem, plan_length",
    [("blocksworld", "blocksworld-p1", 6), ("briefcase", "briefcase-p1", 1), ("logistics", "logistics-p1", 9)],
)
@pytest.mark.integration
def test_printed_fixtures_are_solved_by_fast_downward(domain, problem, plan_length, tmp_path):
    (tmp_path / "domain.pddl").write_text(render_domain(read_file(DATA / f"{domain}.pddl")))
    (tmp_path / "problem.pddl").write_text(render_problem(read_file(DATA / f"{problem}.pddl")))
    cmd = [sys.executable, str(fast_downward_script()), "--alias", "lama-first", "--plan-file", "plan", "domain.pddl", "problem.pddl"]
    proc = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout[-2000:]
    steps = [line for line in (tmp_path / "plan").read_text().splitlines() if line.startswith("(")]
    assert len(steps) == plan_length


def test_an_untyped_domain_prints_untyped_and_a_strict_parser_accepts_it(tmp_path):
    from conftest import strict_domain

    text = ("(define (domain u) (:requirements :strips) (:constants a b) (:predicates (p ?x) (q ?x ?y))"
            " (:action go :parameters (?x ?y) :precondition (p ?x) :effect (q ?x ?y)))")
    printed = render_domain(read_text(text))
    assert " - " not in printed
    (tmp_path / "u.pddl").write_text(printed)
    assert {a.name for a in strict_domain(tmp_path / "u.pddl").actions} == {"go"}
    assert read_text(printed) == read_text(text)
