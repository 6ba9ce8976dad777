"""PDDL emission: golden files, canonical bytes, an independent parser, Fast Downward's plans.

The golden files under tests/golden/<scenario>/ were generated with
`cpsdsl compile` and reviewed by hand: the problem's `:init` is what the agent
observes at time zero in the nominal layout (see docs/language.md), e.g. the
burner's novel world lacks `(powered burner)` because its hidden rule needs a
button press, while the original world has it.  If a scenario's *facts*
change, regenerate them with
    cpsdsl compile scenarios/S.cps --out tests/golden/S
    cpsdsl compile scenarios/S.cps --original --dump pddl   # -> problem.original.pddl
and review the diff.
"""

from __future__ import annotations

import os
import random
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from pddl.logic.base import And, Not
from pddl.logic.predicates import Predicate

from cpsdsl.lang import load
from cpsdsl.model import Fact
from cpsdsl.pddl import planner
from cpsdsl.pddl.compile import compile_model, domain_ir, initial_facts
from cpsdsl.pddl.planner import PlannerError, plan
from conftest import ROOT, main_in_process, strict_domain, strict_problem

pytestmark = pytest.mark.unit

GOLDEN = Path(__file__).resolve().parent / "golden"
NAMES = ("heavy_cover", "light_cover", "burner")

PAPER_PLANS = {
    "heavy_cover": ["push(cover, loc_a)"],
    "light_cover": [
        "push(cover, loc_a)", "uncover_obj(cup, cover, loc_a)", "shake(cup)", "prep_food(cup)",
        "put_on_burner(cup, burner)", "cover_obj(cup, cover, burner)", "cook(cup, burner)",
    ],
}
PAPER_PLANS["burner"] = PAPER_PLANS["light_cover"]


def scenario(name: str):
    return load(ROOT / "scenarios" / f"{name}.cps")


def golden(name: str, file: str) -> str:
    return (GOLDEN / name / file).read_text(encoding="utf-8")


def compiled(name: str, original: bool = False) -> tuple[str, str]:
    model = scenario(name)
    return compile_model(model, None if original else model.default_novelty())


# ---- golden files, byte for byte -------------------------------------------------------------


@pytest.mark.parametrize("name", NAMES)
def test_golden_domain_and_problems(name):
    domain, problem = compiled(name)
    domain_o, original = compiled(name, original=True)
    assert domain == golden(name, "domain.pddl")
    assert problem == golden(name, "problem.pddl")
    assert original == golden(name, "problem.original.pddl")
    # the world does not change the agent's domain
    assert domain_o == domain


def test_the_cli_writes_the_golden_bytes(tmp_path):
    """Through `cli.main` in-process (`compile` in a process: the test below)."""
    for name in NAMES:
        for flags, problem in (([], "problem.pddl"), (["--original"], "problem.original.pddl")):
            out = tmp_path / name / (flags[0][2:] if flags else "default")
            r = main_in_process(["compile", str(ROOT / "scenarios" / f"{name}.cps"), "--out", str(out), *flags])
            assert r.returncode == 0, r.stderr
            assert (out / "domain.pddl").read_bytes() == (GOLDEN / name / "domain.pddl").read_bytes()
            assert (out / "problem.pddl").read_bytes() == (GOLDEN / name / problem).read_bytes()


@pytest.mark.integration
def test_novelty_flag_selects_the_world(tmp_path):
    r = subprocess.run([sys.executable, "-m", "cpsdsl", "compile", str(ROOT / "scenarios" / "burner.cps"),
                        "--novelty", "needs_button", "--dump", "pddl"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert r.stdout == golden("burner", "domain.pddl") + "\n" + golden("burner", "problem.pddl")


def test_golden_init_facts_make_sense_for_the_scene():
    def init(name, file):
        text = golden(name, file)
        return set(re.findall(r"^    (\(.*\))$", text.split("(:init")[1].split(")\n  (:goal")[0], re.M))

    burner_novel, burner_orig = init("burner", "problem.pddl"), init("burner", "problem.original.pddl")
    assert "(powered burner)" in burner_orig and "(powered burner)" not in burner_novel
    assert burner_orig - burner_novel == {"(powered burner)"} and burner_novel < burner_orig
    for name in NAMES:
        for file in ("problem.pddl", "problem.original.pddl"):
            facts = init(name, file)
            # the cover rests on the cup, which stands at loc_a
            assert {"(at cup loc_a)", "(at cover loc_a)", "(covered cup)"} <= facts
            # nothing has happened yet: latched facts and effects of actions are false
            assert not any(f.startswith(("(shaken", "(prepped", "(pressed", "(cooking", "(on_burner")) for f in facts)
            assert all(f"(reachable {o})" in facts and f"(is_visible {o})" in facts for o in ("cup", "cover"))
    # masses are not observable: heavy_cover's two worlds look the same to the agent
    assert init("heavy_cover", "problem.pddl") == init("heavy_cover", "problem.original.pddl")
    assert "(powered burner)" in init("light_cover", "problem.pddl")


def test_goals_in_golden_problems():
    assert "(:goal (not (at cover loc_a)))" in golden("heavy_cover", "problem.pddl")
    for name in ("light_cover", "burner"):
        assert "(:goal (cooking cup))" in golden(name, "problem.pddl")


# ---- canonical and deterministic -------------------------------------------------------------


@pytest.mark.parametrize("name", NAMES)
def test_compiling_twice_gives_the_same_bytes(name):
    assert compiled(name) == compiled(name)
    assert compiled(name, True) == compiled(name, True)


@pytest.mark.integration
def test_same_bytes_across_processes_and_hash_seeds(tmp_path):
    outs = []
    for seed in ("1", "2", "12345"):
        env = {**os.environ, "PYTHONHASHSEED": seed}
        r = subprocess.run([sys.executable, "-m", "cpsdsl", "compile", str(ROOT / "scenarios" / "burner.cps"),
                            "--dump", "pddl"], capture_output=True, env=env, timeout=60)
        assert r.returncode == 0, r.stderr
        outs.append(r.stdout)
    assert outs[0] == outs[1] == outs[2]


def test_declaration_order_does_not_change_the_output(tmp_path):
    """Shuffling the kitchen module's items (and the scenario's entities) gives the same PDDL."""
    text = (ROOT / "domains" / "kitchen.cpsd").read_text(encoding="utf-8")
    head, _, rest = text.partition("\ntype ")
    items = re.split(r"\n(?=type |predicate |action )", "type " + rest)
    rng = random.Random(3)
    types = [i for i in items if i.startswith("type ")]
    others = [i for i in items if not i.startswith("type ")]
    rng.shuffle(others)
    (tmp_path / "domains").mkdir()
    (tmp_path / "domains" / "kitchen.cpsd").write_text(head + "\n" + "\n".join(types + others) + "\n", encoding="utf-8")
    scen = (ROOT / "scenarios" / "burner.cps").read_text(encoding="utf-8").splitlines(keepends=True)
    entity_lines = [i for i, line in enumerate(scen) if line.startswith("entity ")]
    shuffled = [scen[i] for i in entity_lines]
    rng.shuffle(shuffled)
    for i, line in zip(entity_lines, shuffled):
        scen[i] = line
    (tmp_path / "burner.cps").write_text("".join(scen), encoding="utf-8")
    model = load(tmp_path / "burner.cps")
    assert [a.name for a in model.actions] != [a.name for a in scenario("burner").actions]  # really shuffled
    assert compile_model(model, model.default_novelty()) == compiled("burner")
    assert compile_model(model, None) == compiled("burner", True)


# ---- an independent strict parser accepts what is emitted ---------------------------------------


def _atoms(f):
    """The atoms of a parsed goal (atoms, `not`, `and`)."""
    if isinstance(f, Predicate):
        yield f
    elif isinstance(f, Not):
        yield from _atoms(f.argument)
    elif isinstance(f, And):
        for op in f.operands:
            yield from _atoms(op)
    else:
        raise AssertionError(f"unexpected goal construct {f!r}")


def _declared_everything(domain_path: Path, problem_path: Path) -> None:
    """Every atom of :init and :goal uses a declared predicate, with declared objects or constants, at its arity.
    (The `pddl` parser does not check a problem against its domain; Fast Downward does, so we must.)"""
    d, p = strict_domain(domain_path), strict_problem(problem_path)
    declared = {o.name for o in p.objects} | {c.name for c in d.constants}
    arity = {q.name: q.arity for q in d.predicates}
    for atom in [*p.init, *_atoms(p.goal)]:
        assert atom.name in arity, atom
        assert len(atom.terms) == arity[atom.name], atom
        assert {t.name for t in atom.terms} <= declared, (atom, declared)


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("file", ["problem.pddl", "problem.original.pddl"])
def test_pddl_package_accepts_the_golden_files(name, file):
    d = strict_domain(GOLDEN / name / "domain.pddl")
    p = strict_problem(GOLDEN / name / file)
    assert d.name == "kitchen" and p.domain_name == "kitchen"
    assert {a.name for a in d.actions} == {"push", "uncover_obj", "shake", "prep_food", "put_on_burner",
                                           "cover_obj", "cook"}
    assert {str(r) for r in d.requirements} == {":strips", ":typing", ":negative-preconditions"}
    assert len(p.init) == golden(name, file).split("(:goal")[0].count("\n    (")
    _declared_everything(GOLDEN / name / "domain.pddl", GOLDEN / name / file)


def test_pddl_package_accepts_freshly_emitted_variants(tmp_path):
    """Beyond the goldens: a scenario with init facts, several novelties, a removed entity."""
    shutil.copytree(ROOT / "domains", tmp_path / "domains")
    text = (ROOT / "scenarios" / "heavy_cover.cps").read_text(encoding="utf-8")
    text += ('\ninit shaken(cup)\n'
             'novelty gone "the cover is gone" { remove cover }\n'
             'novelty swapped "another lid" {\n  remove cover\n'
             '  add entity plate : lid box(0.1, 0.1, 0.01) mass 0.2 on cup\n}\n')
    (tmp_path / "s.cps").write_text(text, encoding="utf-8")
    model = load(tmp_path / "s.cps")
    for world in [None, *(n.name for n in model.novelties)]:
        domain, problem = compile_model(model, world)
        out = tmp_path / str(world)
        out.mkdir()
        (out / "domain.pddl").write_text(domain)
        (out / "problem.pddl").write_text(problem)
        strict_domain(out / "domain.pddl")
        strict_problem(out / "problem.pddl")
        _declared_everything(out / "domain.pddl", out / "problem.pddl")
        assert "(shaken cup)" in problem


# ---- the initial state ----------------------------------------------------------------------------


def test_initial_facts_are_observed_plus_declared(tmp_path):
    shutil.copytree(ROOT / "domains", tmp_path / "domains")
    base = (ROOT / "scenarios" / "light_cover.cps").read_text(encoding="utf-8")
    (tmp_path / "s.cps").write_text(base + "\ninit shaken(cup), covered(cup)\n", encoding="utf-8")
    model = load(tmp_path / "s.cps")
    plain = initial_facts(scenario("light_cover"), None)
    facts = initial_facts(model, None)
    assert facts == plain | {Fact("shaken", ("cup",))}  # covered(cup) was observed already: no duplicate
    assert Fact("covered", ("cup",)) in plain and Fact("at", ("cover", "loc_a")) in plain


@pytest.mark.integration
def test_a_removed_entity_named_by_the_goal_is_still_declared(tmp_path):
    """The goal names `cover`; a novelty removing it must not leave an undeclared object."""
    shutil.copytree(ROOT / "domains", tmp_path / "domains")
    text = (ROOT / "scenarios" / "heavy_cover.cps").read_text(encoding="utf-8")
    (tmp_path / "s.cps").write_text(text + '\nnovelty gone "no cover" { remove cover }\n', encoding="utf-8")
    model = load(tmp_path / "s.cps")
    domain, problem = compile_model(model, "gone")
    assert "    cover - item\n" in problem  # typed by the predicate that names it
    assert "(at cover" not in problem.split("(:goal")[0]  # and nothing holds of it
    # with no cover on it, the goal `not at(cover, loc_a)` already holds
    assert plan(domain, problem).steps == ()


# ---- requirements are computed from use ------------------------------------------------------------


def _domain_of(tmp_path: Path, body: str) -> str:
    (tmp_path / "d.cpsd").write_text("domain d\ntype item\n" + body, encoding="utf-8")
    from cpsdsl.pddl.render import render_domain

    return render_domain(domain_ir(load(tmp_path / "d.cpsd")))


def test_requirements_without_negative_preconditions(tmp_path):
    text = _domain_of(tmp_path, "predicate seen(o: item) := visible(o)\n"
                                "action look(o: item) controller wait pre seen(o) eff not seen(o)\n")
    assert "(:requirements :strips :typing)" in text
    assert ":negative-preconditions" not in text


def test_requirements_with_negative_preconditions(tmp_path):
    text = _domain_of(tmp_path, "predicate seen(o: item) := visible(o)\n"
                                "action look(o: item) controller wait pre not seen(o) eff seen(o)\n")
    assert "(:requirements :negative-preconditions :strips :typing)" in text
    assert "(not (seen ?o))" in text


def test_an_action_without_pre_or_eff_and_no_predicates(tmp_path):
    text = _domain_of(tmp_path, "action idle() controller wait\n")
    # Fast Downward needs an :effect and the `pddl` package both sections: empty ones print as (and)
    assert "  (:action idle\n    :parameters ()\n    :precondition (and)\n    :effect (and)\n  )\n" in text
    # PDDL's :predicates needs at least one; an empty section is left out
    assert ":predicates" not in text
    (tmp_path / "idle.pddl").write_text(text)
    strict_domain(tmp_path / "idle.pddl")


@pytest.mark.integration
def test_fast_downward_accepts_actions_without_pre_or_eff(tmp_path):
    text = _domain_of(tmp_path, "predicate done() := true\naction idle() controller wait\n"
                                "action finish() controller wait eff done()\n")
    problem = "(define (problem p) (:domain d) (:objects) (:init) (:goal (done)))\n"
    assert [str(s) for s in plan(text, problem).steps] == ["finish()"]


# ---- Fast Downward returns the paper's plans ----------------------------------------------------------


@pytest.mark.integration
@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("file", ["problem.pddl", "problem.original.pddl"])
def test_fast_downward_finds_the_papers_plan(name, file):
    result = plan(golden(name, "domain.pddl"), golden(name, file))
    assert [str(s) for s in result.steps] == PAPER_PLANS[name]
    assert result.cost == len(PAPER_PLANS[name]) and result.wall_s > 0


@pytest.mark.integration
def test_planner_unsolvable():
    domain = golden("burner", "domain.pddl")
    problem = golden("burner", "problem.pddl").replace("(:goal (cooking cup))", "(:goal (pressed r_btn))")
    with pytest.raises(PlannerError) as e:
        plan(domain, problem)
    assert e.value.kind == "unsolvable"


@pytest.mark.integration
def test_planner_unsolvable_by_a_contradiction():
    domain = golden("heavy_cover", "domain.pddl")
    problem = golden("heavy_cover", "problem.pddl").replace(
        "(:goal (not (at cover loc_a)))", "(:goal (and (not (at cover loc_a)) (at cover loc_a)))")
    with pytest.raises(PlannerError) as e:
        plan(domain, problem)
    assert e.value.kind == "unsolvable"


@pytest.mark.integration
def test_planner_timeout():
    with pytest.raises(PlannerError) as e:
        plan(golden("burner", "domain.pddl"), golden("burner", "problem.pddl"), timeout_s=0.001)
    assert e.value.kind == "timeout" and "0.001 s" in str(e.value)


@pytest.mark.integration
def test_planner_error_on_broken_pddl():
    with pytest.raises(PlannerError) as e:
        plan(golden("heavy_cover", "domain.pddl"), golden("heavy_cover", "problem.pddl").replace("cup - container", ""))
    assert e.value.kind == "error"


def test_plan_file_parsing():
    steps, cost = planner.parse_plan("(push cover loc_a)\n(shake cup)\n; cost = 2 (unit cost)\n")
    assert [str(s) for s in steps] == ["push(cover, loc_a)", "shake(cup)"] and cost == 2.0


# ---- --dump shows each stage ----------------------------------------------------------------------


def test_dump_stages():
    import yaml

    def dump(stage):
        r = main_in_process(["compile", "scenarios/heavy_cover.cps", "--dump", stage])
        assert r.returncode == 0, r.stderr
        return r.stdout

    ast_lines = dump("ast").splitlines()
    assert ast_lines[0] == "# domains/kitchen.cpsd" and "# scenarios/heavy_cover.cps" in ast_lines
    assert "Header(kind='scenario', name=heavy_cover)" in ast_lines
    model = yaml.safe_load(dump("model"))
    assert model["name"] == "heavy_cover" and model["domain"] == "kitchen"
    assert [n["name"] for n in model["novelties"]] == ["heavier"]
    assert model["problem"]["goal"] == [{"predicate": "at", "args": ["cover", "loc_a"], "positive": False}]
    assert dump("pddl") == golden("heavy_cover", "domain.pddl") + "\n" + golden("heavy_cover", "problem.pddl")
