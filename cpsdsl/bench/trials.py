"""Many seeded trials of scenarios, in parallel worker processes, resumable.

A trial is one full run (exactly `cpsdsl run`) with seeds derived from the
batch seed S, the scenario's name, Δn and the trial index, so any trial can be
re-run alone and a batch can grow or resume without changing earlier trials.
Each finished trial is one line appended to DIR/trials.jsonl (the record;
resume reads it) and DIR/trials.csv (the same rows for spreadsheets); the run
directory of trial i is DIR/runs/<scenario>-d<Δn>-t<i>/.  A trial that hangs
past its timeout is killed, one that raises or dies is recorded with its
error, and the batch goes on.
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import math
import multiprocessing as mp
import os
import shutil
import signal
import socket
import sys
import threading
import time
import traceback
import zlib
from collections import deque
from dataclasses import dataclass
from multiprocessing.connection import wait
from pathlib import Path

import numpy as np

from ..io import append_line, write_atomic
from ..lang import InputError

COLUMNS = ("scenario", "novelty", "delta", "trial", "seed", "jitter_seed", "strategy", "status", "error", "solved",
           "end", "noe", "episodes", "tac_sim_s", "exec_sim_s", "explore_sim_s", "variant_executions",
           "success_actions", "learned", "learned_emitted", "planning_wall_s", "reset_wall_s", "wall_s", "host")
SUMMARY_FIELDS = ("solved", "end", "noe", "episodes", "tac_sim_s", "exec_sim_s", "explore_sim_s",
                  "variant_executions", "success_actions", "learned_emitted", "planning_wall_s", "reset_wall_s",
                  "wall_s")
STATUSES = ("ok", "timeout", "crashed")  # ok = the run finished, solved or not
EXIT_OK, EXIT_TROUBLE, EXIT_INTERRUPTED = 0, 1, 130


def trial_seeds(seed: int, scenario: str, delta: int, index: int) -> tuple[int, int]:
    """(agent seed, jitter seed) of one trial: two words of a numpy SeedSequence over
    (S, crc32 of the scenario name, Δn, index).  crc32 rather than hash(): Python's
    string hash changes per process.  The jitter stream is separate so that a
    scenario's perturbations are not correlated with the agent's choices."""
    words = np.random.SeedSequence([seed, zlib.crc32(scenario.encode()), delta, index]).generate_state(2)
    return int(words[0]), int(words[1])


@dataclass(frozen=True)
class Trial:
    file: str
    scenario: str
    novelty: str | None
    delta: int
    index: int
    seed: int
    jitter_seed: int
    strategy: str = "paper"

    @property
    def key(self) -> tuple[str, str, int, int]:
        return self.scenario, self.strategy, self.delta, self.index

    @property
    def name(self) -> str:
        return run_name(self.scenario, self.strategy, self.delta, self.index)


def row_key(row: dict) -> tuple[str, str, int, int]:
    """A row's trial, as `Trial.key` (rows are matched to trials by it on --resume)."""
    return row["scenario"], row["strategy"], row["delta"], row["trial"]


def run_name(scenario: str, strategy: str, delta: int, index: int) -> str:
    """The trial's run directory under DIR/runs/, and its name in messages."""
    return f"{scenario}-{strategy}-d{delta}-t{index}"


@dataclass(frozen=True)
class Config:
    """What every trial of a batch shares."""

    out: str
    search_path: tuple[str, ...] = ()


def plan_trials(scenarios: list[tuple[str, str, str | None]], trials: int, deltas: tuple[int, ...],
                seed: int, strategies: tuple[str, ...] = ("paper",)) -> list[Trial]:
    """Every trial of (file, scenario, novelty) x strategy x Δn x index, ordered index-major
    so an interrupted batch has covered every cell about equally.  The seeds do not
    depend on the strategy: strategies are compared on the same trials (paired)."""
    return [Trial(file, name, novelty, d, i, *trial_seeds(seed, name, d, i), strategy)
            for i in range(trials) for file, name, novelty in scenarios for strategy in strategies for d in deltas]


def make_row(trial: Trial, status: str, summary: dict | None = None, error: str = "",
             wall_s: float | None = None, host: str | None = None) -> dict:
    """One trial's row; a timed-out or crashed trial has no measures (None).  Apart from
    wall times and `host`, a row depends only on the trial, never on where or when it ran."""
    row = {"scenario": trial.scenario, "novelty": trial.novelty, "delta": trial.delta, "trial": trial.index,
           "seed": trial.seed, "jitter_seed": trial.jitter_seed, "strategy": trial.strategy, "status": status,
           "error": error, "host": host or socket.gethostname()}
    row.update({k: (summary or {}).get(k) for k in SUMMARY_FIELDS})
    learned = (summary or {}).get("learned_actions")
    row["learned"] = None if learned is None else len(learned)  # accepted variants, all in M
    row["solved"] = bool(row["solved"])
    if wall_s is not None:
        row["wall_s"] = wall_s
    return row


# ---- the rows on disk ----------------------------------------------------------------------------

def load_rows(out: Path, warn=None) -> list[dict]:
    """The rows of DIR/trials.jsonl.  A torn last line (a kill mid-write) is not a row,
    nor is a line that is not a well-formed row (`warn`, if given, hears of each): it
    is left out of tables and its trial runs again on --resume."""
    path = Path(out) / "trials.jsonl"
    if not path.exists():
        return []
    rows = []
    lines = path.read_text(encoding="utf-8", errors="replace").splitlines()
    for number, line in enumerate(lines, 1):
        try:
            row = json.loads(line)
        except json.JSONDecodeError:
            row = None
        problem = row_problem(row)
        if problem is None:
            rows.append(row)
        elif warn is not None and not (number == len(lines) and row is None):
            warn(f"{path}:{number}: not a trial row ({problem}); left out")
    return rows


def warn(text: str) -> None:
    """A warning on stderr (stdout carries tables)."""
    print(f"cpsdsl: warning: {text}", file=sys.stderr)


_ROW_TYPES = {"scenario": str, "strategy": str, "delta": int, "trial": int, "seed": int, "status": str}
_MEASURES = ("noe", "episodes", "tac_sim_s", "exec_sim_s", "explore_sim_s", "variant_executions", "wall_s")


def row_problem(row) -> str | None:
    """Why `row` is not a trial row, or None: the keys a row is matched and counted by,
    of their types, a known status, finite measures."""
    if not isinstance(row, dict):
        return "not an object"
    for key, kind in _ROW_TYPES.items():
        if not isinstance(row.get(key), kind) or isinstance(row.get(key), bool):
            return f"`{key}` missing or not {kind.__name__}"
    if row["status"] not in STATUSES:
        return f"unknown status `{row['status']}`"
    for key in _MEASURES:
        v = row.get(key)
        if v is not None and (not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v)):
            return f"`{key}` is {v!r}, not a finite number"
    if row["status"] == "ok" and not isinstance(row.get("success_actions"), list):
        return "`success_actions` is not a list"
    return None


def latest_rows(rows: list[dict]) -> list[dict]:
    """One row per trial, the last written (a crashed trial re-run on --resume has two)."""
    by_trial = {}
    for r in rows:
        by_trial.pop(row_key(r), None)
        by_trial[row_key(r)] = r
    return list(by_trial.values())


def csv_line(row: dict) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="").writerow(
        [";".join(v) if isinstance(v, list) else ("" if v is None else v) for v in (row.get(c) for c in COLUMNS)])
    return buf.getvalue()


def start_files(out: Path, rows: list[dict]) -> None:
    """Cut a torn last line off trials.jsonl and make trials.csv hold exactly `rows`
    (a kill mid-write, or between the two appends, leaves them out of step)."""
    jsonl = out / "trials.jsonl"
    text = jsonl.read_text(encoding="utf-8") if jsonl.exists() else ""
    if text and not text.endswith("\n"):
        write_atomic(jsonl, text[:text.rfind("\n") + 1])
    write_atomic(out / "trials.csv", ",".join(COLUMNS) + "\n" + "".join(csv_line(r) + "\n" for r in rows))


def record(out: Path, row: dict) -> None:
    append_line(out / "trials.jsonl", json.dumps(row, sort_keys=True))
    append_line(out / "trials.csv", csv_line(row))


# ---- one trial, in a worker process ----------------------------------------------------------------

_models: dict = {}


def run_trial(trial: Trial, cfg: Config) -> dict:
    """Run one trial (its output into its run directory's output.log); a raised error becomes a row."""
    from ..cps.agent import Options
    from ..cps.run import run_scenario
    from ..lang import load

    run_dir = Path(cfg.out) / "runs" / trial.name
    shutil.rmtree(run_dir, ignore_errors=True)  # what a killed attempt left behind
    run_dir.mkdir(parents=True)
    start = time.perf_counter()
    with _output_to(run_dir / "output.log") as log:
        try:
            if trial.file not in _models:
                _models[trial.file] = load(trial.file, cfg.search_path)
            model = _models[trial.file]
            opts = Options(seed=trial.seed, strategy=trial.strategy, delta=trial.delta)
            summary = run_scenario(model, trial.novelty, opts, run_dir, jitter_seed=trial.jitter_seed)
            return make_row(trial, "ok", summary)
        except Exception as e:
            traceback.print_exc(file=log)
            return make_row(trial, "crashed", error=f"{type(e).__name__}: {e}",
                            wall_s=time.perf_counter() - start)


@contextlib.contextmanager
def _output_to(path: Path):
    """Point file descriptors 1 and 2 at a file (pybullet's C code prints there too); yields the file."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    with open(path, "w") as f:
        os.dup2(f.fileno(), 1)
        os.dup2(f.fileno(), 2)
        try:
            yield f
        finally:
            sys.stdout.flush()
            sys.stderr.flush()
            for fd, old in zip((1, 2), saved):
                os.dup2(old, fd)
                os.close(old)


def _worker(conn) -> None:
    """Run the trials the parent sends until it closes the pipe; die with the parent."""
    parent = mp.parent_process()
    threading.Thread(target=lambda: (wait([parent.sentinel]), os._exit(1)), daemon=True).start()
    try:
        while True:
            try:
                trial, cfg = conn.recv()
            except EOFError:
                return
            conn.send(run_trial(trial, cfg))
    except KeyboardInterrupt:  # Ctrl-C reaches the whole process group; the parent reports it
        return


# ---- the batch ------------------------------------------------------------------------------------

@dataclass
class _Slot:
    process: object
    conn: object
    trial: Trial | None = None
    started: float = 0.0


class Pool:
    """K worker processes ('spawn': a fresh interpreter each, no forked PyBullet state);
    one that must be killed (timeout) or that dies is replaced."""

    def __init__(self, workers: int):
        self.ctx = mp.get_context("spawn")
        self.slots = [self._spawn() for _ in range(workers)]

    def _spawn(self) -> _Slot:
        parent, child = self.ctx.Pipe()
        proc = self.ctx.Process(target=_worker, args=(child,), daemon=True)
        proc.start()
        child.close()
        return _Slot(proc, parent)

    def replace(self, slot: _Slot) -> None:
        slot.process.kill()
        slot.process.join()
        slot.conn.close()
        self.slots[self.slots.index(slot)] = self._spawn()

    def close(self) -> None:
        for s in self.slots:
            s.conn.close()
            if s.trial is not None:
                s.process.kill()
            s.process.join(timeout=5)
            if s.process.is_alive():
                s.process.kill()


def run_batch(trials: list[Trial], cfg: Config, workers: int, timeout_s: float, on_row) -> None:
    """Run `trials` on `workers` processes, calling `on_row(row)` as each one ends."""
    if not trials:
        return
    pending = deque(trials)
    pool = Pool(min(workers, len(trials)))
    try:
        while pending or any(s.trial for s in pool.slots):
            for s in pool.slots:
                if s.trial is None and pending:
                    s.trial, s.started = pending.popleft(), time.monotonic()
                    s.conn.send((s.trial, cfg))
            busy = [s for s in pool.slots if s.trial]
            next_deadline = min(s.started + timeout_s for s in busy)
            wait([s.conn for s in busy] + [s.process.sentinel for s in busy],
                 timeout=max(0.0, next_deadline - time.monotonic()))
            for s in busy:
                trial, elapsed = s.trial, time.monotonic() - s.started
                row = None
                if s.conn.poll():
                    try:
                        row = s.conn.recv()
                    except EOFError:
                        pass
                    else:
                        s.trial = None
                if row is None and not s.process.is_alive():
                    row = make_row(trial, "crashed", wall_s=elapsed,
                                   error=f"worker died (exit code {s.process.exitcode})")
                    pool.replace(s)
                elif row is None and elapsed >= timeout_s:
                    row = make_row(trial, "timeout", wall_s=elapsed,
                                   error=f"killed after {timeout_s:g} s")
                    pool.replace(s)
                if row is not None:
                    on_row(row)
    finally:
        pool.close()


BACKENDS = ("local", "ray")


def bench(files: list[str], trials: int, deltas: tuple[int, ...], workers: int | None, seed: int, out: str,
          resume: bool = False, strategies: tuple[str, ...] = ("paper",), timeout_s: float = 3600.0,
          search_path: tuple[str, ...] = (), backend: str = "local", address: str | None = None,
          cpus_per_trial: float = 1.0) -> int:
    """`cpsdsl bench`: plan the trials, skip those DIR already holds, run the rest, report.

    On --resume a trial whose last row is a crash (a worker or node that died) runs again;
    its new row is appended and supersedes the old one.  Rows are written by this process
    alone, as results arrive, whichever backend runs the trials."""
    from ..lang import load
    from ..sim.jitter import apply_jitter

    out_dir = Path(out)
    scenarios = []
    for f in files:
        model = load(f, search_path)
        novelty = model.default_novelty()
        try:
            apply_jitter(model.world(novelty), np.random.default_rng(0))  # a bad clause fails here, not per trial
        except ValueError as e:
            raise InputError(f"{f}: {e}") from None
        if model.name in (s[1] for s in scenarios):
            raise InputError(f"{f}: another file is also scenario `{model.name}` (trials are keyed by its name)")
        scenarios.append((str(f), model.name, novelty))
    planned = plan_trials(scenarios, trials, deltas, seed, strategies)
    out_dir.mkdir(parents=True, exist_ok=True)
    with _lock(out_dir):
        return _run_bench(out_dir, planned, resume, search_path, timeout_s, workers, backend, address, cpus_per_trial)


@contextlib.contextmanager
def _lock(out_dir: Path):
    """DIR/bench.lock holds the pid of the one bench writing DIR (two would append the
    same trials twice); a lock left by a process that no longer runs is taken over."""
    path = out_dir / "bench.lock"
    for _ in range(2):
        try:
            fd = os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            try:
                pid = int(path.read_text().strip() or 0)
            except (OSError, ValueError):
                pid = 0
            if pid and _alive(pid):
                raise InputError(f"{out_dir}: another bench (pid {pid}) is writing this directory") from None
            path.unlink(missing_ok=True)  # stale
            continue
        with os.fdopen(fd, "w") as f:
            f.write(f"{os.getpid()}\n")
        break
    else:
        raise InputError(f"{out_dir}: cannot take {path}")
    try:
        yield
    finally:
        path.unlink(missing_ok=True)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _run_bench(out_dir: Path, planned: list[Trial], resume: bool, search_path, timeout_s, workers, backend, address,
               cpus_per_trial) -> int:
    """The locked part of `bench`: what DIR holds, the trials still to run, running them, the report."""
    from . import report

    rows = load_rows(out_dir, warn=warn)
    if rows and not resume:
        raise InputError(f"{out_dir} already holds {len(rows)} trials: add --resume to continue it, "
                         f"or choose another --out")
    done = {row_key(r): r for r in rows}
    for t in planned:
        r = done.get(t.key)
        if r is not None and r["seed"] != t.seed:
            raise InputError(f"{out_dir} was run with another --seed (trial {t.name} has seed {r['seed']})")
    todo = [t for t in planned if t.key not in done or done[t.key]["status"] == "crashed"]
    rerun = {t.key for t in todo}
    start_files(out_dir, [r for r in latest_rows(rows) if row_key(r) not in rerun])  # the CSV: one row per trial
    cfg = Config(str(out_dir), tuple(search_path))
    counts = dict.fromkeys(STATUSES, 0) | {"solved": 0}
    interrupted = False
    with _progress(len(todo), len(planned) - len(todo)) as (bar, task, console):
        def on_row(row):
            record(out_dir, row)
            counts[row["status"]] += 1
            counts["solved"] += row["solved"]
            console.print(_row_line(row), highlight=False, soft_wrap=True)
            bar.update(task, advance=1, status=f"solved {counts['solved']} · timeout {counts['timeout']} · "
                                               f"crashed {counts['crashed']}")

        previous = signal.signal(signal.SIGTERM, _interrupt)  # `kill`, `timeout`: stop as on Ctrl-C
        try:
            if backend == "ray":
                from .ray_backend import run_batch_ray

                run_batch_ray(todo, cfg, timeout_s, on_row, address=address, cpus_per_trial=cpus_per_trial,
                              log=lambda text: console.print(text, highlight=False))
            else:
                run_batch(todo, cfg, workers or os.cpu_count() or 1, timeout_s, on_row)
        except KeyboardInterrupt:
            interrupted = True
        finally:
            signal.signal(signal.SIGTERM, previous)
    if interrupted:
        print(f"cpsdsl: interrupted; the finished trials are in {out_dir / 'trials.jsonl'}, "
              f"continue with --resume", file=sys.stderr)
        return EXIT_INTERRUPTED
    report.report(out_dir)
    return EXIT_TROUBLE if counts["timeout"] or counts["crashed"] else EXIT_OK


def _interrupt(signum, frame):
    raise KeyboardInterrupt


def _row_line(row: dict) -> str:
    name = run_name(*row_key(row))
    if row["status"] != "ok":
        return f"{name}: {row['status']} ({row['error']})"
    verdict = "solved" if row["solved"] else f"not solved ({row['end']})"
    return (f"{name}: {verdict}, NOE {row['noe']}, TAC {row['tac_sim_s']:.1f} sim s, "
            f"{', '.join(row['success_actions']) or '-'} ({row['wall_s']:.1f} s)")


@contextlib.contextmanager
def _progress(total: int, already: int):
    """A rich progress bar on stderr with elapsed time and ETA; yields (bar, task, console)."""
    from rich.console import Console
    from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn,
                               TimeRemainingColumn)

    console = Console(stderr=True)
    with Progress(TextColumn("[bold]bench"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                  TextColumn("ETA"), TimeRemainingColumn(), TextColumn("{task.fields[status]}"),
                  console=console) as bar:
        if already:
            console.print(f"{already} trials already done; {total} to run")
        yield bar, bar.add_task("bench", total=total, status=""), console
