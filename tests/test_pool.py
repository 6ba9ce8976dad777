"""Parallel rollouts within a run (issue 25, cps/pool.py): `--jobs N` changes the wall time only.

The trace, the learned domain and controllers.yaml are byte-identical for N = 1, 2, 3, on the
symbolic backend (a run with learned variants and two incubations) and on PyBullet; a budget
spent in the middle of a batch ends the run at the same variant; the workers leave no process
and no file behind, on a normal end and on SIGTERM.
"""

import json
import os
import signal
import subprocess
import sys
import tempfile
import time
import multiprocessing as mp

import pytest

from cpsdsl.cli import build_parser
from cpsdsl.cps.options import MAX_JOBS, Options
from cpsdsl.cps.run import run_scenario
from cpsdsl.diagnostics import InputError
from cpsdsl.lang import load
from cpsdsl.symbolic.rules import load_rules
from conftest import ROOT, interruptible, records

pytestmark = pytest.mark.physics

RULES = load_rules(ROOT / "scenarios" / "kitchen.rules.yaml")
SAME = ("trace.jsonl", "domain.learned.pddl", "controllers.yaml", "problem.learned.pddl")


def run(name, out, jobs, backend="symbolic", **options):
    model = load(ROOT / "scenarios" / f"{name}.cps")
    return run_scenario(model, model.novelties[0].name, Options(jobs=jobs, **options), out, backend=backend,
                        world_options={"rules": RULES} if backend == "symbolic" else {})


def same_runs(base, others) -> None:
    """Every output file byte for byte, and the summary but for its wall-clock fields."""
    for other in others:
        for name in SAME:
            assert (other / name).read_bytes() == (base / name).read_bytes(), (other, name)
        a, b = (json.loads((d / "summary.json").read_text()) for d in (base, other))
        apart = lambda k: "wall" in k or k in ("jobs", "rollouts_unread")  # noqa: E731
        assert {k: v for k, v in a.items() if not apart(k)} == {k: v for k, v in b.items() if not apart(k)}


def state_files() -> set:
    return {n for n in os.listdir(tempfile.gettempdir()) if n.startswith("cpsdsl-state-")}


@pytest.mark.parametrize("name, strategy", [("two_novelties", "informed"), ("burner", "paper")])
def test_a_symbolic_run_is_the_same_for_every_number_of_jobs(name, strategy, tmp_path):
    before = state_files()
    summaries = [run(name, tmp_path / f"j{j}", j, strategy=strategy) for j in (1, 2, 3)]
    assert summaries[0]["solved"] and summaries[0]["learned_actions"]
    if name == "two_novelties":
        assert len({r["incubation"] for r in records(tmp_path / "j1", "incubation")}) == 2
    same_runs(tmp_path / "j1", [tmp_path / "j2", tmp_path / "j3"])
    assert not mp.active_children() and state_files() == before


def test_a_budget_spent_in_the_middle_of_a_batch_ends_the_run_at_the_same_variant(tmp_path):
    """The paper's grid is one batch of three or four values; the workers run all of them, the run
    consumes five variants and drops the rest."""
    for budget in ({"max_variants": 5}, {"max_sim_s": 200.0}):
        out = tmp_path / next(iter(budget))
        summaries = [run("burner", out / f"j{j}", j, **budget) for j in (1, 2)]
        assert not summaries[0]["solved"] and "budget" in summaries[0]["end"]
        same_runs(out / "j1", [out / "j2"])


def test_a_physics_run_is_the_same_for_every_number_of_jobs(tmp_path):
    """PyBullet: the workers restore the failure context from a .bullet file, exactly."""
    summaries = [run("heavy_cover", tmp_path / f"j{j}", j, backend="pybullet", strategy="paper", max_variants=7)
                 for j in (1, 2, 3)]
    assert summaries[0]["variant_executions"] >= 3
    same_runs(tmp_path / "j1", [tmp_path / "j2", tmp_path / "j3"])


@pytest.mark.parametrize("how", ["SIGTERM to the run", "Ctrl-C to the process group"])
def test_a_signal_ends_the_run_and_every_worker_with_it(how, tmp_path):
    before = state_files()
    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "cpsdsl", "run", str(ROOT / "scenarios" / "burner.cps"),
                             "--strategy", "informed", "--jobs", "2", "--out", str(out), "--json"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True,
                            preexec_fn=interruptible)
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and proc.poll() is None:
        if (out / "trace.jsonl").is_file() and '"type": "variant"' in (out / "trace.jsonl").read_text():
            break
        time.sleep(0.2)
    assert proc.poll() is None, "the run ended before it babbled"
    if how.startswith("SIGTERM"):
        os.kill(proc.pid, signal.SIGTERM)
    else:
        os.killpg(proc.pid, signal.SIGINT)
    proc.wait(timeout=60)
    err = proc.stderr.read().decode()
    assert proc.returncode != 0 and "Traceback" not in err, err
    time.sleep(0.5)
    assert not session_members(proc.pid), "a worker outlived its run"
    assert state_files() == before
    assert json.loads((out / "summary.json").read_text())["interrupted"]


def session_members(sid: int) -> list[int]:
    """Processes still alive in the session the run led."""
    out = []
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            stat = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(stat[3]) == sid and stat[0] != "Z":
            out.append(int(pid))
    return out


def test_jobs_is_held_to_one_rule_by_options_and_the_cli(capsys):
    assert Options().jobs == 1 and Options(jobs=MAX_JOBS).jobs == MAX_JOBS
    for bad in (0, MAX_JOBS + 1):
        with pytest.raises(InputError, match=r"^Options\(jobs="):
            Options(jobs=bad)
        with pytest.raises(SystemExit) as e:
            build_parser().parse_args(["run", "x.cps", "--jobs", str(bad)])
        assert e.value.code == 2 and "--jobs" in capsys.readouterr().err
    assert build_parser().parse_args(["run", "x.cps", "--jobs", "3"]).jobs == 3


def test_bench_shares_the_cores_between_trials_and_rollouts():
    from cpsdsl.bench.batch import trial_workers

    assert trial_workers(None, 1, 8) == 8 and trial_workers(None, 2, 8) == 4 and trial_workers(None, 3, 2) == 1
    assert trial_workers(3, 2, 8) == 3 and trial_workers(5, 1, 2) == 5  # --jobs 1: as before
    with pytest.raises(InputError, match=r"--workers 3 x --jobs 2 is 6 processes on 4 cores"):
        trial_workers(3, 2, 4)
    args = build_parser().parse_args(["bench", "x.cps", "--out", "d", "--jobs", "2"])
    assert args.jobs == 2
