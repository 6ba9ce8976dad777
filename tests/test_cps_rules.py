"""The loop's general rules on worlds the paper never tried (issue 9), in real physics.

Each scenario here exercises one rule: two novelties in one world, the second
hidden behind the first (one incubation per failure, lessons on the right
action); distractor lids and containers; an unsolvable control.  Every run
directory they leave is held to the same standard: the strict `pddl` package
reads the learned domain and problem, cpsdsl's own validator finds nothing,
Fast Downward plans them cost-optimally, and `--knowledge` replays the
solution with NOE 0.
"""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from cpsdsl.cps.agent import Options
from cpsdsl.cps.run import run_scenario
from cpsdsl.lang import load
from cpsdsl.pddl.planner import plan
from cpsdsl.pddl.read import read_file
from cpsdsl.pddl.validate import check_domain, check_problem
from conftest import records, strict_domain, strict_problem

pytestmark = pytest.mark.physics

RUN_FILES = ("domain.pddl", "problem.pddl", "domain.learned.pddl", "problem.learned.pddl", "controllers.yaml",
             "trace.jsonl", "summary.json")


def assert_valid_run_directory(out: Path) -> list[str]:
    """Every file there, both learned PDDL files strictly valid; the learned plan."""
    for name in RUN_FILES:
        assert (out / name).is_file(), name
    domain, problem = out / "domain.learned.pddl", out / "problem.learned.pddl"
    strict_domain(domain)
    strict_problem(problem)
    d = read_file(domain)
    check_domain(d)
    check_problem(read_file(problem), d)
    header = domain.read_text()  # how to plan it: with costs (the paper's form), or with any planner (lessons)
    assert "relies on :action-costs" in header or "any planner can plan it, costs only break ties" in header
    return [s.name for s in plan(domain.read_text(), problem.read_text(), search="astar(lmcut())").steps]


def assert_knowledge_replays(path: str, novelty: str, out: Path, tmp: Path, summary: dict) -> None:
    again = run_scenario(load(path), novelty, Options(seed=summary["seed"] + 1), tmp, knowledge=out)
    assert again["solved"] and again["noe"] == 0 and again["variant_executions"] == 0
    assert set(again["success_actions"]) <= set(summary["success_actions"]) | set(summary["learned_actions"])


# ---- two novelties, the second exposed by the fix of the first ------------------------------------

TWO = "scenarios/two_novelties.cps"


@pytest.fixture(scope="module")
def two_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("two")
    return run_scenario(load(TWO), "lighter_and_button", Options(seed=0, max_episodes=80), out), out


def test_two_novelties_are_solved_one_incubation_after_the_other(two_run):
    summary, out = two_run
    assert summary["solved"], summary["end"]
    recs = records(out)
    incubations = [r for r in recs if r["type"] == "incubation" and not r["resumed"]]
    served = [r["action"] for r in incubations]
    assert served[:2] == ["cover_obj", "cook"], served  # the fix of the first exposed the second
    first, second = incubations[0]["incubation"], incubations[1]["incubation"]
    learned = {r["action"]: r for r in recs if r["type"] == "learned"}
    success = set(summary["success_actions"])
    assert any(learned[a]["incubation"] == first and a.startswith("push_") for a in success)  # keeps the cover
    assert any(learned[a]["incubation"] == second and learned[a]["mode"] == "defocused" for a in success)
    # every record of babbling says which failure it served
    assert all("incubation" in r for r in recs if r["type"] in ("aep_list", "aep", "variant", "learned"))
    # the second incubation's plan pushes with a learned variant, whose base action is babbled on the buttons
    (defocused,) = [r for r in recs if r["type"] == "aep_list" and r["incubation"] == second and r["mode"] == "defocused"]
    plan = [r for r in recs if r["type"] == "episode" and r["episode"] <= defocused["episode"]][-1]["plan"]
    assert not any(s.startswith("push(") for s in plan) and any(s.startswith("push_") for s in plan)
    assert any(a.startswith("push(") and "btn" in a for a in defocused["aeps"])
    # lifted discoveries are typed by the entity they were observed on, never the parent's `item`
    assert all(not p.endswith(": item") for r in learned.values() if r["mode"] == "defocused" for p in r["params"])


def test_the_lesson_goes_to_cook_not_to_the_last_action_that_failed_before(two_run, tmp_path):
    summary, out = two_run
    revised = [r for r in records(out) if r["type"] == "revised"]
    assert revised and {r["action"] for r in revised} == {"cook"}
    assert any(r["precondition"] == "powered(h)" for r in revised)
    domain = (out / "domain.learned.pddl").read_text()
    cover_obj = domain.split("(:action cover_obj\n")[1].split("(:action")[0]
    assert "powered" not in cover_obj
    steps = assert_valid_run_directory(out)
    assert steps[-1] == "cook"
    assert_knowledge_replays(TWO, "lighter_and_button", out, tmp_path, summary)


# ---- distractors: a second lid lying about, a second container with its own lid --------------------

LIDS = "scenarios/two_lids.cps"


@pytest.mark.slow
def test_distractor_lids_are_never_acted_on_and_the_light_cover_is_solved(tmp_path):
    out = tmp_path / "run"
    summary = run_scenario(load(LIDS), "lighter", Options(seed=0), out)
    assert summary["solved"], summary["end"]
    for r in records(out):
        if r["type"] == "episode":
            assert not any(lid in step for step in r["plan"] for lid in ("cap", "mug_lid", "mug")), r["plan"]
    steps = assert_valid_run_directory(out)
    assert "cover_obj" in steps
    assert_knowledge_replays(LIDS, "lighter", out, tmp_path / "again", summary)


# ---- an unsolvable control ---------------------------------------------------------------------------


@pytest.mark.slow
def test_an_unsolvable_world_ends_within_budget_with_exit_1_and_a_consistent_run_directory(tmp_path):
    out = tmp_path / "dead"
    proc = subprocess.run([sys.executable, "-m", "cpsdsl", "run", "scenarios/dead_burner.cps", "--max-episodes", "4",
                           "--json", "--out", str(out)], capture_output=True, text=True, timeout=900)
    assert proc.returncode == 1, proc.stderr
    summary = json.loads(proc.stdout)
    assert not summary["solved"] and summary["episodes"] <= 4 and "budget" in summary["end"]
    assert summary["failures"] == ["cook"] * summary["noe"]
    assert_valid_run_directory(out)
    assert json.loads((out / "summary.json").read_text())["solved"] is False


# ---- every learned domain valid, over many seeds ---------------------------------------------------------


@pytest.mark.parametrize("seed", [4, 5, 6, 7])
def test_every_learned_heavy_cover_domain_is_valid_and_replays(seed, tmp_path):
    out = tmp_path / "run"
    summary = run_scenario(load("scenarios/heavy_cover.cps"), "heavier", Options(seed=seed), out)
    assert summary["solved"], summary["end"]
    steps = assert_valid_run_directory(out)
    assert steps == summary["success_actions"]  # the discovery, preferred by cost alone
    assert_knowledge_replays("scenarios/heavy_cover.cps", "heavier", out, tmp_path / "again", summary)


@pytest.mark.slow
def test_emit_all_keeps_every_accepted_variant_and_the_default_only_what_adds_something(tmp_path):
    runs = {}
    for emit in ("informative", "all"):
        out = tmp_path / emit
        proc = subprocess.run([sys.executable, "-m", "cpsdsl", "run", "scenarios/heavy_cover.cps", "--seed", "0",
                               "--emit", emit, "--json", "--out", str(out)], capture_output=True, text=True,
                              timeout=900)
        assert proc.returncode == 0, proc.stderr
        runs[emit] = (json.loads(proc.stdout), read_file(out / "domain.learned.pddl"))
        assert_valid_run_directory(out)
    (summary, informative), (_, everything) = runs["informative"], runs["all"]
    learned = set(summary["learned_actions"])
    assert {a.name for a in everything.actions} >= learned
    kept = {a.name for a in informative.actions} & learned
    assert set(summary["success_actions"]) <= kept and len(kept) == summary["learned_emitted"]
    if len(learned) > len(kept):
        assert "only in controllers.yaml" in (tmp_path / "informative" / "domain.learned.pddl").read_text()


@pytest.mark.slow
def test_burner_seed_1_writes_valid_lifted_lessons(tmp_path):
    """The seed of issue 9: a press discovered on l_btn was lifted over `item`, planned
    on r_btn, and cook learned `(pressed o)`, a constant that does not exist."""
    out = tmp_path / "run"
    summary = run_scenario(load("scenarios/burner.cps"), "needs_button", Options(seed=1), out)
    assert summary["solved"], summary["end"]
    recs = records(out)
    for r in recs:
        if r["type"] == "learned" and r["mode"] == "defocused":
            assert all(not p.endswith(": item") for p in r["params"]), r  # typed by the entity observed
    revised = [r for r in recs if r["type"] == "revised"]
    assert revised and {r["action"] for r in revised} == {"cook"}
    steps = assert_valid_run_directory(out)
    assert steps[-1] == "cook"
    assert_knowledge_replays("scenarios/burner.cps", "needs_button", out, tmp_path / "again", summary)


def test_the_learned_domain_carries_only_what_adds_something_and_controllers_keep_all(two_run):
    summary, out = two_run
    import yaml

    learned = set(summary["learned_actions"])
    emitted = {a.name for a in read_file(out / "domain.learned.pddl").actions} & learned
    assert set(summary["success_actions"]) <= emitted < learned  # something was left out, the discoveries kept
    assert len(emitted) == summary["learned_emitted"]
    left_out = len(learned) - len(emitted)
    assert f"{left_out} variants whose effects equal their parent's are only in controllers.yaml" in \
        (out / "domain.learned.pddl").read_text()
    assert learned <= set(yaml.safe_load((out / "controllers.yaml").read_text())["controllers"])
