"""The CPS loop end to end: real PyBullet physics, real Fast Downward, real files."""

import json
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from cpsdsl.cps.agent import Options
from cpsdsl.cps.run import run_scenario
from cpsdsl.lang import load
from cpsdsl.pddl.planner import plan
from conftest import interruptible

pytestmark = pytest.mark.physics

HEAVY = "scenarios/heavy_cover.cps"


@pytest.fixture(scope="module")
def heavy_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("heavy")
    model = load(HEAVY)
    return run_scenario(model, "heavier", Options(seed=0), out), out


def test_heavy_cover_is_solved_by_focused_incubation(heavy_run):
    summary, out = heavy_run
    assert summary["solved"] and summary["noe"] >= 1
    assert summary["failures"] == ["push"] * summary["noe"]
    assert summary["success_actions"] and all(a.startswith("push_") for a in summary["success_actions"])
    assert summary["tac_sim_s"] == pytest.approx(summary["exec_sim_s"] + summary["explore_sim_s"])
    assert summary["sim_s_total"] >= summary["tac_sim_s"] + summary["final_exec_sim_s"] - 1e-6
    records = [json.loads(line) for line in (out / "trace.jsonl").read_text().splitlines()]
    kinds = {r["type"] for r in records}
    assert {"episode", "action", "aep_list", "aep", "variant", "learned", "end"} <= kinds
    variants = [r for r in records if r["type"] == "variant"]
    assert len(variants) == summary["variant_executions"]
    assert all(r["mode"] == "focused" for r in records if r["type"] == "aep")


def test_the_learned_domain_plans_the_variant_on_its_own(heavy_run):
    summary, out = heavy_run
    learned = (out / "domain.learned.pddl").read_text()
    name = summary["success_actions"][0]
    assert f"(:action {name}" in learned and "; learned: parent=push" in learned
    steps = plan(learned, (out / "problem.learned.pddl").read_text(), search="astar(lmcut())").steps
    assert [s.name for s in steps] == [name]
    assert "controllers" in (out / "controllers.yaml").read_text()


def test_same_seed_same_trace_and_byte_identical_learned_domain(heavy_run, tmp_path):
    summary, out = heavy_run
    again = run_scenario(load(HEAVY), "heavier", Options(seed=0), tmp_path)
    assert (tmp_path / "trace.jsonl").read_text() == (out / "trace.jsonl").read_text()
    assert (tmp_path / "domain.learned.pddl").read_bytes() == (out / "domain.learned.pddl").read_bytes()
    assert again["noe"] == summary["noe"]


def test_knowledge_from_a_run_solves_the_same_novelty_without_incubation(heavy_run, tmp_path):
    summary, out = heavy_run
    again = run_scenario(load(HEAVY), "heavier", Options(seed=1), tmp_path, knowledge=out)
    assert again["solved"] and again["noe"] == 0 and again["variant_executions"] == 0
    assert again["success_actions"] == summary["success_actions"]


@pytest.mark.parametrize("scenario", ["heavy_cover", "light_cover", "burner"])
def test_original_scenarios_run_with_noe_zero(scenario, tmp_path):
    summary = run_scenario(load(f"scenarios/{scenario}.cps"), None, Options(seed=0), tmp_path)
    assert summary["solved"] and summary["noe"] == 0 and summary["variant_executions"] == 0


def test_cli_run_json_and_exit_codes(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "cpsdsl", "run", HEAVY, "--original", "--json", "--out", str(tmp_path)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    summary = json.loads(proc.stdout)  # stdout carries exactly the summary
    assert summary["solved"] and summary["novelty"] is None
    for name in ("domain.pddl", "problem.pddl", "domain.learned.pddl", "problem.learned.pddl", "controllers.yaml",
                 "trace.jsonl", "summary.json"):
        assert (tmp_path / name).is_file(), name
    stopped = subprocess.run([sys.executable, "-m", "cpsdsl", "run", HEAVY, "--no-incubation", "--json",
                              "--out", str(tmp_path / "b")], capture_output=True, text=True, timeout=300)
    assert stopped.returncode == 1 and json.loads(stopped.stdout)["noe"] == 1
    bad = subprocess.run([sys.executable, "-m", "cpsdsl", "run", HEAVY, "--novelty", "nope"],
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and "no novelty `nope`" in bad.stderr and "Traceback" not in bad.stderr
    assert Path(tmp_path / "summary.json").read_text().strip().startswith("{")


@pytest.mark.parametrize("signum, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_ctrl_c_or_sigterm_leaves_a_consistent_run_directory(tmp_path, signum, code):
    """Ctrl-C, and SIGTERM as `timeout` or a batch system sends it, save everything a run did."""
    import time

    from conftest import strict_domain

    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "cpsdsl", "run", "scenarios/burner.cps", "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=interruptible)
    deadline = time.time() + 120
    while time.time() < deadline and not any(
            '"type": "variant"' in line for line in _lines(out / "trace.jsonl")):
        time.sleep(0.5)  # wait until it is babbling
    proc.send_signal(signum)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == code and "Traceback" not in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["interrupted"] is True and summary["solved"] is False
    for line in _lines(out / "trace.jsonl"):
        json.loads(line)  # every record complete
    strict_domain(out / "domain.learned.pddl")
    assert (out / "controllers.yaml").is_file()


def _lines(path):
    return path.read_text().splitlines() if path.exists() else []


@pytest.fixture(scope="module")
def burner_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("burner")
    return run_scenario(load("scenarios/burner.cps"), "needs_button", Options(seed=0), out), out


def test_burner_is_solved_only_through_defocused_incubation_on_a_button(burner_run):
    summary, out = burner_run
    assert summary["solved"], summary["end"]
    assert summary["failures"][0] == "cook"
    records = [json.loads(line) for line in (out / "trace.jsonl").read_text().splitlines()]
    learned = {r["action"]: r for r in records if r["type"] == "learned"}
    (name,) = [a for a in summary["success_actions"] if learned[a]["mode"] == "defocused"]
    assert name.endswith("_r_btn")  # the right button, found among all type-compatible entities
    assert "powered(burner)" in learned[name]["eff"]  # the novel effect, observed, never assumed
    revised = [r for r in records if r["type"] == "revised"]
    assert any(r["action"] == "cook" and r["precondition"] == "powered(h)" for r in revised)


def test_the_learned_burner_domain_plans_the_press_before_cook(burner_run, tmp_path):
    summary, out = burner_run
    domain = (out / "domain.learned.pddl").read_text()
    cook = domain.split("(:action cook\n")[1].split("(:action")[0]
    assert "(powered ?h)" in cook
    steps = [s.name for s in plan(domain, (out / "problem.learned.pddl").read_text(), search="astar(lmcut())").steps]
    press = [s for s in steps if s.endswith("_r_btn")]
    assert press and steps.index(press[0]) < steps.index("cook")
    again = run_scenario(load("scenarios/burner.cps"), "needs_button", Options(seed=3), tmp_path, knowledge=out)
    assert again["solved"] and again["noe"] == 0 and again["variant_executions"] == 0


def test_light_cover_is_solved_by_focused_incubation(tmp_path):
    summary = run_scenario(load("scenarios/light_cover.cps"), "lighter", Options(seed=0), tmp_path)
    assert summary["solved"], summary["end"]
    assert summary["failures"][0] == "cover_obj"  # a_f is not the action at fault
    assert any(a.startswith("push_") for a in summary["success_actions"])
    records = [json.loads(line) for line in (tmp_path / "trace.jsonl").read_text().splitlines()]
    assert not any(r["type"] == "aep" and r["mode"] == "defocused" for r in records)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_heavy_cover_is_solved_for_every_seed_of_a_batch(seed, tmp_path):
    summary = run_scenario(load(HEAVY), "heavier", Options(seed=seed), tmp_path)
    assert summary["solved"] and summary["success_actions"]
