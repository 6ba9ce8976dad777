"""Every phase bounded (issue 10): the checker's output, the cost of one observation,
the PDDL reader and `diff`, and what the planner hands back.

A bound is tested by what it does with input past it (a located refusal, a
count of what was not shown) and by the work it counts, never by a clock.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import given, settings

from cpsdsl import ground, relations
from cpsdsl.bench.rows import latest_rows
from cpsdsl.diagnostics import MAX_SHOWN_ERRORS, LangError
from cpsdsl.ground import Observer, nominal_snapshot
from cpsdsl.lang import load
from cpsdsl.model import MAX_EVALUATIONS
from cpsdsl.pddl.compile import domain_ir, initial_facts, problem_ir
from cpsdsl.pddl.diff import compare_domains
from cpsdsl.pddl.planner import Plan, PlannerError, Step, check_plan, parse_plan
from cpsdsl.pddl.read import MAX_PDDL_BYTES, PDDLError, read_file, read_text
from cpsdsl.provenance import named_after
from conftest import ROOT, lower_names

pytestmark = pytest.mark.unit

HEAVY = (ROOT / "scenarios" / "heavy_cover.cps").read_text()


def cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "cpsdsl", *args], capture_output=True, text=True, timeout=300)


# ---- the checker shows a screenful and counts the rest ------------------------------------------

def test_many_errors_show_the_first_and_count_the_rest(folder):
    lines = [f"location l{i} = (0.5, zz)" for i in range(MAX_SHOWN_ERRORS + 70)]
    Path("s.cps").write_text(HEAVY + "\n".join(lines) + "\n")
    with pytest.raises(LangError) as e:
        load("s.cps")
    text = e.value.render()
    assert len(e.value.diagnostics) == MAX_SHOWN_ERRORS + 70
    assert len(re.findall(r"^s\.cps:\d+:\d+: error:", text, re.M)) == MAX_SHOWN_ERRORS
    assert text.splitlines()[-2:] == ["... and 70 more errors not shown", f"{MAX_SHOWN_ERRORS + 70} errors"]
    assert e.value.render(limit=None).count(": error:") == MAX_SHOWN_ERRORS + 70
    shown = [d.line for d in e.value.diagnostics[:MAX_SHOWN_ERRORS]]
    assert shown == sorted(shown) and shown[0] == HEAVY.count("\n") + 1  # the first ones, in file order


@pytest.mark.integration
def test_a_file_with_an_error_on_every_line_is_one_screenful(folder):
    Path("s.cps").write_text(HEAVY + "".join(f"entity e{i} : nosuchtype box(0.1, 0.1, 0.1) at loc_a\n"
                                             for i in range(3000)))
    out = cli("check", "s.cps")
    assert out.returncode == 1 and "internal error" not in out.stderr
    assert out.stderr.count("\n") < 6 * MAX_SHOWN_ERRORS
    assert out.stderr.rstrip().endswith(f"... and {3000 - MAX_SHOWN_ERRORS} more errors not shown\n3000 errors")


# ---- what one observation costs -----------------------------------------------------------------

def crowd(n: int, depth: int, novelty: str = "") -> str:
    """n boxes in a grid, and a predicate with `depth` nested `exists` over them."""
    lines = ["scenario crowd", "use kitchen", "robot panda at (0.0, 0.0)",
             "table at (0.375, 0.0) size (0.55, 0.9) height 0.625"]
    for i in range(n):
        lines += [f"location l{i} = ({0.2 + 0.04 * (i % 10):.2f}, {-0.3 + 0.1 * (i // 10):.2f})",
                  f"entity b{i} : item box(0.02, 0.02, 0.02) mass 0.1 at l{i}"]
    names = "abcdefghij"[:depth]
    chain = " and ".join(f"near({v}, {'o' if k == 0 else names[k - 1]}, 0.1)" for k, v in enumerate(names))
    quantifiers = "".join(f"exists {v}: item . " for v in names)
    lines += [f"predicate crowded(o: item) := {quantifiers}{chain}", "goal not at(b0, l0)", novelty]
    return "\n".join(lines) + "\n"


@pytest.mark.integration
def test_a_quantifier_product_too_large_is_refused_at_its_declaration(folder):
    Path("s.cps").write_text(crowd(60, 6))  # `compile` of this never finished
    with pytest.raises(LangError) as e:
        load("s.cps")
    [d] = e.value.diagnostics
    line = next(n for n, text in enumerate(Path("s.cps").read_text().splitlines(), 1) if text.startswith("predicate crowded"))
    assert (d.line, d.col) == (line, 11)
    assert f"the grounding of `crowded` takes {60 ** 7 * 6:.3g} relation checks per observation" in d.message
    assert f"{MAX_EVALUATIONS:,}" in d.message and "narrower type" in d.hint
    out = cli("compile", "s.cps")
    assert out.returncode == 1 and f"s.cps:{line}:11: error: the grounding of `crowded`" in out.stderr


def test_a_novelty_that_crowds_the_world_is_refused_too(folder):
    """The original world is within the bound; the one the novelty makes is not."""
    adds = "\n".join(f"  add entity c{i} : item box(0.02, 0.02, 0.02) mass 0.1 "
                     f"at ({0.2 + 0.04 * (i % 10):.2f}, {0.05 * (i // 10):.2f})" for i in range(40))
    Path("s.cps").write_text(crowd(20, 3, 'novelty many "forty more boxes" {\n' + adds + "\n}"))
    with pytest.raises(LangError) as e:
        load("s.cps")
    [d] = e.value.diagnostics
    assert f"takes {60 ** 4 * 3:.3g} relation checks per observation under novelty `many`" in d.message


def test_within_the_bound_the_count_is_exactly_the_evaluators_work(folder, monkeypatch):
    """`Model.evaluations` is the number of relation and measure calls one observation makes, and
    one for each binding it visits that calls none (`covered(o)`: an `exists` over no lid)."""
    Path("s.cps").write_text(crowd(12, 2))
    model = load("s.cps")
    calls = []
    monkeypatch.setattr(ground, "_relation", lambda name, args, snap: calls.append(name) or False)
    monkeypatch.setattr(ground, "_measure", lambda name, args, snap: calls.append(name) or None)
    Observer(model).observe(nominal_snapshot(model))
    assert len(calls) == sum(model.evaluations().values()) - 12  # covered(o) for each of the 12 boxes
    assert model.evaluations()["crowded"] == 12 ** 3 * 2  # o, a, b; two `near` each
    assert set(calls) <= set(relations.RELATIONS) | set(relations.MEASURES)


@pytest.mark.integration
def test_the_shipped_scenarios_are_far_inside_the_bound():
    for path in sorted((ROOT / "scenarios").glob("*.cps")):
        model = load(path)
        for novelty in (None, *(n.name for n in model.novelties)):
            assert sum(model.world(novelty).evaluations().values()) < 1000, path


# ---- the PDDL reader and diff -------------------------------------------------------------------

def domain(n: int, extra_every: int = 0) -> str:
    acts = "".join(
        f"  (:action push_rate_{i}_5\n    :parameters (?o - item ?l - location)\n"
        f"    :precondition (and (at ?o ?l))\n"
        f"    :effect (and (not (at ?o ?l)){' (moved ?o)' if extra_every and i % extra_every == 0 else ''}))\n"
        for i in range(n))
    return ("(define (domain big)\n  (:requirements :strips :typing :negative-preconditions)\n"
            "  (:types item location - object)\n  (:predicates (at ?o - item ?l - location) (moved ?o - item))\n"
            "  (:action push\n    :parameters (?o - item ?l - location)\n    :precondition (and (at ?o ?l))\n"
            f"    :effect (and (not (at ?o ?l))))\n{acts})\n")


def test_diff_of_thousands_of_variants_names_each_variants_parent():
    """Every `push_rate_<i>_5` is a variant of `push` (looked up by its prefixes, not
    matched against every other name: 1,000 actions once took 4 minutes)."""
    report = compare_domains(read_text(domain(3000)), read_text(domain(3000, extra_every=7)), "a", "b")
    assert report.categories["actions"] == ()  # no variant is taken for an action of its own
    assert [v.name for v in report.variants] == sorted(f"push_rate_{i}_5" for i in range(0, 3000, 7))
    assert {(v.parent, v.kind) for v in report.variants} == {("push", "changed")}


_OLD_RULE = r"_[a-z][a-z0-9_\-]*?_(?:m|neg|-)?[0-9][0-9_]*(?:_[a-z][a-z0-9_\-]*)?"
NAME = lower_names(15)


@settings(max_examples=400, deadline=None)
@given(NAME, NAME)
def test_the_variant_name_rule_is_the_documented_pattern(parent, rest):
    """`named_after` with one precompiled tail is the rule `<parent>_<param>_<value>[_<more>]`."""
    for name in (f"{parent}_{rest}", parent + rest, f"{parent}_rate_{len(rest)}_{rest}", rest):
        expected = name != parent and re.fullmatch(re.escape(parent) + _OLD_RULE, name) is not None
        assert named_after(name, parent) == expected


@pytest.mark.integration
def test_a_file_larger_than_the_reader_takes_is_refused_before_parsing(tmp_path):
    big = tmp_path / "big.pddl"
    big.write_text(domain(1) + ";" + "x" * MAX_PDDL_BYTES + "\n")
    with pytest.raises(PDDLError) as e:
        read_file(big)
    assert "more than the 8 MiB cpsdsl reads" in e.value.diagnostic.message
    for args in (("fmt-pddl", str(big)), ("diff", str(big), str(big))):
        out = cli(*args)
        assert out.returncode == 2 and f"{big}:1:1: error: the file is 8.0 MiB" in out.stderr, out.stderr


# ---- what the planner hands back ----------------------------------------------------------------

@pytest.mark.parametrize("text, message", [
    ("()\n", "malformed at line 1: '()'"),
    ("(push cover loc_a\n", "malformed at line 1"),
    ("(push cover loc_a)\nnonsense\n", "malformed at line 2: 'nonsense'"),
    ("(push (cover) loc_a)\n", "malformed at line 1"),
    ("(push cover loc_a)\n; cost = lots (unit cost)\n", "malformed at line 2"),
    ("\x00\x01\n", "malformed at line 1"),
])
def test_a_malformed_plan_file_is_a_planner_error(text, message):
    with pytest.raises(PlannerError) as e:
        parse_plan(text)
    assert e.value.kind == "error" and message in str(e.value)


def test_a_well_formed_plan_file_reads_as_before():
    steps, cost = parse_plan("(PUSH cover loc_a)\n(uncover_obj cup cover loc_a)\n; cost = 2 (general cost)\n")
    assert steps == (Step("push", ("cover", "loc_a")), Step("uncover_obj", ("cup", "cover", "loc_a"))) and cost == 2.0


@pytest.mark.parametrize("step, message", [
    (Step("teleport", ("cover",)), "the domain has no action `teleport`"),
    (Step("push", ("cover",)), "`push` takes 2 argument(s), not 1"),
    (Step("push", ("cover", "loc_z")), "no object `loc_z`"),
])
def test_a_plan_the_domain_cannot_mean_is_never_executed(step, message):
    """Fast Downward plans the text cpsdsl wrote; a step outside it is the planner's
    fault (a KeyError in the agent before), named with its place in the plan."""
    model = load(ROOT / "scenarios" / "heavy_cover.cps")
    d = domain_ir(model)
    p = problem_ir(model.world("heavier"), initial_facts(model, "heavier"), constants=d.constants)
    good = Step("push", ("cover", "loc_a"))
    assert check_plan(Plan((good,), 1.0, 0.0), d, p).steps == (good,)
    with pytest.raises(PlannerError) as e:
        check_plan(Plan((good, step), 2.0, 0.0), d, p)
    assert e.value.kind == "error" and str(e.value).startswith(f"step 2 of the planner's plan is `{step}`")
    assert message in str(e.value)


# ---- bench rows ---------------------------------------------------------------------------------

def test_a_trial_finished_twice_is_counted_once_with_a_warning():
    row = {"scenario": "heavy_cover", "strategy": "paper", "delta": 3, "status": "ok"}
    rows = [dict(row, trial=0, noe=1), dict(row, trial=1, noe=2), dict(row, trial=0, noe=3),
            dict(row, trial=2, status="crashed"), dict(row, trial=2, noe=4)]
    heard = []
    kept = latest_rows(rows, heard.append)
    assert sorted((r["trial"], r["noe"]) for r in kept) == [(0, 3), (1, 2), (2, 4)]
    assert heard == ["1 trial finished more than once in trials.jsonl (e.g. heavy_cover paper Δn 3 trial 0); "
                     "the latest row of each is counted"]
    assert latest_rows(rows[1:], heard.append) and len(heard) == 1  # a crashed trial re-run is no duplicate
