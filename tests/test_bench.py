"""`cpsdsl bench` and `cpsdsl report`: seeds, rows on disk, resume after a kill, statistics,
plots from rows alone, parallel trials end to end, and the per-trial jitter of the world."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from cpsdsl.bench import report as rep
from cpsdsl.bench.rows import COLUMNS, load_rows, make_row, record, start_files
from cpsdsl.bench.trials import Config, Trial, plan_trials, run_trial, trial_seeds
from cpsdsl.cli import main
from cpsdsl.lang import load
from cpsdsl.layout import nominal_poses
from cpsdsl.model import Jitter, Placement
from cpsdsl.jitter import apply_jitter
from conftest import ROOT

HEAVY = str(ROOT / "scenarios" / "heavy_cover.cps")
CPSDSL = [sys.executable, "-m", "cpsdsl"]


# ---- seeds and the trial list -------------------------------------------------------------------------

def test_trial_seeds_are_stable_across_processes():
    here = trial_seeds(7, "heavy_cover", 3, 2)
    there = subprocess.run([sys.executable, "-c", "from cpsdsl.bench.trials import trial_seeds; "
                            "print(*trial_seeds(7, 'heavy_cover', 3, 2))"],
                           capture_output=True, text=True, check=True).stdout.split()
    assert here == tuple(map(int, there))
    assert trial_seeds(0, "heavy_cover", 3, 0) == (1059773523, 3180581824)  # a change here re-seeds every batch


def test_trial_seeds_are_distinct():
    keys = [(s, name, d, i) for s in range(3) for name in ("heavy_cover", "light_cover", "burner")
            for d in (3, 5, 7) for i in range(20)]
    seeds = [trial_seeds(*k) for k in keys]
    words = [w for pair in seeds for w in pair]
    assert len(set(words)) == len(words)  # agent and jitter seeds, over S, scenario, Δn and index


def test_plan_trials_is_index_major_and_keyed():
    trials = plan_trials([("a.cps", "a", "n"), ("b.cps", "b", None)], 2, (3, 5), seed=1)
    assert [t.key for t in trials] == [("a", "paper", 3, 0), ("a", "paper", 5, 0), ("b", "paper", 3, 0),
                                       ("b", "paper", 5, 0), ("a", "paper", 3, 1), ("a", "paper", 5, 1),
                                       ("b", "paper", 3, 1), ("b", "paper", 5, 1)]
    assert trials[0].name == "a-paper-d3-t0" and (trials[0].seed, trials[0].jitter_seed) == trial_seeds(1, "a", 3, 0)


def test_strategies_of_a_grid_share_their_trial_seeds():
    trials = plan_trials([("a.cps", "a", "n")], 2, (3,), seed=1, strategies=("paper", "other"))
    assert [(t.strategy, t.index) for t in trials] == [("paper", 0), ("other", 0), ("paper", 1), ("other", 1)]
    assert trials[0].seed == trials[1].seed and trials[0].key != trials[1].key  # paired, yet distinct trials


# ---- rows on disk ---------------------------------------------------------------------------------------

def row(scenario="heavy_cover", delta=3, trial=0, status="ok", solved=True, noe=1, tac=50.0, actions=("push_rate_1",)):
    t = Trial("x.cps", scenario, "n", delta, trial, *trial_seeds(0, scenario, delta, trial))
    summary = {"solved": solved, "end": "solved" if solved else "episode budget (60) spent", "noe": noe,
               "episodes": noe + solved, "tac_sim_s": tac, "exec_sim_s": tac / 4, "explore_sim_s": tac * 3 / 4,
               "variant_executions": 3 * noe, "success_actions": list(actions) if solved else [],
               "planning_wall_s": 0.1, "reset_wall_s": 0.01, "wall_s": 2.0}
    return make_row(t, status, summary if status == "ok" else None, wall_s=None if status == "ok" else 9.0,
                    error="" if status == "ok" else "killed after 9 s")


def test_rows_append_and_a_torn_tail_is_cut(tmp_path):
    rows = [row(trial=i) for i in range(3)]
    start_files(tmp_path, [])
    for r in rows:
        record(tmp_path, r)
    with open(tmp_path / "trials.jsonl", "a") as f:
        f.write('{"scenario": "heavy_co')  # killed mid-write
    assert load_rows(tmp_path) == rows
    start_files(tmp_path, rows)
    assert (tmp_path / "trials.jsonl").read_text().endswith("}\n")
    csv_lines = (tmp_path / "trials.csv").read_text().splitlines()
    assert csv_lines[0] == ",".join(COLUMNS) and len(csv_lines) == 4
    assert "push_rate_1" in csv_lines[1]


def test_a_trial_that_raises_becomes_a_crashed_row(tmp_path):
    t = Trial(str(tmp_path / "missing.cps"), "missing", None, 3, 0, 1, 2)
    r = run_trial(t, Config(str(tmp_path)))
    assert r["status"] == "crashed" and "missing.cps" in r["error"] and not r["solved"] and r["noe"] is None
    assert (tmp_path / "runs" / "missing-paper-d3-t0" / "output.log").read_text().count("Traceback") == 1


# ---- statistics --------------------------------------------------------------------------------------------

def test_bootstrap_ci_contains_the_mean_and_is_seeded():
    v = np.random.default_rng(3).exponential(100.0, size=40)
    lo, hi = rep.bootstrap_ci(v)
    assert lo < v.mean() < hi
    assert rep.bootstrap_ci(v) == (lo, hi)
    assert rep.bootstrap_ci([5.0, 5.0, 5.0]) == (5.0, 5.0)
    narrow = rep.bootstrap_ci(np.random.default_rng(3).exponential(100.0, size=400))
    assert narrow[1] - narrow[0] < hi - lo


def test_describe_known_values():
    d = rep.describe([1, 2, 3, 4])
    assert (d["n"], d["mean"], d["median"], d["q25"], d["q75"]) == (4, 2.5, 2.5, 1.75, 3.25)
    assert rep.describe([])["mean"] is None


def test_summary_counts_unsolved_trials_against_the_success_rate_only():
    rows = [row(trial=0, noe=1, tac=40.0), row(trial=1, noe=3, tac=120.0, actions=("push_rate_1", "push_mm_0_3")),
            row(trial=2, solved=False, noe=60, tac=9000.0), row(trial=3, status="timeout"),
            row(delta=5, trial=0, noe=2, tac=90.0)]
    s = rep.summarize(rows)
    g3, g5 = s["groups"]
    assert (g3["delta"], g3["trials"], g3["solved"], g3["timeouts"], g3["success_rate"]) == (3, 4, 2, 1, 0.5)
    assert (g3["noe"]["mean"], g3["tac_sim_s"]["mean"]) == (2.0, 80.0)
    assert g3["success_actions"] == {"push_mm_0_3": 1, "push_rate_1": 2}
    assert g3["paper"] == {"trials": 60, "noe": 1.23, "tac_sim_s": 83.09}  # Table IV at Δn = 3
    assert g5["paper"] == {"trials": 20, "noe": 1.40, "tac_sim_s": 93.0}  # the Δn sweep
    assert rep.summarize([row(scenario="other")])["groups"][0]["paper"] is None


def test_report_from_rows_alone(tmp_path, capsys):
    rows = [row(s, d, i, noe=1 + i % 3, tac=60.0 + 10 * i) for s in ("heavy_cover", "light_cover")
            for d in (3, 5, 7) for i in range(4)]
    rows += [row("burner", 3, 0, status="timeout"), row("burner", 3, 1, solved=False)]
    start_files(tmp_path, [])
    for r in rows:
        record(tmp_path, r)
    assert main(["report", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "Table IV" in out and "light_cover" in out and "578.6" in out
    for name in (rep.FIGURE_2, rep.FIGURE_3):
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    summary = {**rep.summarize(rows), "world": rep.bench_world(tmp_path)}  # no bench.json: a PyBullet bench
    assert json.loads((tmp_path / "summary.json").read_text()) == json.loads(json.dumps(summary))
    assert summary["world"] == {"backend": "pybullet", "rules_file": None, "physics": True}


def test_report_of_an_empty_dir_is_a_usage_error(tmp_path):
    assert main(["report", str(tmp_path)]) == 2


# ---- real benches ----------------------------------------------------------------------------------------

def bench(*args, **kw):
    return subprocess.run(CPSDSL + ["bench", HEAVY, "--seed", "5", *args], capture_output=True, text=True, **kw)


def children(pid: int) -> list[int]:
    return [int(d.name) for d in Path("/proc").iterdir() if d.name.isdigit() and _ppid(d) == pid]


def _ppid(proc_dir: Path) -> int | None:
    try:
        return int((proc_dir / "stat").read_text().rsplit(")", 1)[1].split()[1])
    except (OSError, IndexError, ValueError):
        return None


def gone(pids: list[int], within_s: float = 20.0) -> bool:
    deadline = time.monotonic() + within_s
    while time.monotonic() < deadline:
        if not any(Path(f"/proc/{p}").exists() for p in pids):
            return True
        time.sleep(0.1)
    return False


def start_and_wait_for_a_row(out: Path, trials: int) -> subprocess.Popen:
    proc = subprocess.Popen(CPSDSL + ["bench", HEAVY, "--trials", str(trials), "--workers", "1", "--seed", "5",
                                      "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120
    while not load_rows(out) and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.1)
    return proc


@pytest.fixture(scope="module")
def resumed(tmp_path_factory):
    """A 4-trial heavy_cover bench on one worker, killed (SIGTERM) after its first trial, then resumed."""
    out = tmp_path_factory.mktemp("resumed")
    proc = start_and_wait_for_a_row(out, 4)
    workers = children(proc.pid)
    proc.terminate()  # the parent only: it must stop its workers itself
    proc.communicate(timeout=60)
    assert workers and gone(workers)
    before = load_rows(out)
    mtimes = {r["trial"]: (out / "runs" / f"heavy_cover-paper-d3-t{r['trial']}" / "summary.json").stat().st_mtime_ns
              for r in before}
    done = bench("--trials", "4", "--workers", "1", "--out", str(out), "--resume", timeout=300)
    return out, proc.returncode, before, mtimes, done


def test_an_interrupted_bench_resumes_without_losing_or_redoing_trials(resumed):
    out, code, before, mtimes, done = resumed
    assert code == 143  # SIGTERM, as `run` and the README say (it was 130, issue 24)
    assert 1 <= len(before) < 4
    assert done.returncode == 0, done.stderr
    rows = load_rows(out)
    assert sorted(r["trial"] for r in rows) == [0, 1, 2, 3]
    assert rows[:len(before)] == before  # finished rows untouched ...
    for trial, mtime in mtimes.items():  # ... and their trials not run again
        assert (out / "runs" / f"heavy_cover-paper-d3-t{trial}" / "summary.json").stat().st_mtime_ns == mtime
    assert all(r["status"] == "ok" and r["solved"] for r in rows)
    assert len((out / "trials.csv").read_text().splitlines()) == 5
    assert (out / "summary.json").exists() and (out / rep.FIGURE_2).exists()


def test_workers_die_with_a_killed_parent(tmp_path):
    proc = start_and_wait_for_a_row(tmp_path, 3)
    workers = children(proc.pid)
    proc.kill()  # no chance to clean up: the workers must notice on their own
    proc.communicate(timeout=60)
    assert workers and gone(workers)  # else they would race a resumed bench for the same run directories
    assert not (tmp_path / "runs" / "heavy_cover-paper-d3-t1" / "summary.json").exists()  # stopped mid-trial


def test_a_bench_dir_is_not_mixed_up(resumed):
    out = resumed[0]
    again = bench("--trials", "4", "--out", str(out))
    assert again.returncode == 2 and "--resume" in again.stderr
    other = subprocess.run(CPSDSL + ["bench", HEAVY, "--seed", "6", "--trials", "4", "--out", str(out), "--resume"],
                           capture_output=True, text=True)
    assert other.returncode == 2 and "another --seed" in other.stderr
    assert len(load_rows(out)) == 4


def test_parallel_bench_gives_the_same_trials_as_one_worker(resumed, tmp_path):
    done = bench("--trials", "2", "--workers", "2", "--out", str(tmp_path), timeout=300)
    assert done.returncode == 0, done.stderr
    assert "Table IV" in done.stdout
    key = ("trial", "seed", "solved", "noe", "episodes", "tac_sim_s", "variant_executions", "success_actions")
    ours = sorted(tuple(r[k] for k in key) for r in load_rows(tmp_path))
    single = sorted(tuple(r[k] for k in key) for r in load_rows(resumed[0]) if r["trial"] < 2)
    assert ours == single


def test_a_hung_trial_is_killed_and_the_batch_goes_on(tmp_path):
    done = bench("--trials", "2", "--workers", "1", "--timeout-s", "0.5", "--out", str(tmp_path), timeout=120)
    assert done.returncode == 1
    rows = load_rows(tmp_path)
    assert [(r["trial"], r["status"]) for r in rows] == [(0, "timeout"), (1, "timeout")]
    assert rows[0]["noe"] is None and rows[0]["wall_s"] >= 0.5


# ---- jitter ------------------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def heavy_world():
    model = load(HEAVY)
    return model.world(model.default_novelty())


def test_jitter_from_the_language(tmp_path):
    shutil.copytree(ROOT / "domains", tmp_path / "domains")
    (tmp_path / "scenarios").mkdir()
    text = Path(HEAVY).read_text() + "\njitter cup.x +- 0.005\njitter cover.mass +- 5%\n"
    (tmp_path / "scenarios" / "j.cps").write_text(text)
    model = load(str(tmp_path / "scenarios" / "j.cps"))
    world = apply_jitter(model.world("heavier"), np.random.default_rng(1))
    cup, cover = world.entity("cup"), world.entity("cover")
    assert cup.placement.kind == "xy" and 0 < abs(cup.placement.x - 0.5) <= 0.005 and cup.placement.y == 0.0
    assert nominal_poses(world)["cover"].x == cup.placement.x  # what stands on the cup follows it
    assert 6.0 * 0.95 <= cover.mass <= 6.0 * 1.05 and cover.mass != 6.0


def test_jitter_is_deterministic_per_seed(heavy_world):
    w = replace(heavy_world, jitter=(Jitter("cup", "x", 0.01), Jitter("cup", "y", 0.01),
                                     Jitter("cover", "friction", 0.2)))
    a, b = (apply_jitter(w, np.random.default_rng(4)) for _ in range(2))
    assert a == b
    c = apply_jitter(w, np.random.default_rng(5))
    assert c.entity("cup").placement != a.entity("cup").placement
    for m in (a, c):
        p = m.entity("cup").placement
        assert abs(p.x - 0.5) <= 0.01 and abs(p.y) <= 0.01
        assert 0.7 * 0.8 <= m.entity("cover").friction <= 0.7 * 1.2


def test_without_jitter_the_world_is_unchanged(heavy_world):
    assert heavy_world.jitter == ()
    assert apply_jitter(heavy_world, np.random.default_rng(0)) is heavy_world


def test_a_stacked_entity_cannot_move_on_its_own(heavy_world):
    w = replace(heavy_world, jitter=(Jitter("cover", "x", 0.01),))
    with pytest.raises(ValueError, match="stands on `cup`"):
        apply_jitter(w, np.random.default_rng(0))
    moved = replace(heavy_world, entities=tuple(replace(e, placement=Placement("xy", x=0.4, y=0.1))
                                                if e.name == "cup" else e for e in heavy_world.entities),
                    jitter=(Jitter("cup", "x", 0.01),))
    assert abs(apply_jitter(moved, np.random.default_rng(0)).entity("cup").placement.x - 0.4) <= 0.01


def test_malformed_rows_are_reported_left_out_and_run_again(tmp_path, capsys):
    good = [row(trial=0), row(trial=1)]
    start_files(tmp_path, [])
    record(tmp_path, good[0])
    with open(tmp_path / "trials.jsonl", "a") as f:
        for bad in ("{}", "null", "[1, 2]", json.dumps({**good[1], "noe": "lots"}),
                    json.dumps({**good[1], "tac_sim_s": float("nan")}), json.dumps({**good[1], "status": "great"})):
            f.write(bad + "\n")
    record(tmp_path, good[1])
    warnings = []
    assert load_rows(tmp_path, warn=warnings.append) == good
    assert len(warnings) == 6 and all("trials.jsonl:" in w and "left out" in w for w in warnings)
    assert main(["report", str(tmp_path)]) == 0  # NaN never reaches the table
    captured = capsys.readouterr()
    assert "nan" not in captured.out and "not a finite number" in captured.err


def test_one_bench_at_a_time_writes_a_directory(tmp_path):
    (tmp_path / "bench.lock").write_text(f"{os.getpid()}\n")  # a live process holds it
    busy = bench("--trials", "1", "--out", str(tmp_path))
    assert busy.returncode == 2 and "another bench" in busy.stderr and not load_rows(tmp_path)
    gone_pid = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True,
                              text=True).stdout.strip()
    (tmp_path / "bench.lock").write_text(gone_pid + "\n")  # left by a process that no longer runs
    done = bench("--trials", "1", "--out", str(tmp_path), timeout=300)
    assert done.returncode == 0, done.stderr
    assert len(load_rows(tmp_path)) == 1 and not (tmp_path / "bench.lock").exists()


# ---- the world backend and agent options of a batch -------------------------------------------------

def test_a_symbolic_batch_with_agent_options_is_recorded_and_resumed_only_with_the_same_settings(tmp_path, capsys):
    rules = str(ROOT / "scenarios" / "kitchen.rules.yaml")
    args = ["bench", HEAVY, "--trials", "2", "--workers", "1", "--out", str(tmp_path), "--world-backend", "symbolic",
            "--rules", rules, "--grid", "code", "--max-episodes", "9"]
    assert main(args) == 0
    rows = load_rows(tmp_path)
    assert len(rows) == 2 and all(r["status"] == "ok" and r["solved"] for r in rows)
    settings = json.loads((tmp_path / "bench.json").read_text())
    assert set(settings.pop("inputs")) == {"scenarios", "rules"}  # what was run: the resume check's digests
    assert settings == {"world": "symbolic", "rules": rules, "options": {"grid": "code", "max_episodes": 9}}
    summary = json.loads((tmp_path / "runs" / "heavy_cover-paper-d3-t0" / "summary.json").read_text())
    assert summary["grid"] == "code"  # the option reached the agent
    capsys.readouterr()
    assert main(args + ["--resume"]) == 0  # the same settings: nothing to redo
    assert len(load_rows(tmp_path)) == 2
    assert main(args[:-2] + ["--resume"]) == 2  # another budget: refused, nothing run
    assert "was run with" in capsys.readouterr().err and len(load_rows(tmp_path)) == 2
    assert main(["bench", HEAVY, "--out", str(tmp_path / "b"), "--rules", rules]) == 2  # rules need the symbolic world


def test_the_paired_comparison_pairs_on_seeds_and_bootstraps_the_ratio(tmp_path):
    """bench/paired.py, the tables of docs/results.md: same seeds only, mean over mean, a CI around it."""
    def row(strategy, seed, trial, tac, noe=1, to_success=None):
        return {"scenario": "s", "strategy": strategy, "seed": seed, "trial": trial, "status": "ok", "solved": True,
                "noe": noe, "tac_sim_s": tac, "variant_executions": 9, "variant_executions_to_success": to_success}
    rows = [row("paper", k, k, tac, noe=2) for k, tac in enumerate((10.0, 20.0, 30.0, 40.0))]
    rows += [row("x", k, k, tac, to_success=2) for k, tac in enumerate((5.0, 5.0, 10.0, 10.0, 99.0))]  # seed 4: unpaired
    path = tmp_path / "rows.jsonl"
    path.write_text("".join(json.dumps(r) + "\n" for r in rows))
    out = subprocess.run([sys.executable, str(ROOT / "bench" / "paired.py"), str(path)], capture_output=True, text=True,
                         check=True).stdout
    (line,) = [ln for ln in out.splitlines() if "| x |" in ln]
    cells = [c.strip() for c in line.strip("|").split("|")]
    assert cells[2:6] == ["4", "4 → 4", "2.00 → 1.00 [1.00, 1.00]", "25.0 → 7.5"]
    ratio, lo, hi = map(float, cells[6].replace("[", "").replace("]", "").replace(",", "").split())
    assert ratio == 0.3 and lo <= ratio <= hi and cells[7] == "9 → 2"  # to success where the row says, else all
    out = subprocess.run([sys.executable, str(ROOT / "bench" / "paired.py"), "--trials", "2", str(path)],
                         capture_output=True, text=True, check=True).stdout
    assert "| s | x | 2 |" in out and "15.0 → 5.0" in out
