"""Planner choice (issue 14): the `pddl.planner` registry, `--planner` on run, compile --plan and
bench, plan validation, and the plan files of a run directory.

Every planner here is the real one: Fast Downward from the up-fast-downward wheel, Unified
Planning's engines and its plan validator.  A missing package is a real environment without
it: a child `python -S` whose path holds the checkout and links to every installed package
but the hidden ones.
"""

from __future__ import annotations

import importlib.metadata
import json
import os
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

from cpsdsl.cli import main
from cpsdsl.cps.agent import Options
from cpsdsl.cps.run import run_scenario
from cpsdsl.rundir.layout import plan_file
from cpsdsl.lang import load
from cpsdsl.pddl import planner
from cpsdsl.pddl.planner import (DEFAULT_PLANNER, PLANNERS, Plan, PlannerError, Step, fast_downward_script,
                                 parse_plan, resolve, validate_plan)
from cpsdsl.pddl.read import read_file, read_text
from cpsdsl.symbolic.rules import load_rules
from conftest import ROOT, records

pytestmark = pytest.mark.integration

GOLDEN = ROOT / "tests" / "golden"
RULES = ROOT / "scenarios" / "kitchen.rules.yaml"
SEVEN = ["push(cover, loc_a)", "uncover_obj(cup, cover, loc_a)", "shake(cup)", "prep_food(cup)",
         "put_on_burner(cup, burner)", "cover_obj(cup, cover, burner)", "cook(cup, burner)"]


def golden(name: str, file: str):
    return read_file(GOLDEN / name / file)


def symbolic_run(name: str, out: Path, **options) -> dict:
    model = load(ROOT / "scenarios" / f"{name}.cps")
    return run_scenario(model, model.default_novelty(), Options(**options), out, backend="symbolic",
                        world_options={"rules": load_rules(RULES)})


def cpsdsl(*args, env=None, python=(sys.executable,)) -> subprocess.CompletedProcess:
    return subprocess.run([*python, "-m", "cpsdsl", *map(str, args)], capture_output=True, text=True, timeout=300,
                          cwd=ROOT, env=env)


def without(tmp_path: Path, *hidden: str, keep_metadata: bool = False) -> dict:
    """The environment of a child `python -S` with every installed package but `hidden`, their
    dist-info too unless `keep_metadata` (a package directory gone alone: a broken install)."""
    site = Path(sysconfig.get_paths()["purelib"])
    shadow = tmp_path / "site-packages"
    shadow.mkdir(parents=True)
    for entry in site.iterdir():
        if not any(entry.name == h or (entry.name.startswith(h + "-") and not keep_metadata) for h in hidden):
            (shadow / entry.name).symlink_to(entry)
    return {**os.environ, "PYTHONPATH": os.pathsep.join((str(ROOT), str(shadow)))}


# ---- the registry ---------------------------------------------------------------------------------


def test_the_default_is_the_search_the_agent_always_used():
    assert DEFAULT_PLANNER == "fd:astar(lmcut())" and Options().planner == DEFAULT_PLANNER
    assert set(PLANNERS) == {"fd", "up"}
    p = resolve(DEFAULT_PLANNER, costs=True)
    assert (p.config, p.costs, p.optimal, p.warning()) == ("astar(lmcut())", True, True, None)


def test_fast_downward_is_found_through_its_installation_record():
    files = importlib.metadata.files("up-fast-downward")
    listed = [f for f in files if f.name == "fast-downward.py"]
    assert fast_downward_script() == Path(listed[0].locate()) and fast_downward_script().is_file()


@pytest.mark.parametrize("name, optimal", [("fd:lama-first", False), ("fd:seq-opt-lmcut", True),
                                           ("fd:astar(blind())", True), ("fd:lazy_greedy([ff()])", False),
                                           ("fd:lama", False)])
def test_fast_downward_aliases_and_search_strings_solve_the_burner(name, optimal):
    p = resolve(name, costs=True)
    found = p.solve(golden("burner", "domain.pddl"), golden("burner", "problem.original.pddl"))
    assert [str(s) for s in found.steps] == SEVEN and found.cost == 7
    assert p.optimal == optimal and (p.warning() is None) == optimal


@pytest.mark.parametrize("name, words", [
    ("nope", "unknown planner `nope`"), ("zz:lama", "unknown planner `zz:lama`"), ("fd:", "unknown planner"),
    ("fd:no-such-alias", "Fast Downward has no alias `no-such-alias`"),
    ("up:no-such-engine", "Unified Planning has no oneshot engine `no-such-engine`"),
])
def test_unknown_planners_are_named(name, words):
    with pytest.raises(PlannerError) as e:
        resolve(name)
    assert e.value.kind == "unknown" and words in str(e.value)


def test_a_planner_that_cannot_run_is_refused_by_its_probe():
    with pytest.raises(PlannerError) as e:
        resolve("fd:astar(lmcut(").probe()
    assert e.value.kind == "unsupported" and "1 token(s) required" in str(e.value)


# ---- Unified Planning -----------------------------------------------------------------------------


@pytest.fixture(scope="module")
def learned(tmp_path_factory):
    """A real learned domain: the burner on the symbolic backend (a defocused press, a revised cook)."""
    out = tmp_path_factory.mktemp("learned-burner")
    assert symbolic_run("burner", out)["solved"]
    return out


def test_up_engines_plan_the_learned_domain_with_its_costs(learned):
    d, p = read_file(learned / "domain.learned.pddl"), read_file(learned / "problem.learned.pddl")
    fd = resolve(DEFAULT_PLANNER, costs=True).solve(d, p)
    opt = resolve("up:fast-downward-opt", costs=True)
    assert opt.optimal and opt.warning() is None
    assert opt.solve(d, p, validate=True).cost == fd.cost == 71  # the cheap press, then the seven steps
    sat = resolve("up:fast-downward", costs=True)
    assert not sat.optimal and "not known to return cost-optimal plans" in sat.warning()
    # what it warns of is true of the knowledge form: lessons are preconditions it follows, costs are not
    assert "followed with --knowledge" in sat.warning() and "in its knowledge" in sat.warning(lessons=False)
    assert sat.solve(d, p).cost >= fd.cost


def test_an_engine_that_ignores_costs_is_refused_for_the_agent_and_told_what_it_lacks():
    with pytest.raises(PlannerError) as e:
        resolve("up:pyperplan", costs=True)
    assert e.value.kind == "unsupported" and "does not read action costs" in str(e.value)
    with pytest.raises(PlannerError) as e:  # the costs dialect has negative preconditions
        resolve("up:pyperplan").solve(golden("heavy_cover", "domain.pddl"), golden("heavy_cover", "problem.pddl"))
    assert e.value.kind == "unsupported" and "NEGATIVE_CONDITIONS" in str(e.value)


def test_compile_plan_with_pyperplan_on_the_strips_dialect(tmp_path):
    r = cpsdsl("compile", "scenarios/heavy_cover.cps", "--plan", "--planner", "up:pyperplan", "--dialect", "strips",
               "--validate", "--out", tmp_path)
    assert r.returncode == 0, r.stderr
    assert r.stdout == "(push cover loc_a)\n; cost = 1\n" and "wrote" in r.stderr
    r = cpsdsl("compile", "scenarios/heavy_cover.cps", "--plan", "--planner", "up:pyperplan")
    assert r.returncode == 2 and "--dialect strips" in r.stderr and r.stderr.count("\n") == 1


# ---- the command line -----------------------------------------------------------------------------


def test_compile_plan_prints_the_plan_in_the_standard_form():
    r = cpsdsl("compile", "scenarios/burner.cps", "--original", "--plan")
    assert r.returncode == 0, r.stderr
    steps, cost = parse_plan(r.stdout)
    assert [str(s) for s in steps] == SEVEN and cost == 7 and r.stdout.endswith("; cost = 7\n")
    r = cpsdsl("compile", "scenarios/burner.cps", "--validate")
    assert r.returncode == 2 and "add --plan" in r.stderr


def test_lama_solves_heavy_cover_and_every_episode_leaves_its_plan(tmp_path):
    r = cpsdsl("run", "scenarios/heavy_cover.cps", "--backend", "symbolic", "--rules", RULES, "--planner",
               "fd:lama", "--validate", "--json", "--out", tmp_path)
    assert r.returncode == 0, r.stderr
    assert "fd:lama is not known to return cost-optimal plans" in r.stderr
    assert "its lessons, written as preconditions, are followed with --knowledge" in r.stderr
    summary = json.loads(r.stdout)
    assert summary["solved"] and summary["planner"] == "fd:lama"
    episodes = records(tmp_path, "episode")
    assert len(episodes) == summary["episodes"] == len(list((tmp_path / "plans").iterdir()))
    for e in episodes:
        steps, cost = parse_plan((tmp_path / plan_file(e["episode"])).read_text())
        assert [str(s) for s in steps] == e["plan"] and cost >= len(steps)


def test_lama_first_ignores_costs_but_tries_a_new_action_where_it_was_found(tmp_path):
    """lama-first searches as if every action cost 1.  It once put the forced
    push_orientation_120 on the cup (two steps: the cover pushed as before, then the cup) and
    heavy_cover stayed unsolved; a forced action now requires the arguments it was found on
    (`cps_here`), so every forced episode pushes the cover with it, whatever the planner."""
    summary = symbolic_run("heavy_cover", tmp_path, planner="fd:lama-first")
    assert summary["planner"] == "fd:lama-first" and summary["solved"]
    forced = [e for e in records(tmp_path, "episode") if e["forced"]]
    assert forced and all(e["plan"][0] == f"{e['forced']}(cover, loc_a)" for e in forced)
    for e in records(tmp_path, "episode"):
        assert [str(s) for s in parse_plan((tmp_path / plan_file(e["episode"])).read_text())[0]] == e["plan"]


@pytest.mark.parametrize("args, words", [
    (["--planner", "fd:no-such-alias"], "Fast Downward has no alias"),
    (["--planner", "fd:astar(lmcut("], "does not run"),
    (["--planner", "up:pyperplan"], "does not read action costs"),
    (["--planner", "lama-first"], "unknown planner `lama-first`"),
])
def test_run_refuses_a_planner_it_cannot_use_with_one_line(args, words, tmp_path):
    r = cpsdsl("run", "scenarios/heavy_cover.cps", "--backend", "symbolic", "--out", tmp_path / "run", *args)
    assert r.returncode == 2 and words in r.stderr and r.stderr.count("\n") == 1, r.stderr
    assert not (tmp_path / "run").exists()


def test_a_missing_unified_planning_names_the_extra(tmp_path):
    env = without(tmp_path, "unified_planning", "up_pyperplan")
    for args in (["run", "scenarios/heavy_cover.cps", "--backend", "symbolic", "--out", tmp_path / "r"],
                 ["compile", "scenarios/heavy_cover.cps", "--plan"], ["bench", "scenarios/heavy_cover.cps",
                                                                    "--out", tmp_path / "b"]):
        r = cpsdsl(*args, "--planner", "up:fast-downward-opt", env=env, python=(sys.executable, "-S"))
        assert r.returncode == 2, r.stderr
        assert r.stderr == ("cpsdsl: error: up:fast-downward-opt needs Unified Planning, which is not installed: "
                            "pip install 'cpsdsl[planners]'\n")
    r = cpsdsl("compile", "scenarios/heavy_cover.cps", "--plan", env=env, python=(sys.executable, "-S"))
    assert r.returncode == 0 and r.stdout == "(push cover loc_a)\n; cost = 1\n"  # Fast Downward needs no UP
    r = cpsdsl("compile", "scenarios/heavy_cover.cps", "--plan", "--validate", env=env, python=(sys.executable, "-S"))
    assert r.returncode == 2 and r.stderr == ("cpsdsl: error: --validate: checking plans needs Unified Planning's "
                                              "validator, which is not installed: pip install 'cpsdsl[planners]'\n")


def test_a_missing_or_broken_fast_downward_names_the_package(tmp_path):
    r = cpsdsl("compile", "scenarios/heavy_cover.cps", "--plan", env=without(tmp_path / "a", "up_fast_downward"),
               python=(sys.executable, "-S"))
    assert r.returncode == 2 and "Fast Downward is not installed: pip install up-fast-downward" in r.stderr
    broken = without(tmp_path / "b", "up_fast_downward", keep_metadata=True)
    r = cpsdsl("compile", "scenarios/heavy_cover.cps", "--plan", env=broken, python=(sys.executable, "-S"))
    assert r.returncode == 2 and "--force-reinstall up-fast-downward" in r.stderr, r.stderr


def test_bench_records_the_planner_and_resumes_only_with_it(tmp_path, capsys):
    args = ["bench", str(ROOT / "scenarios" / "heavy_cover.cps"), "--trials", "1", "--workers", "1", "--out",
            str(tmp_path), "--world-backend", "symbolic", "--rules", str(RULES)]
    assert main(args + ["--planner", "fd:seq-opt-lmcut"]) == 0
    settings = json.loads((tmp_path / "bench.json").read_text())
    assert settings["options"] == {"planner": "fd:seq-opt-lmcut"}
    summary = json.loads((tmp_path / "runs" / "heavy_cover-paper-d3-t0" / "summary.json").read_text())
    assert summary["planner"] == "fd:seq-opt-lmcut" and summary["solved"]
    capsys.readouterr()
    assert main(args + ["--resume"]) == 2  # the default planner is another experiment
    assert "was run with" in capsys.readouterr().err


# ---- plan validation (Unified Planning's validator) ------------------------------------------------


def test_the_validator_accepts_the_planners_plans_and_rejects_wrong_ones():
    from cpsdsl.pddl.render import render_domain, render_problem

    d, p = render_domain(golden("heavy_cover", "domain.pddl")), render_problem(golden("heavy_cover", "problem.pddl"))
    validate_plan(d, p, Plan((Step("push", ("cover", "loc_a")),), 1.0, 0.0))
    with pytest.raises(PlannerError) as e:  # a precondition does not hold: the step and the condition named
        validate_plan(d, p, Plan((Step("shake", ("cup",)),), 1.0, 0.0))
    assert e.value.kind == "invalid" and "(not covered(cup))] of 1-th action instance shake(cup)" in str(e.value)
    with pytest.raises(PlannerError) as e:  # the goal does not hold
        validate_plan(d, p, Plan((), 0.0, 0.0))
    assert e.value.kind == "invalid" and "Goals [(not at(cover, loc_a))] are not satisfied" in str(e.value)
    with pytest.raises(PlannerError) as e:  # the planner misstates the cost (no metric: the plan's length)
        validate_plan(d, p, Plan((Step("push", ("cover", "loc_a")),), 3.0, 0.0))
    assert e.value.kind == "invalid" and "cost as 1," in str(e.value)
    with pytest.raises(PlannerError) as e:  # a step UP's plan reader cannot resolve
        validate_plan(d, p, Plan((Step("fly", ("cover",)),), 1.0, 0.0))
    assert e.value.kind == "invalid" and "fly is not defined" in str(e.value)


def test_the_validator_computes_a_learned_domains_cost(learned):
    """With :action-costs the validator's cost is the metric's (a variant 1, every other action 10),
    and a plan priced at its length is refused."""
    d, p = (learned / "domain.learned.pddl").read_text(), (learned / "problem.learned.pddl").read_text()
    found = resolve(DEFAULT_PLANNER).solve(read_text(d), read_text(p))
    validate_plan(d, p, found)
    assert found.cost != len(found.steps)
    with pytest.raises(PlannerError, match=f"cost as {found.cost:g}, the planner said {len(found.steps)}"):
        validate_plan(d, p, Plan(found.steps, float(len(found.steps)), 0.0))


def test_plan_text_is_what_parse_plan_reads():
    p = Plan((Step("push", ("cover", "loc_a")), Step("shake_rate_1_r_btn", ())), 11.0, 0.0)
    assert p.text() == "(push cover loc_a)\n(shake_rate_1_r_btn)\n; cost = 11\n"
    assert parse_plan(p.text()) == (p.steps, 11.0)
    assert planner.Plan((), 0.5, 0.0).text() == "; cost = 0.5\n"


# ---- the default keeps every byte -----------------------------------------------------------------


def _types_sorted(text: str) -> str:
    """The text with its `(:types` block in alphabetical order, as cpsdsl printed it before issue 14."""
    head, _, rest = text.partition("  (:types\n")
    block, _, tail = rest.partition("  )\n")
    return head + "  (:types\n" + "".join(sorted(block.splitlines(keepends=True))) + "  )\n" + tail


def test_the_default_planner_keeps_the_learned_pddl_of_before(learned):
    """tests/golden/learned/ holds the burner's learned files from the commit before planner choice
    (symbolic, seed 0): the same bytes now, but for the parents-first type order."""
    before = (GOLDEN / "learned" / "burner-symbolic-seed0.before-type-order.pddl").read_text()
    now = (learned / "domain.learned.pddl").read_text()
    assert now != before and _types_sorted(now) == before
    assert "    item - object\n    button - item\n" in now
    assert (learned / "problem.learned.pddl").read_text() == \
        (GOLDEN / "learned" / "burner-symbolic-seed0.problem.pddl").read_text()
    assert json.loads((learned / "summary.json").read_text())["planner"] == DEFAULT_PLANNER


UNSOLVABLE = ("(define (domain nothing) (:requirements :strips) (:predicates (done) (never))\n"
              "  (:action finish :parameters () :precondition (never) :effect (done)))\n",
              "(define (problem no) (:domain nothing) (:objects) (:init) (:goal (done)))\n")


def _answer(domain, problem, search):
    try:
        return planner.plan(domain, problem, search)
    except PlannerError as e:
        return e.kind, str(e)


def test_a_search_string_runs_fast_downwards_components_without_its_driver_and_plans_as_the_driver(monkeypatch):
    """Issue 25: the translator and the search run directly (the driver is one more Python start a
    plan), and every answer -- plans, an unsolvable task, a bad search string -- is the driver's."""
    from cpsdsl.pddl.compile import compile_model

    tasks = [compile_model(load(ROOT / "scenarios" / f"{name}.cps"), None) for name in ("heavy_cover", "burner")]
    asks = [(d, p, planner.DEFAULT_SEARCH) for d, p in tasks]
    asks += [(*UNSOLVABLE, planner.DEFAULT_SEARCH), (*tasks[0], "astar(nosuchheuristic())")]
    commands = []
    real_run = planner._run

    def run(cmd, *args, **kwargs):
        commands.append(cmd)
        return real_run(cmd, *args, **kwargs)

    monkeypatch.setattr(planner, "_run", run)
    direct = [_answer(*ask) for ask in asks]
    assert not any("fast-downward.py" in " ".join(c) for c in commands), commands
    monkeypatch.setattr(planner, "_components", lambda script: None)
    driven = [_answer(*ask) for ask in asks]
    assert all("fast-downward.py" in " ".join(c) for c in commands[-len(asks):])
    assert [d if isinstance(d, tuple) else (d.steps, d.cost) for d in direct] == \
           [d if isinstance(d, tuple) else (d.steps, d.cost) for d in driven]
    assert direct[2][0] == "unsolvable" and "nosuchheuristic" in direct[3][1] and len(direct[1].steps) > 3
