"""Parallel rollouts within one run (issue 25): `--jobs N` runs an incubation's rollouts -- the
values of an AEP, a probe's, a joint search's or a motion search's next ones -- in N worker
processes.

Each worker holds its own world, built from the same world model and backend options as the
run's, and restores the failure context from bytes (`World.pack` / `World.unpack`: PyBullet's
state ids live in one client).  A worker's rollout is the serial rollout to the last bit (the
restore is exact: tests/test_world_contract.py, tests/test_pool.py), so the pool is a cache of
rollouts keyed by (saved state, action, arguments, settings): the agent starts what it expects
to ask for (`want`: the values in hand, and what the strategy would ask next if they turned out
as most outcomes so far did -- speculation), and asks in the serial order (`get`).  What it asks
for is what the serial loop would run, whatever ran ahead, so every decision, trace record and
learned action is the same for every N; a rollout it never asks for is never read.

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
from . import lessons

DEPTH = 2  # rollouts queued on one worker at once: the next one is there when one ends
STOP_GRACE_S = 5.0  # a worker's time to close its world after its pipe closes, before it is killed


@dataclass(frozen=True)
class Rollout:
    """One action executed in a world: the atoms before it (after the restore), the skill's
    result, the atoms after (empty when the world diverged), the scores of the atoms asked for,
    and what perception reported of its arguments before and after it (`lessons.look`: a lesson's
    evidence, and where a learned fluent is judged)."""

    before: frozenset
    result: SkillResult
    after: frozenset
    diverged: bool
    scores: dict
    looks: dict
    looks_after: dict = field(default_factory=dict)


def rollout(world, action, args: tuple[str, ...], settings: dict, facts=frozenset(), before=frozenset()) -> Rollout:
    """Execute `action(args)` with `settings` from the world's current state, then observe it
    (latch memory included) and score `facts` on it, as the serial loop does."""
    looks = lessons.look(world, args)
    result = world.execute(action, args, settings)
    try:
        after = world.observe()
    except WorldDiverged as e:  # nothing can be observed, let alone concluded
        return Rollout(before, SkillResult(False, result.sim_s, str(e)), frozenset(), True, {}, looks)
    return Rollout(before, result, after, False, world.scores(facts) if facts else {}, looks, lessons.look(world, args))


@dataclass(frozen=True)
class Call:
    """A rollout asked of the pool: the base action, its base arguments, the settings, what to score."""

    action: object
    args: tuple[str, ...]
    settings: dict
    facts: frozenset = frozenset()

    @property
    def key(self) -> tuple:
        """What the rollout is a function of, besides the state it starts from."""
        return self.action.name, self.args, tuple(sorted(self.settings.items())), self.facts


@dataclass
class _Worker:
    process: object
    conn: object
    contexts: set = field(default_factory=set)  # context keys it holds
    queued: int = 0


class PoolError(RuntimeError):
    """A worker failed (its traceback) or died."""


class Rollouts:
    """`jobs` worker processes, each with a world of `model` from `backend` with `options`, and
    what they ran: rollouts keyed by (saved state, `Call.key`), so a rollout started ahead of
    the serial order (`want`) is there when the serial loop asks for it (`get`), and one it
    never asks for is simply never read."""

    def __init__(self, jobs: int, backend: str, model, options: dict):
        ctx = mp.get_context("spawn")
        self.workers = []
        self._keys: dict[int, tuple[int, object]] = {}  # id(token) -> (context key, token)
        self._packed: dict[int, bytes] = {}  # context key -> the token packed
        self._numbers = itertools.count()
        self._pending: list = []  # (context key, call) not sent yet, the next needed first
        self._asked: set = set()  # (context key, call key) pending or running
        self._done: dict = {}  # (context key, call key) -> ("done", Rollout) | ("error", text)
        self.started = self.read = 0  # rollouts sent to a worker, and those of them the loop read
        self._read: set = set()  # keys read (a value asked twice from one state is run once)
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

    def free(self) -> int:
        """Rollouts that could start now without waiting behind others."""
        return len(self.workers) * DEPTH - sum(w.queued for w in self.workers) - len(self._pending)

    def want(self, world, token, call: Call) -> bool:
        """Start `call` from the saved state `token` of `world` (packed once per token) unless it
        ran or runs already; whether it was new."""
        key = (self._key(world, token), call.key)
        if key in self._asked or key in self._done:
            return False
        self._asked.add(key)
        self._pending.append((key[0], call))
        self._dispatch()
        return True

    def get(self, world, token, call: Call) -> Rollout:
        """The rollout of `call` from `token`, started now (before everything ahead) if it was not."""
        key = (self._key(world, token), call.key)
        if key not in self._done:
            if key not in self._asked:
                self.want(world, token, call)
            queued = [i for i, (c, other) in enumerate(self._pending) if (c, other.key) == key]
            if queued:
                self._pending.insert(0, self._pending.pop(queued[0]))
                self._dispatch()
        while key not in self._done:
            self._receive()
        kind, value = self._done[key]
        if key not in self._read:
            self._read.add(key)
            self.read += 1
        if kind == "error":
            raise PoolError(f"a rollout worker failed:\n{value}")
        return value

    def forget(self, token) -> None:
        """The agent discarded `token`: its rollouts go, and the workers free their copy of it."""
        entry = self._keys.pop(id(token), None)
        if entry is None:
            return
        ckey = entry[0]
        del self._packed[ckey]
        self._pending = [(c, call) for c, call in self._pending if c != ckey]
        self._done = {k: v for k, v in self._done.items() if k[0] != ckey}
        self._asked = {k for k in self._asked if k[0] != ckey}
        self._read = {k for k in self._read if k[0] != ckey}
        for w in self.workers:
            if ckey in w.contexts:
                w.contexts.discard(ckey)
                self._send(w, ("forget", ckey))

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
        except OSError:
            raise PoolError(f"a rollout worker died (exit code {w.process.exitcode})") from None

    def _dispatch(self) -> None:
        for w in sorted(self.workers, key=lambda w: w.queued):
            while self._pending and w.queued < DEPTH:
                ckey, call = self._pending.pop(0)
                if ckey not in w.contexts:
                    self._send(w, ("context", ckey, self._packed[ckey]))
                    w.contexts.add(ckey)
                self._send(w, ("run", ckey, call))
                w.queued += 1
                self.started += 1

    def _receive(self) -> None:
        """Wait for any worker's next result and file it."""
        busy = [w for w in self.workers if w.queued]
        if not busy:
            raise PoolError("a rollout was asked for that no worker runs")
        ready = wait([w.conn for w in busy] + [w.process.sentinel for w in busy])
        for w in busy:
            if w.conn in ready or w.conn.poll():
                try:
                    kind, ckey, call_key, value = w.conn.recv()
                except EOFError:
                    raise PoolError(f"a rollout worker died (exit code {w.process.exitcode})") from None
                w.queued -= 1
                self._asked.discard((ckey, call_key))
                if ckey in self._packed:  # not forgotten meanwhile
                    self._done[(ckey, call_key)] = (kind, value)
            elif w.process.sentinel in ready:
                raise PoolError(f"a rollout worker died (exit code {w.process.exitcode})")
        self._dispatch()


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
                _, ckey, call = message
                try:
                    world.restore(tokens[ckey])
                    reply = ("done", ckey, call.key,
                             rollout(world, call.action, call.args, call.settings, call.facts, world.observe()))
                except Exception:
                    reply = ("error", ckey, call.key, traceback.format_exc())
                conn.send(reply)
    except (EOFError, OSError):  # the run closed the pipe (it ended, or stopped mid-batch): done
        return
    finally:
        world.close()


def _stop(signum, frame):
    """SIGTERM: end as the pipe's end does, closing the world (and any state folder) on the way."""
    raise SystemExit(1)
