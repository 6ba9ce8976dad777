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
import multiprocessing as mp
import os
import shutil
import signal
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

from ..diagnostics import terminate
from .rows import make_row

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


def run_name(scenario: str, strategy: str, delta: int, index: int) -> str:
    """The trial's run directory under DIR/runs/, and its name in messages."""
    return f"{scenario}-{strategy}-d{delta}-t{index}"


@dataclass(frozen=True)
class Config:
    """What every trial of a batch shares: where it writes, where `use`d modules are, the
    world backend (`cpsdsl.world.BACKENDS`) and its rules file, and agent options beyond
    the trial's own seed, strategy and Δn (e.g. grid, accept, sigma, planner)."""

    out: str
    search_path: tuple[str, ...] = ()
    world: str = "pybullet"
    rules: str | None = None  # symbolic backend: a rules file
    options: tuple[tuple[str, object], ...] = ()

    def settings(self) -> dict:
        """What DIR/bench.json records, so that --resume continues the same experiment."""
        return {"world": self.world, "rules": self.rules, "options": dict(self.options)}


def plan_trials(scenarios: list[tuple[str, str, str | None]], trials: int, deltas: tuple[int, ...],
                seed: int, strategies: tuple[str, ...] = ("paper",)) -> list[Trial]:
    """Every trial of (file, scenario, novelty) x strategy x Δn x index, ordered index-major
    so an interrupted batch has covered every cell about equally.  The seeds do not
    depend on the strategy: strategies are compared on the same trials (paired)."""
    return [Trial(file, name, novelty, d, i, *trial_seeds(seed, name, d, i), strategy)
            for i in range(trials) for file, name, novelty in scenarios for strategy in strategies for d in deltas]


# ---- one trial, in a worker process ----------------------------------------------------------------

_models: dict = {}
_rules: dict = {}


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
            opts = Options(seed=trial.seed, strategy=trial.strategy, delta=trial.delta, **dict(cfg.options))
            summary = run_scenario(model, trial.novelty, opts, run_dir, jitter_seed=trial.jitter_seed,
                                   backend=cfg.world, world_options=_world_options(cfg))
            return make_row(trial, "ok", summary)
        except Exception as e:
            traceback.print_exc(file=log)
            return make_row(trial, "crashed", error=f"{type(e).__name__}: {e}",
                            wall_s=time.perf_counter() - start)


def _world_options(cfg: Config) -> dict:
    if cfg.rules is None:
        return {}
    if cfg.rules not in _rules:
        from ..symbolic.rules import load_rules

        _rules[cfg.rules] = load_rules(Path(cfg.rules))
    return {"rules": _rules[cfg.rules], "rules_file": Path(cfg.rules).name}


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
    """Run the trials the parent sends until it closes the pipe; die with the parent.  SIGTERM
    (the parent stopping it) ends a trial as Ctrl-C does, so its temporary folders go with it."""
    parent = mp.parent_process()
    threading.Thread(target=lambda: (wait([parent.sentinel]), os._exit(1)), daemon=True).start()
    signal.signal(signal.SIGTERM, _stop_trial)
    if signal.getsignal(signal.SIGINT) is not signal.SIG_IGN:  # a background job's stays ignored
        signal.signal(signal.SIGINT, _stop_trial)
    try:
        while True:
            try:
                trial, cfg = conn.recv()
            except EOFError:
                return
            conn.send(run_trial(trial, cfg))
    except KeyboardInterrupt:  # Ctrl-C reaches the whole process group; the parent reports it
        return


def _stop_trial(signum, frame):
    """Ctrl-C or SIGTERM: end the trial as on Ctrl-C, once; a second signal (the parent's SIGTERM
    after a Ctrl-C that reached the whole group) must not cut its cleanup short."""
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if signum == signal.SIGTERM:
        terminate(signum, frame)
    raise KeyboardInterrupt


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
        _stop(slot.process)
        slot.conn.close()
        self.slots[self.slots.index(slot)] = self._spawn()

    def close(self) -> None:
        for s in self.slots:
            s.conn.close()  # an idle worker reads the end of its pipe and returns
            if s.trial is not None:
                _stop(s.process)
            s.process.join(timeout=STOP_GRACE_S)
            if s.process.is_alive():
                s.process.kill()


STOP_GRACE_S = 5.0  # a stopped worker's time to end its trial as on Ctrl-C before it is killed


def _stop(process) -> None:
    """SIGTERM, then SIGKILL if the worker has not ended within STOP_GRACE_S (stuck in C code)."""
    process.terminate()
    process.join(timeout=STOP_GRACE_S)
    if process.is_alive():
        process.kill()
        process.join()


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
