"""Parallel rollouts within one run (issue 25): `--jobs N` evaluates a batch of independent
rollouts -- the values of one AEP, a motion search's generation -- in N worker processes.

Each worker holds its own world, built from the same world model and backend options as the
run's, and restores the failure context from bytes (`World.pack` / `World.unpack`: PyBullet's
state ids live in one client).  A worker's rollout is the serial rollout to the last bit (the
restore is exact, `tests/test_pool.py`), so the agent consumes the results in the order the
serial loop would run them and every decision, trace record and learned action is the same for
every N.  A batch runs ahead of that order (speculation); what the run never consumes (a budget
spent midway) is dropped by its batch number, never seen by the agent.

`rollout` is the one place a variant touches a world, in the run's process (`--jobs 1`, a
look-ahead's replay) and in a worker alike.  Workers start with the run ('spawn': a fresh
interpreter, no forked PyBullet client), die with it (a thread watches the parent), ignore
Ctrl-C (it reaches the whole process group; the run stops them) and leave no files: a state
passes through a temporary folder only while it is packed or unpacked.
"""

from __future__ import annotations

import itertools
import multiprocessing as mp
import os
import signal
import threading
import traceback
from dataclasses import dataclass, field
from multiprocessing.connection import wait

from ..ground import WorldDiverged
from ..world import SkillResult, backend_class

DEPTH = 2  # rollouts queued on one worker at once: the next one is there when one ends
STOP_GRACE_S = 5.0  # a worker's time to close its world after its pipe closes, before it is killed


@dataclass(frozen=True)
class Rollout:
    """One action executed in a world: the atoms before it (after the restore), the skill's
    result, the atoms after (empty when the world diverged) and the scores of the atoms asked for."""

    before: frozenset
    result: SkillResult
    after: frozenset
    diverged: bool
    scores: dict


def rollout(world, action, args: tuple[str, ...], settings: dict, facts=frozenset(), before=frozenset()) -> Rollout:
    """Execute `action(args)` with `settings` from the world's current state, then observe it
    (latch memory included) and score `facts` on it, as the serial loop does."""
    result = world.execute(action, args, settings)
    try:
        after = world.observe()
    except WorldDiverged as e:  # nothing can be observed, let alone concluded
        return Rollout(before, SkillResult(False, result.sim_s, str(e)), frozenset(), True, {})
    return Rollout(before, result, after, False, world.scores(facts) if facts else {})


@dataclass(frozen=True)
class Call:
    """A rollout asked of the pool: the base action, its base arguments, the settings, what to score."""

    action: object
    args: tuple[str, ...]
    settings: dict
    facts: frozenset = frozenset()


@dataclass
class _Worker:
    process: object
    conn: object
    contexts: set = field(default_factory=set)  # context keys it holds
    queued: int = 0


class PoolError(RuntimeError):
    """A worker failed (its traceback) or died."""


class Rollouts:
    """`jobs` worker processes, each with a world of `model` from `backend` with `options`."""

    def __init__(self, jobs: int, backend: str, model, options: dict):
        ctx = mp.get_context("spawn")
        self.workers = []
        self._keys: dict[int, tuple[int, object]] = {}  # id(token) -> (key, token)
        self._packed: dict[int, bytes] = {}  # key -> the token packed
        self._numbers = itertools.count()
        self._batch = 0
        self._pending: list = []  # (batch, index, key, call) not yet sent
        self._results: dict[int, tuple] = {}  # index -> ("done", rollout) | ("error", text) of the batch
        try:
            for _ in range(jobs):
                parent, child = ctx.Pipe()
                proc = ctx.Process(target=_serve, args=(child, backend, model, options), daemon=True)
                proc.start()
                child.close()
                self.workers.append(_Worker(proc, parent))
        except BaseException:
            self.close()
            raise

    def batch(self, world, token, calls: list[Call]) -> "Batch":
        """Start `calls` from the saved state `token` of `world` (packed once per token); the
        results are read in order with `Batch.get`.  A new batch drops what an earlier one
        left unread."""
        self._batch += 1
        self._pending = []
        self._results = {}
        key = self._key(world, token)
        self._pending = [(self._batch, i, key, call) for i, call in enumerate(calls)]
        self._dispatch()
        return Batch(self, self._batch)

    def forget(self, token) -> None:
        """The agent discarded `token`: the workers free their copy of it."""
        entry = self._keys.pop(id(token), None)
        if entry is None:
            return
        del self._packed[entry[0]]
        for w in self.workers:
            if entry[0] in w.contexts:
                w.contexts.discard(entry[0])
                self._send(w, ("forget", entry[0]))

    def close(self) -> None:
        """Close every pipe (a worker reads its end and returns), then wait, then kill."""
        for w in self.workers:
            w.conn.close()
        for w in self.workers:
            w.process.join(timeout=STOP_GRACE_S)
            if w.process.is_alive():
                w.process.kill()
                w.process.join()
        self.workers = []

    # ---- inside ------------------------------------------------------------------------------
    def _key(self, world, token) -> int:
        entry = self._keys.get(id(token))
        if entry is None or entry[1] is not token:
            entry = (next(self._numbers), token)
            self._keys[id(token)] = entry
            self._packed[entry[0]] = world.pack(token)
        return entry[0]

    def _send(self, w: _Worker, message) -> None:
        try:
            w.conn.send(message)
        except (BrokenPipeError, OSError):
            raise PoolError(f"a rollout worker died (exit code {w.process.exitcode})") from None

    def _dispatch(self) -> None:
        for w in self.workers:
            while self._pending and w.queued < DEPTH:
                batch, i, key, call = self._pending.pop(0)
                if key not in w.contexts:
                    self._send(w, ("context", key, self._packed[key]))
                    w.contexts.add(key)
                self._send(w, ("run", batch, i, key, call))
                w.queued += 1

    def _get(self, batch: int, index: int) -> Rollout:
        if batch != self._batch:
            raise PoolError("a batch was read after a later one started")
        while index not in self._results:
            busy = [w for w in self.workers if w.queued]
            if not busy:
                raise PoolError(f"rollout {index} was never started")
            ready = wait([w.conn for w in busy] + [w.process.sentinel for w in busy])
            for w in busy:
                if w.conn in ready or w.conn.poll():
                    try:
                        kind, b, i, value = w.conn.recv()
                    except EOFError:
                        raise PoolError(f"a rollout worker died (exit code {w.process.exitcode})") from None
                    w.queued -= 1
                    if b == self._batch:
                        self._results[i] = (kind, value)
                elif w.process.sentinel in ready:
                    raise PoolError(f"a rollout worker died (exit code {w.process.exitcode})")
            self._dispatch()
        kind, value = self._results.pop(index)
        if kind == "error":
            raise PoolError(f"a rollout worker failed:\n{value}")
        return value


@dataclass(frozen=True)
class Batch:
    """The results of one batch, read in order."""

    pool: Rollouts
    number: int

    def get(self, index: int) -> Rollout:
        return self.pool._get(self.number, index)


def _serve(conn, backend: str, model, options: dict) -> None:
    """A worker: build the world, then run what the parent sends until it closes the pipe."""
    parent = mp.parent_process()
    threading.Thread(target=lambda: (wait([parent.sentinel]), os._exit(1)), daemon=True).start()
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the run's to handle; it closes the pipes
    signal.signal(signal.SIGTERM, _stop)
    world = backend_class(backend)(model, **options)
    tokens = {}
    try:
        while True:
            message = conn.recv()
            if message[0] == "context":
                tokens[message[1]] = world.unpack(message[2])
            elif message[0] == "forget":
                world.discard(tokens.pop(message[1]))
            else:
                _, batch, index, key, call = message
                try:
                    world.restore(tokens[key])
                    reply = ("done", batch, index,
                             rollout(world, call.action, call.args, call.settings, call.facts, world.observe()))
                except Exception:
                    reply = ("error", batch, index, traceback.format_exc())
                conn.send(reply)
    except (EOFError, OSError):  # the run closed the pipe (it ended, or stopped mid-batch): done
        return
    finally:
        world.close()


def _stop(signum, frame):
    """SIGTERM: end as the pipe's end does, closing the world (and any state folder) on the way."""
    raise SystemExit(1)
