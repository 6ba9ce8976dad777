"""`cpsdsl bench --backend ray` on a real local Ray cluster: the same rows as the local
backend at any number of workers, resume across backends, a dead worker recorded and
re-run, timeouts, Ctrl-C; and a grid of scenarios x strategies x Δn in one command."""

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from cpsdsl.bench.rows import latest_rows, load_rows
from conftest import interruptible

pytestmark = pytest.mark.integration

pytest.importorskip("ray")

CPSDSL = [sys.executable, "-m", "cpsdsl"]
HEAVY = "scenarios/heavy_cover.cps"
SAME = ("scenario", "strategy", "delta", "trial", "seed", "jitter_seed", "status", "solved", "end", "noe", "episodes",
        "tac_sim_s", "exec_sim_s", "explore_sim_s", "variant_executions", "success_actions", "learned",
        "learned_emitted")  # everything but wall times and host


def bench(out: Path, *args, timeout=600):
    return subprocess.run(CPSDSL + ["bench", HEAVY, "--seed", "5", "--out", str(out), *args], capture_output=True,
                          text=True, timeout=timeout)


def rows_by_trial(out: Path) -> dict:
    return {r["trial"]: tuple(r[k] for k in SAME) for r in latest_rows(load_rows(out))}


@pytest.fixture(scope="module")
def three_ways(tmp_path_factory):
    runs = {}
    for name, args in (("w1", ("--workers", "1")), ("w2", ("--workers", "2")), ("ray", ("--backend", "ray"))):
        out = tmp_path_factory.mktemp(name)
        done = bench(out, "--trials", "3", *args)
        assert done.returncode == 0, done.stderr
        runs[name] = (out, done)
    return runs


def test_rows_are_identical_on_one_worker_two_workers_and_ray(three_ways):
    w1, w2, ray = (rows_by_trial(three_ways[k][0]) for k in ("w1", "w2", "ray"))
    assert sorted(w1) == [0, 1, 2] and w1 == w2 == ray
    out, done = three_ways["ray"]
    assert "ray: a local cluster" in done.stderr and "Table IV" in done.stdout
    assert all(r["host"] for r in load_rows(out))
    for t in range(3):  # the run directories are written by the Ray workers, complete
        assert json.loads((out / "runs" / f"heavy_cover-paper-d3-t{t}" / "summary.json").read_text())["solved"]


def test_a_bench_resumes_across_backends_running_exactly_the_missing_trials(three_ways, tmp_path):
    assert bench(tmp_path, "--trials", "1").returncode == 0
    first = load_rows(tmp_path)
    mtime = (tmp_path / "runs" / "heavy_cover-paper-d3-t0" / "summary.json").stat().st_mtime_ns
    done = bench(tmp_path, "--trials", "2", "--resume", "--backend", "ray")
    assert done.returncode == 0, done.stderr
    assert "1 trials already done; 1 to run" in done.stderr
    done = bench(tmp_path, "--trials", "3", "--resume")  # and back to local
    assert done.returncode == 0, done.stderr
    rows = load_rows(tmp_path)
    assert [r["trial"] for r in rows] == [0, 1, 2] and rows[0] == first[0]
    assert (tmp_path / "runs" / "heavy_cover-paper-d3-t0" / "summary.json").stat().st_mtime_ns == mtime
    assert rows_by_trial(tmp_path) == rows_by_trial(three_ways["w1"][0])


def _ray_task_pids(root: int) -> list[int]:
    """Ray workers running a trial (Ray names the process after the task) that descend
    from process `root` (the bench: its local cluster is its own), never another run's."""
    parents, tasks = {}, []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                parents[int(d.name)] = int((d / "stat").read_text().rsplit(")", 1)[1].split()[1])
                if (d / "cmdline").read_bytes().startswith(b"ray::_run"):
                    tasks.append(int(d.name))
            except (OSError, IndexError, ValueError):
                pass

    def descends(pid: int) -> bool:
        seen = set()
        while pid and pid not in seen:
            if pid == root:
                return True
            seen.add(pid)
            pid = parents.get(pid, 0)
        return False

    return [pid for pid in tasks if descends(pid)]


def test_a_worker_that_dies_is_a_crashed_row_and_runs_again_on_resume(tmp_path):
    proc = subprocess.Popen(CPSDSL + ["bench", "scenarios/light_cover.cps", "--trials", "1", "--backend", "ray",
                                      "--seed", "5", "--out", str(tmp_path)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while not _ray_task_pids(proc.pid) and time.monotonic() < deadline:
        time.sleep(0.2)
    pids = _ray_task_pids(proc.pid)
    assert pids, "no Ray worker ran the trial"
    time.sleep(1.0)
    for pid in pids:
        os.kill(pid, signal.SIGKILL)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 1, err  # a crashed trial: the batch ends in trouble, not in a traceback
    (row,) = load_rows(tmp_path)
    assert row["status"] == "crashed" and row["error"].startswith("ray: ") and row["noe"] is None
    again = subprocess.run(CPSDSL + ["bench", "scenarios/light_cover.cps", "--trials", "1", "--seed", "5", "--out",
                                     str(tmp_path), "--resume"], capture_output=True, text=True, timeout=600)
    assert again.returncode == 0, again.stderr
    assert [r["status"] for r in load_rows(tmp_path)] == ["crashed", "ok"]  # the record keeps the history ...
    (latest,) = latest_rows(load_rows(tmp_path))  # ... and the trial counts once
    assert latest["status"] == "ok" and latest["solved"]
    assert len((tmp_path / "trials.csv").read_text().splitlines()) == 2


def test_a_hung_trial_is_cancelled_on_ray_and_the_batch_goes_on(tmp_path):
    done = bench(tmp_path, "--trials", "2", "--backend", "ray", "--timeout-s", "0.5")
    assert done.returncode == 1, done.stderr
    assert [(r["trial"], r["status"]) for r in load_rows(tmp_path)] == [(0, "timeout"), (1, "timeout")]


def test_ctrl_c_cancels_the_ray_tasks_and_leaves_the_rows_consistent(tmp_path):
    proc = subprocess.Popen(CPSDSL + ["bench", HEAVY, "--trials", "6", "--backend", "ray", "--seed", "5", "--out",
                                      str(tmp_path)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=interruptible)
    deadline = time.monotonic() + 120
    while not (load_rows(tmp_path) and _ray_task_pids(proc.pid)) and time.monotonic() < deadline:
        time.sleep(0.1)
    running = _ray_task_pids(proc.pid)
    assert running
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130 and "Traceback" not in err and "--resume" in err
    rows = load_rows(tmp_path)
    assert 1 <= len(rows) < 6 and all(r["status"] == "ok" for r in rows)
    text = (tmp_path / "trials.jsonl").read_text()
    assert text.endswith("\n") and len(text.splitlines()) == len(rows)
    deadline = time.monotonic() + 20
    while any(Path(f"/proc/{pid}").exists() for pid in running) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not any(Path(f"/proc/{pid}").exists() for pid in running)  # nothing left running on the cluster


def test_a_grid_of_scenarios_strategies_and_deltas_in_one_command(tmp_path):
    done = subprocess.run(CPSDSL + ["bench", "scenarios/heavy_c*.cps", "--trials", "1", "--delta", "3,5", "--strategy",
                                    "paper", "--workers", "2", "--out", str(tmp_path)], capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    rows = load_rows(tmp_path)
    assert sorted((r["scenario"], r["strategy"], r["delta"]) for r in rows) == [
        ("heavy_cover", "paper", 3), ("heavy_cover", "paper", 5)]
    groups = json.loads((tmp_path / "summary.json").read_text())["groups"]
    assert [(g["scenario"], g["strategy"], g["delta"]) for g in groups] == [("heavy_cover", "paper", 3),
                                                                            ("heavy_cover", "paper", 5)]
    assert "strategy" in done.stdout
    bad = subprocess.run(CPSDSL + ["bench", HEAVY, "--strategy", "paper,nope", "--out", str(tmp_path / "x")],
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and "unknown strategy nope" in bad.stderr


@pytest.mark.slow
def test_an_existing_cluster_is_used_with_address_auto_and_its_cpus_per_trial(tmp_path):
    ray_cli = Path(sys.executable).with_name("ray")
    env = {**os.environ, "RAY_USAGE_STATS_ENABLED": "0"}
    with socket.socket() as free:  # not Ray's default 6379: another cluster may hold it
        free.bind(("127.0.0.1", 0))
        port = free.getsockname()[1]
    subprocess.run([str(ray_cli), "start", "--head", "--port", str(port), "--num-cpus", "2", "--disable-usage-stats"],
                   check=True, capture_output=True, timeout=120, env=env)
    try:
        done = bench(tmp_path, "--trials", "2", "--backend", "ray", "--address", "auto", "--cpus-per-trial", "2")
        assert done.returncode == 0, done.stderr
        assert "ray: auto with 2 CPUs" in done.stderr
        assert [r["status"] for r in load_rows(tmp_path)] == ["ok", "ok"]
        # with no --address the bench starts a cluster of its own, whatever else is running
        own = bench(tmp_path / "own", "--trials", "1", "--backend", "ray")
        assert own.returncode == 0, own.stderr
        assert "ray: a local cluster" in own.stderr
    finally:
        subprocess.run([str(ray_cli), "stop", "--force"], capture_output=True, timeout=120, env=env)
