"""`cpsdsl diff` and `cpsdsl fmt-pddl`: semantic equality, reports, formats, run directories, exit codes."""

from __future__ import annotations

import json
import os
import random
import shutil
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cpsdsl.pddl import ir
from cpsdsl.cli.authoring import diff_command, fmt_pddl_command as fmt_command
from cpsdsl.pddl.diff import compare_domains, grounding, parent_of, rename
from cpsdsl.pddl.read import read_text

from test_pddl_read import domains
from conftest import ROOT

pytestmark = pytest.mark.unit

DATA = Path(__file__).parent / "data" / "pddl"
DOMAINS = ["blocksworld", "gripper", "logistics", "briefcase", "kitchen", "kitchen.learned"]


def run(capsys, a, b=None, fmt="human", stat=False, color=False):
    code = diff_command(str(a), str(b) if b else None, fmt, stat, color)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("name", DOMAINS + ["blocksworld-p1", "logistics-p1", "briefcase-p1"])
@pytest.mark.parametrize("fmt", ["human", "unified"])
def test_a_file_against_itself_is_empty_and_equal(capsys, name, fmt):
    assert run(capsys, DATA / f"{name}.pddl", DATA / f"{name}.pddl", fmt) == (0, "", "")


@pytest.mark.parametrize("other", ["blocksworld-reordered", "blocksworld-renamed"])
@pytest.mark.parametrize("fmt", ["human", "unified"])
def test_reordered_and_renamed_copies_are_equal_both_ways(capsys, other, fmt):
    a, b = DATA / "blocksworld.pddl", DATA / f"{other}.pddl"
    assert run(capsys, a, b, fmt) == (0, "", "")
    assert run(capsys, b, a, fmt) == (0, "", "")


CHANGED = """\
--- {a}
+++ {b}
requirements
  + :negative-preconditions
types
  + surface - object
  ~ block - object  ->  block - surface
predicates
  + (dusty ?x - block)
  ~ (clear ?x - block)  ->  (clear ?x - surface)
  ~ (on ?x - block ?y - block)  ->  (on ?x - block ?y - surface)
actions
  - put-down (?x - block)
  + wipe (?b - block)
  ~ pick-up (?x - block)
      precondition - (handempty)
      effect       + (dusty ?x)
  ~ stack (?x - block ?y - block)
      parameters   ~ ?y - block  ->  ?y - surface
  ~ unstack (?x - block ?y - block)
      precondition + (not (dusty ?x))
"""


def test_genuine_changes_are_listed_per_category_in_the_first_files_names(capsys):
    a, b = DATA / "blocksworld.pddl", DATA / "blocksworld-changed.pddl"
    assert run(capsys, a, b) == (1, CHANGED.format(a=a, b=b), "")


def test_the_reverse_diff_is_written_in_the_other_files_names(capsys):
    a, b = DATA / "blocksworld-changed.pddl", DATA / "blocksworld.pddl"
    code, out, _ = run(capsys, a, b)
    assert code == 1
    assert "  ~ pick-up (?b - block)\n      precondition + (handempty)\n      effect       - (dusty ?b)\n" in out
    assert "  + put-down (?x - block)\n" in out and "  - wipe (?b - block)\n" in out


def test_stat_has_one_line_per_category_that_differs(capsys):
    code, out, _ = run(capsys, DATA / "blocksworld.pddl", DATA / "blocksworld-changed.pddl", stat=True)
    assert (code, out) == (1, "requirements  +1 -0 ~0\ntypes         +1 -0 ~1\npredicates    +1 -0 ~2\nactions       +1 -1 ~3\n")


def test_unified_diff_of_canonical_texts_sees_through_renaming(capsys):
    a, b = DATA / "blocksworld.pddl", DATA / "blocksworld-changed.pddl"
    code, out, _ = run(capsys, a, b, "unified")
    assert code == 1
    lines = out.splitlines()
    assert lines[:2] == [f"--- {a}", f"+++ {b}"]
    assert "-      (handempty)" in lines and "+      (dusty ?x)" in lines  # ?b of the second file shown as ?x
    assert "+  (:action wipe" in lines and "-  (:action put-down" in lines


def test_json_report(capsys):
    code, out, _ = run(capsys, DATA / "blocksworld.pddl", DATA / "blocksworld-changed.pddl", "json")
    report = json.loads(out)
    assert code == 1 and report["kind"] == "domain" and report["equal"] is False
    assert report["categories"]["requirements"] == [{"kind": "added", "text": ":negative-preconditions"}]
    pick = next(e for e in report["categories"]["actions"] if e["text"].startswith("pick-up"))
    assert pick["details"] == [
        {"kind": "removed", "text": "(handempty)", "part": "precondition"},
        {"kind": "added", "text": "(dusty ?x)", "part": "effect"},
    ]
    code, out, _ = run(capsys, DATA / "gripper.pddl", DATA / "gripper.pddl", "json")
    assert code == 0 and json.loads(out)["equal"] is True


def test_problems_compare_objects_init_goal_and_values(capsys, tmp_path):
    a, b = DATA / "blocksworld-p1.pddl", DATA / "blocksworld-p1-changed.pddl"
    code, out, _ = run(capsys, a, b)
    assert (code, out) == (1, f"--- {a}\n+++ {b}\nobjects\n  + d - block\ninit\n  - (ontable b)\n  + (on b d)\n  + (ontable d)\ngoal\n  + (on c d)\n")
    c = tmp_path / "costs.pddl"
    c.write_text((DATA / "logistics-p1.pddl").read_text().replace("(= (road-length home1 port1) 3)", "(= (road-length home1 port1) 7)"))
    code, out, _ = run(capsys, DATA / "logistics-p1.pddl", c)
    assert code == 1 and "init\n  ~ (= (road-length home1 port1) 3)  ->  (= (road-length home1 port1) 7)\n" in out


def test_colour_on_a_terminal_and_plain_when_piped(capsys):
    a, b = DATA / "blocksworld.pddl", DATA / "blocksworld-changed.pddl"
    assert "\x1b[" in run(capsys, a, b, color=True)[1]
    assert "\x1b[" not in run(capsys, a, b, color=False)[1]
    assert "\x1b[" not in run(capsys, a, b, color=None)[1]  # capsys is not a terminal


# ---------------------------------------------------------------- learned variants

VARIANTS = """\
learned variants
  press
    + press_force_12_5  press + (powered burner)  (force=12.5, defocused, episode 4, seed 0)
  push
    + push_orientation_90  push + (holding ?o) + (not (handempty))  (orientation=90, defocused, episode 3, seed 0)
    + push_rate_76_5       same as push  (rate=76.5, focused, episode 2, seed 0)
"""


def test_learned_variants_are_grouped_under_their_parent_and_summarised(capsys):
    a, b = DATA / "kitchen.pddl", DATA / "kitchen.learned.pddl"
    code, out, _ = run(capsys, a, b)
    assert code == 1
    assert out == f"--- {a}\n+++ {b}\nconstants\n  + burner - heater\n" + VARIANTS


def test_without_provenance_comments_the_name_rule_groups_the_same(capsys, tmp_path):
    bare = tmp_path / "learned.pddl"
    bare.write_text("\n".join(line for line in (DATA / "kitchen.learned.pddl").read_text().splitlines() if "learned:" not in line))
    code, out, _ = run(capsys, DATA / "kitchen.pddl", bare, "json")
    variants = {v["name"]: (v["parent"], v["summary"], v["provenance"]) for v in json.loads(out)["variants"]}
    assert variants == {
        "press_force_12_5": ("press", "press + (powered burner)", {}),
        "push_orientation_90": ("push", "push + (holding ?o) + (not (handempty))", {}),
        "push_rate_76_5": ("push", "same as push", {}),
    }


def test_the_name_rule_needs_a_parameter_and_a_number():
    def action(name, comment=()):
        return ir.ActionIR(name, (), None, None, comment)

    names = {"pick", "pick_up", "push", "push_fast"}
    assert parent_of(action("pick_up"), names) is None
    assert parent_of(action("push_rate_76_5"), names) == "push"
    assert parent_of(action("push_fast_rate_3"), names) == "push_fast"  # the longest parent wins
    assert parent_of(action("push_movement_magnitude_0_13"), names) == "push"
    assert parent_of(action("push_rate_1_r_btn"), names) == "push"  # arguments bound to objects
    assert parent_of(action("nudge", ("learned: parent=push param=rate value=3",)), names) == "push"


def test_variants_that_changed_between_two_learned_domains(capsys, tmp_path):
    other = tmp_path / "seed1.pddl"
    other.write_text((DATA / "kitchen.learned.pddl").read_text().replace("(and (pressed ?b) (powered burner))", "(pressed ?b)"))
    code, out, _ = run(capsys, DATA / "kitchen.learned.pddl", other)
    assert code == 1
    assert out.endswith(
        "learned variants\n  press\n"
        "    ~ press_force_12_5  same as press  (force=12.5, defocused, episode 4, seed 0)\n"
        "        effect       - (powered burner)\n"
    )


# The run directories of the paper's three scenarios, as `cpsdsl run scenarios/<name>.cps --seed 0`
# wrote them (domain.pddl and domain.learned.pddl only).
RUNS = DATA / "runs"


def variants_of(capsys, *args):
    code, out, _ = run(capsys, *args, fmt="json")
    report = json.loads(out)
    return code, report, {v["name"]: (v["kind"], v["parent"], v["summary"]) for v in report["variants"]}


def test_what_the_three_scenarios_learned(capsys):
    code, report, heavy = variants_of(capsys, RUNS / "heavy_cover")
    assert code == 1 and heavy == {"push_orientation_180": ("added", "push", "same as push; cost 10 -> 1")}
    # the learned domain adds action costs: reported once, not as a change of every action
    assert report["categories"]["actions"] == []
    assert report["categories"]["functions"] == [{"kind": "added", "text": "(total-cost)"}]

    _, _, light = variants_of(capsys, RUNS / "light_cover")
    assert len(light) == 14 and all(summary.startswith("same as ") for _, _, summary in light.values())

    _, _, burner = variants_of(capsys, RUNS / "burner")
    assert burner["push_rate_1_r_btn"] == ("added", "push", "push with ?o=r_btn ?from=loc_e - (not (at r_btn loc_e)) + (powered burner) + (pressed r_btn)")
    assert burner["push_orientation_60"] == ("added", "push", "push - (not (at ?o ?from)) + (pressed ?o)")


def test_two_scenarios_learned_domains_compared(capsys):
    code, report, changed = variants_of(capsys, RUNS / "light_cover", RUNS / "burner")
    assert code == 1
    assert changed["push_orientation_180"] == ("changed", "push", "same as push")
    assert report["variants"][[v["name"] for v in report["variants"]].index("push_orientation_180")]["details"] == [
        {"kind": "changed", "text": "1", "new": "10", "part": "cost"}
    ]
    assert {n for n, (kind, _, _) in changed.items() if kind == "changed"} == {"push_orientation_120", "push_orientation_180"}


def test_real_variants_are_grouped_by_name_alone_too(capsys, tmp_path):
    run_dir = tmp_path / "burner"
    run_dir.mkdir()
    shutil.copy(RUNS / "burner" / "domain.pddl", run_dir)
    text = (RUNS / "burner" / "domain.learned.pddl").read_text()
    (run_dir / "domain.learned.pddl").write_text("\n".join(line for line in text.splitlines() if "; learned:" not in line))
    _, _, with_comments = variants_of(capsys, RUNS / "burner")
    _, _, without = variants_of(capsys, run_dir)
    assert without == with_comments


def test_grounding_finds_the_bound_arguments():
    push = read_text("""(define (domain d) (:types item location) (:constants r_btn - item loc_e - location)
      (:predicates (at ?o - item ?l - location) (pressed ?o - item))
      (:action push :parameters (?o - item ?from - location) :precondition (at ?o ?from) :effect (not (at ?o ?from)))
      (:action push_rate_1_r_btn :parameters () :precondition (at r_btn loc_e) :effect (pressed r_btn))
      (:action push_rate_2_r_btn :parameters (?from - location) :precondition (at r_btn ?from) :effect (not (at r_btn ?from))))""")
    parent, bound, half = push.actions
    assert grounding(parent, bound) == {"?o": "r_btn", "?from": "loc_e"}
    assert grounding(parent, half) == {"?o": "r_btn", "?from": "?from"}
    report = compare_domains(replace(push, actions=(parent,)), push, "a", "b")
    assert {v.name: v.summary for v in report.variants} == {
        "push_rate_1_r_btn": "push with ?o=r_btn ?from=loc_e - (not (at r_btn loc_e)) + (pressed r_btn)",
        "push_rate_2_r_btn": "same as push with ?o=r_btn",
    }


def test_grounding_gives_up_on_too_many_bindings():
    n, k = 8, 12
    constants = " ".join(f"c{i}" for i in range(k))
    chain = " ".join(f"(r ?p{i} ?p{(i + 1) % n})" for i in range(n))
    everything = " ".join(f"(r c{i} c{j})" for i in range(k) for j in range(k))
    d = read_text(
        f"(define (domain d) (:constants {constants}) (:predicates (r ?a ?b))"
        f" (:action a :parameters ({' '.join(f'?p{i}' for i in range(n))}) :precondition (and {chain}) :effect (r ?p0 ?p0))"
        f" (:action a_x_1_c :parameters () :precondition (and {everything}) :effect (r c0 c0)))"
    )
    assert grounding(*d.actions) == {}  # 12**8 bindings: compared by position instead


# ---------------------------------------------------------------- semantics


def test_requirements_compare_as_sets_with_composites_spelled_out():
    base = "(define (domain d) (:requirements {}) (:predicates (p)) (:action a :parameters () :effect (p)))"
    adl = read_text(base.format(":adl"))
    spelled = read_text(base.format(":typing :strips :equality :negative-preconditions :disjunctive-preconditions :existential-preconditions :universal-preconditions :conditional-effects"))
    assert compare_domains(adl, spelled, "a", "b").equal
    assert compare_domains(read_text(base.format("")), read_text(base.format(":strips")), "a", "b").equal
    assert not compare_domains(adl, read_text(base.format(":strips :typing")), "a", "b").equal


def test_quantified_variables_compare_up_to_renaming():
    base = "(define (domain d) (:predicates (p ?x ?y)) (:action a :parameters (?x) :precondition (exists (?{}) (p ?x ?{})) :effect (p ?x ?x)))"
    assert compare_domains(read_text(base.format("y", "y")), read_text(base.format("z", "z")), "a", "b").equal
    assert not compare_domains(read_text(base.format("y", "y")), read_text(base.format("z", "x")), "a", "b").equal


def test_renaming_does_not_capture_bound_variables():
    f = ir.Exists((("?x", "t"),), ir.Atom("p", ("?a", "?x")))
    assert rename(f, {"?a": "?x"}) == ir.Exists((("?x2", "t"),), ir.Atom("p", ("?x", "?x2")))
    assert rename(ir.Forall((("?a", "t"),), ir.Atom("p", ("?a",))), {"?a": "?b"}) == ir.Forall((("?a", "t"),), ir.Atom("p", ("?a",)))


def test_swapped_parameters_are_a_change():
    base = "(define (domain d) (:predicates (on ?x ?y)) (:action a :parameters ({}) :precondition (on ?x ?y) :effect (not (on ?x ?y))))"
    assert not compare_domains(read_text(base.format("?x ?y")), read_text(base.format("?y ?x")), "a", "b").equal


def scramble(d: ir.DomainIR, shuffle) -> ir.DomainIR:
    """`d` with every collection and conjunction reordered by `shuffle` and every action parameter renamed."""

    def conj(f):
        return ir.And(shuffle(ir.conjuncts(f))) if f is not None else None

    actions = []
    for a in d.actions:
        m = {v: f"?r{i}" for i, (v, _) in enumerate(a.params)}
        actions.append(replace(a, params=tuple((m[v], t) for v, t in a.params), pre=conj(rename(a.pre, m)), eff=conj(rename(a.eff, m)), comment=()))
    return replace(d, types=shuffle(d.types), predicates=shuffle(d.predicates), actions=shuffle(actions), requirements=shuffle(d.requirements), comment=())


@pytest.mark.parametrize("name", DOMAINS + ["runs/burner/domain.learned"])
def test_scrambled_fixtures_are_equal_both_ways(name):
    d = read_text((DATA / f"{name}.pddl").read_text())
    rng = random.Random(name)
    copy = scramble(d, lambda xs: tuple(rng.sample(list(xs), len(xs))))
    assert copy != d
    assert compare_domains(d, copy, "a", "b").equal and compare_domains(copy, d, "b", "a").equal


@st.composite
def scrambled(draw):
    """A generated domain, and a scrambled copy."""
    d = draw(domains())
    return d, scramble(d, lambda xs: tuple(draw(st.permutations(list(xs)))))


@settings(max_examples=60, deadline=None)
@given(scrambled())
def test_scrambled_copies_are_equal_both_ways(pair):
    d, copy = pair
    assert compare_domains(d, copy, "a", "b").equal
    assert compare_domains(copy, d, "b", "a").equal


@settings(max_examples=50, deadline=None)
@given(scrambled(), st.data())
def test_dropping_an_effect_literal_is_seen(pair, data):
    d, copy = pair
    i = data.draw(st.integers(0, len(copy.actions) - 1))
    a = copy.actions[i]
    effects = ir.conjuncts(ir.canonical_formula(a.eff))
    dropped = replace(a, eff=ir.conjoin(effects[1:]))
    changed = replace(copy, actions=copy.actions[:i] + (dropped,) + copy.actions[i + 1 :])
    report = compare_domains(d, changed, "a", "b")
    changed_actions = [(e.kind, e.text.split()[0]) for e in report.categories["actions"]] + [(v.kind, v.name) for v in report.variants]
    assert changed_actions == [("changed", a.name)]


# ---------------------------------------------------------------- arguments and trouble


@pytest.fixture
def runs(tmp_path):
    """Two run directories: seed0 learned the kitchen variants, seed1 learned nothing new."""
    for name, learned in (("seed0", "kitchen.learned.pddl"), ("seed1", "kitchen.pddl")):
        (tmp_path / name).mkdir()
        shutil.copy(DATA / "kitchen.pddl", tmp_path / name / "domain.pddl")
        shutil.copy(DATA / learned, tmp_path / name / "domain.learned.pddl")
    return tmp_path


def test_one_run_directory_compares_its_original_with_its_learned_domain(capsys, runs):
    code, out, _ = run(capsys, runs / "seed0")
    assert code == 1 and out.startswith(f"--- {runs / 'seed0' / 'domain.pddl'}\n+++ {runs / 'seed0' / 'domain.learned.pddl'}\n")
    assert run(capsys, runs / "seed1")[0] == 0


def test_two_run_directories_compare_their_learned_domains(capsys, runs):
    code, out, _ = run(capsys, runs / "seed1", runs / "seed0")
    assert code == 1 and out.startswith(f"--- {runs / 'seed1' / 'domain.learned.pddl'}\n")
    assert run(capsys, runs / "seed0" / "domain.pddl", runs / "seed1")[0] == 0  # a directory stands for its learned domain


@pytest.mark.parametrize(
    "args, message",
    [
        (("blocksworld.pddl", "blocksworld-p1.pddl"), "cpsdsl diff: error: {d}/blocksworld.pddl is a domain and {d}/blocksworld-p1.pddl is a problem; compare two domains or two problems\n"),
        (("blocksworld.pddl", None), "cpsdsl diff: error: {d}/blocksworld.pddl: give a second file to compare with, or a run directory\n"),
        (("missing.pddl", "blocksworld.pddl"), "cpsdsl diff: error: {d}/missing.pddl: no such file\n"),
        (("bad", None), "cpsdsl diff: error: {d}/bad: a run directory should contain domain.pddl, and this one does not\n"),
    ],
)
def test_trouble_is_exit_2_with_a_message(capsys, args, message):
    a, b = args
    code, out, err = run(capsys, DATA / a, DATA / b if b else None)
    assert (code, out, err) == (2, "", message.format(d=DATA))


def test_malformed_pddl_is_exit_2_with_a_located_error(capsys):
    code, out, err = run(capsys, DATA / "blocksworld.pddl", DATA / "bad" / "unclosed-action.pddl")
    assert code == 2 and out == ""
    assert err.startswith(f"{DATA / 'bad' / 'unclosed-action.pddl'}:8:3: error: unexpected `(`\n")


def test_fmt_prints_the_canonical_form(capsys):
    assert fmt_command(str(DATA / "blocksworld-reordered.pddl")) == 0
    reordered = capsys.readouterr().out
    assert fmt_command(str(DATA / "blocksworld.pddl")) == 0
    original = capsys.readouterr().out
    code = [line for line in reordered.splitlines() if not line.lstrip().startswith(";")]
    assert code == [line for line in original.splitlines() if not line.lstrip().startswith(";")]
    assert reordered.startswith("; The same blocksworld: actions, declarations and conjuncts shuffled,\n")
    assert "  ; stacking\n  (:action stack\n" in reordered  # a comment right above an action stays with it
    assert fmt_command(str(DATA / "bad" / "no-goal.pddl")) == 2
    assert capsys.readouterr().err.startswith(f"{DATA / 'bad' / 'no-goal.pddl'}:4:19: error:")


# ---------------------------------------------------------------- through the command line and git


def cli(*args, cwd=ROOT):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, "-m", "cpsdsl", *args], cwd=cwd, capture_output=True, text=True, env=env, timeout=120)


@pytest.mark.integration
def test_the_cli_runs_diff_and_fmt_with_diff_exit_codes():
    same = cli("diff", str(DATA / "blocksworld.pddl"), str(DATA / "blocksworld-renamed.pddl"))
    assert (same.returncode, same.stdout) == (0, "")
    changed = cli("diff", "--stat", str(DATA / "blocksworld.pddl"), str(DATA / "blocksworld-changed.pddl"))
    assert changed.returncode == 1 and changed.stdout.startswith("requirements  +1 -0 ~0\n")
    bad = cli("diff", str(DATA / "blocksworld.pddl"), str(DATA / "bad" / "extra-paren.pddl"))
    assert bad.returncode == 2 and "Traceback" not in bad.stderr and ":6:3: error: unexpected `(`" in bad.stderr
    fmt = cli("fmt-pddl", str(DATA / "gripper.pddl"))
    assert fmt.returncode == 0 and fmt.stdout.startswith("; Gripper, typed")


@pytest.mark.integration
def test_git_diff_is_semantic_with_the_documented_textconv(tmp_path):
    # the `cpsdsl` console script installed next to this interpreter
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}"}

    def git(*args):
        cmd = ["git", "-c", "user.name=t", "-c", "user.email=t@t", *args]
        return subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, check=True, env=env).stdout

    git("init", "-q")
    (tmp_path / ".gitattributes").write_text("*.pddl diff=pddl\n")  # exactly as docs/diff.md says
    git("config", "diff.pddl.textconv", "cpsdsl fmt-pddl")
    shutil.copy(DATA / "blocksworld.pddl", tmp_path / "domain.pddl")
    git("add", ".")
    git("commit", "-qm", "original")
    shutil.copy(DATA / "blocksworld-reordered.pddl", tmp_path / "domain.pddl")
    shown = [line for line in git("diff", "-U0", "--", "domain.pddl").splitlines() if line[:1] in "+-" and not line.startswith(("+++", "---"))]
    assert shown and all(line[1:].lstrip().startswith(";") for line in shown)  # only comments differ
    shutil.copy(DATA / "blocksworld-changed.pddl", tmp_path / "domain.pddl")
    changed = git("diff", "--", "domain.pddl")
    assert "-      (handempty)" in changed and "+  (:action wipe" in changed
