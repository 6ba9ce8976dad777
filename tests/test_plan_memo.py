"""Plans memoised by (planner, domain, problem) within a process (issue 25): Fast Downward is
asked once per distinct question, an unsolvable answer is remembered too, a timeout is not, and
a run's trace and learned domain are the same with the memo and without it."""

from __future__ import annotations

import json
from dataclasses import replace

import pytest

from cpsdsl.cli import main
from cpsdsl.lang import load
from cpsdsl.pddl import planner as planner_mod
from cpsdsl.pddl.compile import domain_ir, initial_facts, problem_ir
from cpsdsl.pddl.planner import PlannerError, resolve
from conftest import ROOT

pytestmark = pytest.mark.integration

HEAVY = ROOT / "scenarios" / "heavy_cover.cps"


def compile_ir(model, novelty):
    d = domain_ir(model)
    return d, problem_ir(model.world(novelty), initial_facts(model, novelty), constants=d.constants)
RULES = ROOT / "scenarios" / "kitchen.rules.yaml"


@pytest.fixture
def calls(monkeypatch):
    """The real Fast Downward, counted; the memo empty."""
    monkeypatch.setattr(planner_mod, "_MEMO", type(planner_mod._MEMO)())
    asked = []
    real = planner_mod.plan

    def counted(domain, problem, config, timeout_s):
        asked.append((domain, problem))
        return real(domain, problem, config, timeout_s)

    monkeypatch.setattr(planner_mod, "plan", counted)
    return asked


def test_the_same_question_is_planned_once(calls):
    fd = resolve("fd:astar(lmcut())", costs=False)
    domain, problem = compile_ir(load(HEAVY), None)
    calls.clear()  # resolve's probe
    first = fd.solve(domain, problem)
    again = fd.solve(domain, problem)
    assert len(calls) == 1 and again.steps == first.steps and again.cost == first.cost and again.wall_s == 0.0
    other = replace(problem, goal=problem.goal)  # the same text: still one question
    fd.solve(domain, other)
    assert len(calls) == 1


def test_an_unsolvable_answer_is_remembered_and_a_timeout_is_not(monkeypatch):
    monkeypatch.setattr(planner_mod, "_MEMO", type(planner_mod._MEMO)())
    domain, problem = compile_ir(load(HEAVY), None)
    answers = iter([PlannerError("timeout", "slow"), PlannerError("unsolvable", "no plan")])
    asked = []

    def run(d, p, config, timeout_s):  # the memo's rule under test: what it keeps of each kind of answer
        asked.append(1)
        raise next(answers)

    fd = replace(resolve("fd:astar(lmcut())"), run=run)
    for kind in ("timeout", "unsolvable", "unsolvable"):
        with pytest.raises(PlannerError) as e:
            fd.solve(domain, problem)
        assert e.value.kind == kind
    assert len(asked) == 2  # the timeout was asked again; the unsolvable answer came from the memo


def test_a_run_asks_fewer_questions_and_writes_the_same_files(tmp_path, calls, monkeypatch):
    args = ["run", str(HEAVY), "--backend", "symbolic", "--rules", str(RULES), "--strategy", "paper"]
    assert main([*args, "--out", str(tmp_path / "memo")]) == 0
    asked = len(calls)
    episodes = json.loads((tmp_path / "memo" / "summary.json").read_text())["episodes"]
    monkeypatch.setattr(planner_mod, "MEMO_SIZE", 0)  # no memo: every question asked
    monkeypatch.setattr(planner_mod, "_MEMO", type(planner_mod._MEMO)())
    calls.clear()
    assert main([*args, "--out", str(tmp_path / "plain")]) == 0
    assert episodes >= 3 and asked < len(calls)
    for name in ("trace.jsonl", "domain.learned.pddl", "problem.learned.pddl", "controllers.yaml"):
        assert (tmp_path / "memo" / name).read_bytes() == (tmp_path / "plain" / name).read_bytes(), name
