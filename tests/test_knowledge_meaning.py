"""Learned knowledge that means something to any planner (issue 22, cps/lessons.py).

A resolved failure teaches the failing action where it fails and the discovery where
it works: through an existing predicate, a predicate invented from what the camera
sees (learned.cpsd), or a fact about one object.  The learned domain then plans right
without costs: lama-first at NOE 0 from the knowledge, pyperplan on the strips dialect.
All symbolic; a module's runs are shared."""

from __future__ import annotations

import shutil
import subprocess
import sys

import pytest

import cpsdsl
from cpsdsl.cps.agent import Options
from cpsdsl.cps.run import run_scenario
from cpsdsl.diagnostics import InputError
from cpsdsl.lang import load
from cpsdsl.pddl.dialect import strips_domain, strips_problem
from cpsdsl.pddl.planner import resolve
from cpsdsl.pddl.read import read_file
from cpsdsl.symbolic.rules import load_rules
from conftest import ROOT, records

pytestmark = pytest.mark.integration

KITCHEN = load_rules(ROOT / "scenarios" / "kitchen.rules.yaml")
OUTPUTS = ("domain.learned.pddl", "problem.learned.pddl", "learned.cpsd", "lessons.json", "controllers.yaml")


def go(name, out, novelty="heavier", knowledge=None, form="context", planner="fd:astar(lmcut())", rules=KITCHEN):
    model = load(ROOT / "scenarios" / f"{name}.cps")
    return run_scenario(model, novelty, Options(seed=0, knowledge_form=form, planner=planner), out,
                        backend="symbolic", world_options={"rules": rules}, knowledge=knowledge)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("lessons")
    for name in ("mixed_covers", "look_alike_covers", "heavy_cover"):
        assert go(name, root / name)["solved"]
    assert go("heavy_cover", root / "heavy_costs", form="costs")["solved"]
    return root


def pddl(run, name="domain.learned.pddl") -> str:
    return (run / name).read_text()


def first_plan(run) -> list[str]:
    return records(run, "episode")[0]["plan"]


def test_an_invented_predicate_where_the_camera_tells_the_covers_apart(runs):
    run = runs / "mixed_covers"
    module = pddl(run, "learned.cpsd")
    assert "predicate learned_wide(o: item) := size_x(o) >= 0.11" in module.splitlines()
    assert "learned_resists" not in pddl(run)  # a feature separates: no fact about an object
    assert "(not (learned_wide ?o))" in pddl(run) and "(learned_wide wide_cover)" in pddl(run, "problem.learned.pddl")
    assert "(learned_wide cover)" not in pddl(run, "problem.learned.pddl")
    learned = cpsdsl.load(run / "learned.cpsd")  # the scenario language's own checker reads it back
    assert "learned_wide" in {p.name for p in learned.predicates}


def test_an_object_fact_where_nothing_perceivable_separates_the_twins(runs):
    run = runs / "look_alike_covers"
    assert "(learned_resists_push heavy_twin)" in pddl(run, "problem.learned.pddl")
    assert "(learned_resists_push cover)" not in pddl(run, "problem.learned.pddl")
    assert "predicate " not in pddl(run, "learned.cpsd")  # nothing invented, the fact stated as one
    assert "object-level" in pddl(run, "learned.cpsd")


def test_an_existing_predicate_comes_before_an_invented_one(tmp_path):
    rules = load_rules(ROOT / "scenarios" / "tall_block.rules.yaml")
    assert go("tall_block", tmp_path / "t", novelty="sand", rules=rules)["solved"]
    text = pddl(tmp_path / "t")
    assert "(not (tall ?o))" in text and "learned_" not in text.split("(:action")[0]
    assert not (tmp_path / "t" / "learned.cpsd").exists()


def test_lama_first_plans_the_discovery_from_the_knowledge_at_noe_0(runs, tmp_path):
    before = go("heavy_cover", None, knowledge=runs / "heavy_costs", planner="fd:lama-first")  # the paper's costs
    after = go("heavy_cover", tmp_path / "after", knowledge=runs / "heavy_cover", planner="fd:lama-first")
    assert before["noe"] > 0 and before["failures"][0] == "push"
    assert after["solved"] and after["noe"] == 0 and not first_plan(tmp_path / "after")[0].startswith("push(")


def test_the_knowledge_generalises_to_a_lid_never_seen_and_keeps_the_parent_where_it_works(runs, tmp_path):
    for world in ("heavier", None):  # the new heavy lid, and the world where both are light again
        summary = go("new_wide_cover", tmp_path / str(world), novelty=world, knowledge=runs / "mixed_covers",
                     planner="fd:lama-first")
        assert summary["solved"] and summary["noe"] == 0
        plan = first_plan(tmp_path / str(world))
        assert "push(cap, loc_b)" in plan and "push(tray_lid, loc_a)" not in plan
    mixed = go("mixed_covers", tmp_path / "original", novelty=None, knowledge=runs / "mixed_covers",
               planner="fd:lama-first")
    assert mixed["noe"] == 0 and "push(cover, loc_b)" in first_plan(tmp_path / "original")


@pytest.mark.parametrize("engine, wheel", [("up:pyperplan", "up_pyperplan"), ("up:pyperplan-opt", "up_pyperplan"),
                                           ("up:fast-downward", "up_fast_downward"),
                                           ("up:fast-downward-opt", "up_fast_downward")])
@pytest.mark.parametrize("name, heavy", [("mixed_covers", "wide_cover"), ("look_alike_covers", "heavy_twin")])
def test_unified_plannings_engines_plan_the_strips_dialect_of_the_learned_domain_right(runs, engine, wheel, name,
                                                                                      heavy):
    """No costs in the strips dialect: each installed one-shot engine of UP plans the discovery for
    the cover the parent fails on, and the parent for the other (bench/knowledge_meaning.py --engines)."""
    pytest.importorskip(wheel)
    run = runs / name
    d, p = read_file(run / "domain.learned.pddl"), read_file(run / "problem.learned.pddl")
    plan = resolve(engine).solve(strips_domain(d), strips_problem(p, d))
    steps = {(s.name, s.args[0]) for s in plan.steps}
    assert len(steps) == 2 and ("push", "cover") in steps and {n for n, o in steps if o == heavy} - {"push"}, steps


def test_the_costs_form_is_the_papers_domain(runs):
    costs = pddl(runs / "heavy_costs")
    assert "learned_" not in costs and "relies on :action-costs" in costs
    assert not (runs / "heavy_costs" / "learned.cpsd").exists()
    assert pddl(runs / "heavy_costs", "controllers.yaml") == pddl(runs / "heavy_cover", "controllers.yaml")
    assert records(runs / "heavy_costs") == records(runs / "heavy_cover")  # the search is the same


def test_same_seed_same_bytes(runs, tmp_path):
    go("mixed_covers", tmp_path / "again")
    for f in OUTPUTS:
        assert (tmp_path / "again" / f).read_bytes() == (runs / "mixed_covers" / f).read_bytes(), f


def test_a_broken_learned_module_is_refused_with_the_file_named(runs, tmp_path):
    import shutil

    d = tmp_path / "k"
    shutil.copytree(runs / "mixed_covers", d)
    (d / "learned.cpsd").write_text("domain learned\nuse kitchen\npredicate learned_wide(o: item) := size_q(o) > 1\n")
    proc = subprocess.run([sys.executable, "-m", "cpsdsl", "run", "scenarios/mixed_covers.cps", "--backend", "symbolic",
                           "--rules", "scenarios/kitchen.rules.yaml", "--knowledge", str(d), "--out",
                           str(tmp_path / "out")], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert proc.returncode == 2 and str(d / "learned.cpsd") in proc.stderr and "Traceback" not in proc.stderr


def test_diff_names_the_learned_predicates_and_preconditions(runs):
    report = cpsdsl.diff(runs / "mixed_covers")  # domain.pddl against domain.learned.pddl
    lessons = {(e.kind, e.text) for e in report.categories["lessons"]}
    discovery = next(v.name for v in report.variants)
    assert lessons == {("added", "predicate (learned_wide ?o - item)"), ("added", "push requires (not (learned_wide ?o))"),
                       ("added", f"{discovery} requires (learned_wide ?o)")}
    assert not cpsdsl.diff(runs / "heavy_costs").categories["lessons"]


def test_diff_prints_what_a_learned_predicate_means_beside_the_pddl(runs, tmp_path, capsys):
    """Its grounding in the scenario language (learned.cpsd), its objects by name (lessons.json),
    and a meaning revised under the same name as a change (the PDDL alone shows none)."""
    from cpsdsl.cli import main

    report = cpsdsl.diff(runs / "mixed_covers")
    wide = next(e for e in report.categories["lessons"] if e.text == "predicate (learned_wide ?o - item)")
    assert [(d.part, d.kind, d.text) for d in wide.details] == [("means", "added", "size_x(o) >= 0.11")]
    run = cpsdsl.read_run(runs / "mixed_covers")  # the API's parsed files say it too
    assert wide in cpsdsl.diff(run.domain, run.learned_domain).categories["lessons"]
    twin = next(e for e in cpsdsl.diff(runs / "look_alike_covers").categories["lessons"] if e.text.startswith("predicate"))
    assert twin.details[0].text == "by name: heavy_twin"
    revised = tmp_path / "revised"
    shutil.copytree(runs / "mixed_covers", revised)
    module = revised / "learned.cpsd"
    module.write_text(module.read_text().replace("size_x(o) >= 0.11", "size_x(o) >= 0.12"))
    assert main(["diff", str(runs / "mixed_covers"), str(revised)]) == 1
    out = capsys.readouterr().out
    assert "~ predicate (learned_wide ?o - item)" in out and "size_x(o) >= 0.11  ->  size_x(o) >= 0.12" in out
    module.write_text("domain learned\nuse kitchen\npredicate learned_wide(o: item) := size_q(o) > 1\n")
    assert main(["diff", str(revised)]) == 1
    out = capsys.readouterr().out
    assert f"{module} does not read" in out and "push requires (not (learned_wide ?o))" in out


def test_bad_campaign_and_knowledge_form_arguments_are_refused_before_anything_runs(tmp_path, capsys):
    from cpsdsl.cli import main

    assert main(["campaign", "scenarios/mixed_covers.cps@colder", "--out", str(tmp_path / "c")]) == 2
    assert "`mixed_covers` has no novelty `colder`" in capsys.readouterr().err
    assert main(["campaign", "scenarios/mixed_covers.cps", "scenarios/workshop_stiff_door.cps", "--out",
                 str(tmp_path / "c")]) == 2
    assert "share one domain" in capsys.readouterr().err
    assert not (tmp_path / "c").exists()
    with pytest.raises(InputError, match="unknown knowledge_form `facts`"):
        cpsdsl.run(load(ROOT / "scenarios" / "heavy_cover.cps"), options=Options(knowledge_form="facts"))
