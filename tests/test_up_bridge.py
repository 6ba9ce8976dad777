"""cpsdsl.up (issue 27): a scenario and a run's learned domain as Unified Planning Problems,
solved by a UP engine, and plans across in both directions, checked by UP's validator."""

from __future__ import annotations

import pytest

import cpsdsl
from cpsdsl.cli import main
from cpsdsl.pddl.planner import Step
from conftest import ROOT

pytestmark = pytest.mark.integration

up = pytest.importorskip("unified_planning")
bridge = pytest.importorskip("cpsdsl.up")
HEAVY = ROOT / "scenarios" / "heavy_cover.cps"
RULES = ROOT / "scenarios" / "kitchen.rules.yaml"


def test_a_scenario_is_a_up_problem_a_up_engine_solves():
    task = bridge.problem(cpsdsl.load(HEAVY), "heavier")
    assert {a.name for a in task.actions} >= {"push", "uncover_obj"} and len(task.goals) == 1
    with up.shortcuts.OneshotPlanner(name="fast-downward") as planner:
        result = planner.solve(task)
    plan = bridge.to_plan(result.plan, task)
    assert plan.steps == (Step("push", ("cover", "loc_a")),) and plan.cost == 1.0
    assert bridge.validate(plan, task)
    assert not bridge.validate((Step("uncover_obj", ("cup", "cover", "loc_a")),), task)  # its precondition fails


def test_a_runs_learned_domain_is_a_up_problem_with_its_costs(tmp_path):
    out = tmp_path / "run"
    assert main(["run", str(HEAVY), "--backend", "symbolic", "--rules", str(RULES), "--out", str(out)]) == 0
    task = bridge.learned(out)
    names = {a.name for a in task.actions}
    assert "push_orientation_120" in names and task.quality_metrics  # MinimizeActionCosts from total-cost
    with up.shortcuts.OneshotPlanner(name="fast-downward-opt") as planner:
        result = planner.solve(task)
    plan = bridge.to_plan(result.plan, task)
    assert plan.steps == (Step("push_orientation_120", ("cover", "loc_a")),) and plan.cost == 1.0
    back = bridge.from_plan(plan, task)
    assert bridge.to_plan(back, task).steps == plan.steps  # there and back
    assert str(back.actions[0]) == "push_orientation_120(cover, loc_a)"
    with pytest.raises(KeyError, match="no_such"):
        bridge.from_plan((Step("no_such", ()),), task)
