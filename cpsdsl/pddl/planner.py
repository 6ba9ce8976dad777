"""The planners, behind one registry: PDDL in, a checked plan (or a clear error) out.

`PLANNERS` maps a planner name's prefix to the function that resolves the rest
of the name into a `Planner`:

  fd:CONFIG   Fast Downward from the `up-fast-downward` wheel, run as a subprocess
              in a scratch directory (its translator forked from a warm server,
              `WarmTranslator`); CONFIG is an alias (`lama-first`,
              `seq-opt-lmcut`) or a search string (`astar(lmcut())`, the default)
  up:ENGINE   a oneshot engine of Unified Planning (`up:fast-downward-opt`,
              `up:pyperplan`), when `pip install 'cpsdsl[planners]'` installed it

Every plan goes through `check_plan` before anyone acts on it, and, asked to,
through Unified Planning's plan validator (`validate_plan`).  What goes through UP and what
does not, and why, is in docs/planners.md ("What Unified Planning does here").  Errors are named so callers can tell "no plan
exists" from "the planner ran out of time" from "the planner is not installed".
No other module knows a planner: the agent, the CLI and the bench name one.
"""

from __future__ import annotations

import atexit
import contextlib
import hashlib
import importlib.util
import json
import math
import os
import re
import select
import signal
import subprocess
import sys
import tempfile
import threading
import time
import warnings
from collections import OrderedDict
from dataclasses import dataclass, replace
from functools import lru_cache
from pathlib import Path
from typing import Callable

from . import ir

DEFAULT_SEARCH = "astar(lmcut())"  # optimal, respects action costs; the scenarios are small
DEFAULT_PLANNER = "fd:" + DEFAULT_SEARCH
DEFAULT_TIMEOUT_S = 60.0
EXTRA = "pip install 'cpsdsl[planners]'"  # Unified Planning (its engines, its plan validator), pyperplan

# Fast Downward driver exit codes (driver/returncodes.py of Fast Downward)
_PLAN_FOUND = {0, 1, 2, 3}  # 1-3: found, then ran out of memory or time looking for a better one
_UNSOLVABLE = {10, 11, 12}
_OUT_OF_TIME = {21, 23}
_OUT_OF_MEMORY = {20, 22, 24}

# Fast Downward searches known to return cost-optimal plans: A* on an admissible heuristic
_OPTIMAL_SEARCH = re.compile(r"astar\((blind|lmcut|hmax|ipdb|cegar|merge_and_shrink|operatorcounting|cpdbs|zopdbs|"
                             r"pdb|hm)\(")


class PlannerError(Exception):
    """The planner could not produce a plan; `kind` says why."""

    def __init__(self, kind: str, message: str):
        super().__init__(message)
        # "unsolvable" | "timeout" | "error" | "invalid" (the validator rejects the plan), and before any
        # planning: "missing" (not installed) | "unknown" (no such planner) | "unsupported"
        self.kind = kind


@dataclass(frozen=True)
class Step:
    name: str
    args: tuple[str, ...]

    def __str__(self) -> str:
        return f"{self.name}({', '.join(self.args)})"


@dataclass(frozen=True)
class Plan:
    steps: tuple[Step, ...]
    cost: float
    wall_s: float

    def text(self) -> str:
        """The plan as planners write it and validators read it: `(action arg ...)` lines, then `; cost = N`."""
        lines = ["(" + " ".join((s.name, *s.args)) + ")" for s in self.steps]
        return "\n".join(lines + [f"; cost = {ir.number(self.cost)}"]) + "\n"


MEMO_SIZE = 256  # (planner, domain, problem) answers kept per process: a run's episodes, a worker's trials
_MEMO: "OrderedDict[tuple[str, bytes, bytes], Plan | PlannerError]" = OrderedDict()


@dataclass(frozen=True)
class Planner:
    """A resolved planner name: what runs it, and what its plans are worth to the agent."""

    name: str  # as given, e.g. "fd:lama-first"
    config: str  # the part after the prefix
    run: Callable[[str, str, str, float], Plan]  # (domain text, problem text, config, timeout_s)
    costs: bool  # reads :action-costs
    optimal: bool  # returns cost-optimal plans

    def solve(self, domain: ir.DomainIR, problem: ir.ProblemIR, timeout_s: float = DEFAULT_TIMEOUT_S,
              validate: bool = False) -> Plan:
        """Plan `problem` in `domain`; the plan is checked against both (and by UP's validator if `validate`).

        Plans are memoised by the planner and the two texts (`MEMO_SIZE` per process): the
        planners are deterministic, and a run asks the same question again in every episode
        whose knowledge did not change, as a bench's trials of one scenario do.  A memoised
        answer took no planning time (`wall_s` 0); a timeout is not remembered."""
        from .render import render_domain, render_problem

        domain_text, problem_text = render_domain(domain), render_problem(problem)
        key = (self.name, hashlib.sha256(domain_text.encode()).digest(), hashlib.sha256(problem_text.encode()).digest())
        known = _MEMO.get(key)
        if known is None:
            try:
                known = check_plan(self.run(domain_text, problem_text, self.config, timeout_s), domain, problem)
            except PlannerError as e:
                if e.kind != "unsolvable":
                    raise
                known = e
            _MEMO[key] = known
            while len(_MEMO) > MEMO_SIZE:
                _MEMO.popitem(last=False)
        else:
            _MEMO.move_to_end(key)
            known = known if isinstance(known, PlannerError) else replace(known, wall_s=0.0)
        if isinstance(known, PlannerError):
            raise PlannerError(known.kind, str(known))
        if validate:
            validate_plan(domain_text, problem_text, known)
        return known

    def warning(self, lessons: bool = True) -> str | None:
        """Why the agent may do worse with this planner, or None.  `lessons`: the run writes its
        knowledge as learned preconditions (cps/lessons.py), which any planner follows once loaded
        with --knowledge; within the run that finds a variant, only its cost prefers it."""
        if self.optimal:
            return None
        head = (f"{self.name} is not known to return cost-optimal plans: a learned variant is preferred over its "
                f"failing parent only by its cost (1, every other action 10)")
        if lessons:
            return f"{head} within the run that finds it; its lessons, written as preconditions, are followed with --knowledge"
        return f"{head}, in this run and in its knowledge (--knowledge-form costs writes no lessons)"

    def probe(self) -> None:
        """Solve a one-step task, so that a planner that cannot run at all (a typo in a search
        string, an engine without its solver) is refused before a run starts."""
        try:
            self.run(_PROBE_DOMAIN, _PROBE_PROBLEM, self.config, DEFAULT_TIMEOUT_S)
        except PlannerError as e:
            kind = "missing" if e.kind == "missing" else "unsupported"
            raise PlannerError(kind, f"{self.name} does not run: {e}") from None


_PROBE_DOMAIN = ("(define (domain cpsdsl-probe) (:requirements :strips) (:predicates (done))\n"
                 "  (:action finish :parameters () :precondition (and) :effect (done)))\n")
_PROBE_PROBLEM = "(define (problem probe) (:domain cpsdsl-probe) (:objects) (:init) (:goal (done)))\n"


def resolve(name: str, costs: bool = False) -> Planner:
    """The planner `name` names, installed (`probe` shows that it runs); `costs`: it must read
    action costs (the agent plans with them).  PlannerError 'unknown', 'missing' or 'unsupported'."""
    prefix, config = split_name(name)
    p = PLANNERS[prefix](name, config)
    if costs and not p.costs:
        raise PlannerError("unsupported", f"{name} does not read action costs, and the agent plans with them (a "
                                          f"variant that worked costs 1, every other action 10): choose one that "
                                          f"does, e.g. {DEFAULT_PLANNER} or up:fast-downward-opt")
    return p


def split_name(name: str) -> tuple[str, str]:
    """(prefix, config) of a planner name, without looking for the planner: PlannerError
    'unknown' if it names none of PLANNERS (`Options` checks a name with this alone)."""
    prefix, sep, config = name.partition(":")
    if not sep or prefix not in PLANNERS or not config.strip():
        raise PlannerError("unknown", f"unknown planner `{name}`: name one as fd:ALIAS, fd:SEARCH or up:ENGINE "
                                      f"(e.g. {DEFAULT_PLANNER}, fd:seq-opt-lmcut, up:fast-downward-opt)")
    return prefix, config.strip()


# ---- Fast Downward ------------------------------------------------------------------------------

def fast_downward_script() -> Path:
    """Where the installed up-fast-downward wheel put Fast Downward's driver, `fast-downward.py`.

    The wheel has no public function that returns it (its UP engine class builds the command
    in a private method, and importing the package needs unified-planning), so the driver
    is found in the installation's own file list, wherever the package lives."""
    import importlib.metadata  # here, not at the top: 50 ms every `cpsdsl` command would pay

    try:
        dist = importlib.metadata.distribution("up-fast-downward")
    except importlib.metadata.PackageNotFoundError:
        raise PlannerError("missing", "Fast Downward is not installed: pip install up-fast-downward") from None
    drivers = sorted((f for f in dist.files or () if f.name == "fast-downward.py"), key=lambda f: len(f.parts))
    script = Path(str(dist.locate_file(drivers[0]))) if drivers else None
    if script is None or not script.is_file():
        raise PlannerError("missing", f"Fast Downward's driver fast-downward.py is missing from the up-fast-downward "
                                      f"installation in {dist.locate_file('')}: pip install --force-reinstall "
                                      f"up-fast-downward")
    return script


@lru_cache(maxsize=1)
def fast_downward_aliases() -> tuple[str, ...]:
    """The aliases the installed Fast Downward knows (`fast-downward.py --show-aliases`)."""
    proc = subprocess.run([sys.executable, str(fast_downward_script()), "--show-aliases"], capture_output=True,
                          text=True, timeout=DEFAULT_TIMEOUT_S)
    return tuple(sorted(proc.stdout.split()))


def _fd_planner(name: str, config: str) -> Planner:
    build = _components(fast_downward_script())  # installed at all
    if build is not None and _warm():
        _WARM.start(build)  # its imports overlap the caller's own start (a run's scene loading)
    if "(" not in config and config not in fast_downward_aliases():
        raise PlannerError("unknown", f"{name}: Fast Downward has no alias `{config}` (it has: "
                                      f"{', '.join(fast_downward_aliases())}; or give a search string, e.g. "
                                      f"{DEFAULT_PLANNER})")
    optimal = config.startswith("seq-opt-") or bool(_OPTIMAL_SEARCH.match(config))
    return Planner(name, config, plan, costs=True, optimal=optimal)


_STEP = re.compile(r"\(\s*([a-z][a-z0-9_\-]*)((?:\s+[a-z][a-z0-9_\-]*)*)\s*\)")
_COST = re.compile(r";\s*cost\s*=\s*([0-9]+(?:\.[0-9]+)?)\b.*")
_COST_WORD = re.compile(r";\s*cost\b")  # a cost line that is not `; cost = N` is no comment


def parse_plan(text: str) -> tuple[tuple[Step, ...], float]:
    """Steps and cost of a `sas_plan` file: `(name a b)` lines and a `; cost = N` comment.

    Anything else is the planner misbehaving, not a plan to act on:
    PlannerError('error') naming the line, never a half-read plan."""
    steps, cost = [], 0.0
    for n, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip().lower()
        step, total = _STEP.fullmatch(line), _COST.fullmatch(line)
        if step:
            steps.append(Step(step.group(1), tuple(step.group(2).split())))
        elif total:
            cost = float(total.group(1))
        elif line and (not line.startswith(";") or _COST_WORD.match(line)):
            raise PlannerError("error", f"the planner's plan is malformed at line {n}: {raw.strip()[:80]!r}")
    return tuple(steps), cost


def check_plan(p: Plan, domain: ir.DomainIR, problem: ir.ProblemIR) -> Plan:
    """`p` if every step is an action of `domain`, with its arity, on objects the problem
    declares; PlannerError('error') otherwise, so a bad plan is never executed."""
    arity = {a.name: len(a.params) for a in domain.actions}
    objects = {name for name, _ in problem.objects} | {name for name, _ in domain.constants}
    for i, step in enumerate(p.steps, start=1):
        if step.name not in arity:
            raise PlannerError("error", f"step {i} of the planner's plan is `{step}`: the domain has no action `{step.name}`")
        if len(step.args) != arity[step.name]:
            raise PlannerError("error", f"step {i} of the planner's plan is `{step}`: `{step.name}` takes "
                                        f"{arity[step.name]} argument(s), not {len(step.args)}")
        unknown = [a for a in step.args if a not in objects]
        if unknown:
            raise PlannerError("error", f"step {i} of the planner's plan is `{step}`: no object `{unknown[0]}`")
    return p


def plan(domain: str, problem: str, search: str = DEFAULT_SEARCH, timeout_s: float = DEFAULT_TIMEOUT_S) -> Plan:
    """Solve `problem` in `domain` (PDDL texts) with Fast Downward; `search` is a search
    string or an alias.  An anytime alias (lama, seq-sat-*) may write several plans: the
    last is the cheapest."""
    script = fast_downward_script()
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="cpsdsl-fd-") as tmp:
        d, p = Path(tmp, "domain.pddl"), Path(tmp, "problem.pddl")
        d.write_text(domain)
        p.write_text(problem)
        build = _components(script) if "(" in search else None
        try:  # an alias (a portfolio, an anytime search), or a build laid out otherwise: the driver
            proc = (_run(_driver_command(script, d, p, search, timeout_s), tmp, timeout_s) if build is None
                    else _translate_and_search(build, str(d), str(p), search, tmp, timeout_s))
        except subprocess.TimeoutExpired:
            raise PlannerError("timeout", f"Fast Downward found no plan within {timeout_s:g} s") from None
        wall = time.perf_counter() - start
        plans = sorted(Path(tmp).glob("sas_plan*"), key=lambda f: (len(f.name), f.name))
        if proc.returncode in _UNSOLVABLE:
            raise PlannerError("unsolvable", "the problem has no plan in this domain")
        if proc.returncode in _OUT_OF_TIME:
            raise PlannerError("timeout", "Fast Downward ran out of time")
        if proc.returncode in _OUT_OF_MEMORY:
            raise PlannerError("error", "Fast Downward ran out of memory")
        if proc.returncode not in _PLAN_FOUND or not plans:
            raise PlannerError("error", f"Fast Downward failed (exit {proc.returncode}): {_fd_reason(proc)}")
        steps, cost = parse_plan(plans[-1].read_text())
    return Plan(steps, cost, wall)


def _driver_command(script: Path, domain: Path, problem: Path, search: str, timeout_s: float) -> list[str]:
    """Fast Downward's driver on the two files, for a search string or an alias (a portfolio
    needs a time limit to divide among its searches)."""
    if "(" in search:
        return [sys.executable, str(script), "--plan-file", "sas_plan", str(domain), str(problem), "--search", search]
    return [sys.executable, str(script), "--alias", search, "--overall-time-limit",
            f"{max(1, math.ceil(timeout_s))}s", "--plan-file", "sas_plan", str(domain), str(problem)]


def _components(script: Path) -> Path | None:
    """The folder of Fast Downward's translator package and search binary beside its driver
    (the wheel's release build), or None if they are not laid out as the driver finds them."""
    build = script.parent / "builds" / "release" / "bin"
    return build if (build / "downward").is_file() and (build / "fast_downward" / "translate").is_dir() else None


def _translate_and_search(build: Path, domain: str, problem: str, search: str, cwd: str,
                          timeout_s: float) -> subprocess.CompletedProcess:
    """Fast Downward's two components run as its driver runs them for one search string (the
    translator on the PDDL, then the search on its `output.sas`), without the driver: the driver
    is a Python process of its own, and each Python start in this environment reads every
    installed package's path hooks (measured 0.2 s a start on the shared machine), so a plan
    took three starts where it needs one, and the translator's needs no site-packages (`-S`).
    Same programs, same inputs: the same plan.  The exit code is the driver's: the
    translator's if it failed, else the search's."""
    deadline = time.monotonic() + timeout_s
    translated = _translate(build, [domain, problem], cwd, timeout_s)
    if translated.returncode != 0:
        code = 30 if translated.returncode == 1 else translated.returncode  # the driver's TRANSLATE_CRITICAL_ERROR
        return subprocess.CompletedProcess(translated.args, code, translated.stdout, translated.stderr)
    left = deadline - time.monotonic()
    if left <= 0:
        raise subprocess.TimeoutExpired(translated.args, timeout_s)
    with open(Path(cwd, "output.sas")) as sas:
        return _run([str(build / "downward"), "--search", search, "--internal-plan-file", "sas_plan"], cwd, left,
                    stdin=sas)


def _translate(build: Path, args: list[str], cwd: str, timeout_s: float) -> subprocess.CompletedProcess:
    """`python -S -m fast_downward.translate ARGS` in `cwd`: a child of the warm translator
    (`WarmTranslator`) where this platform can fork, else that command as a process of its own.
    Either gives the same exit code, stdout, stderr and `output.sas` (tests/test_warm_translator.py)."""
    cmd = [sys.executable, "-S", "-m", "fast_downward.translate", *args]
    if _warm():
        return _WARM.run(build, cmd, args, cwd, timeout_s)
    return _translate_alone(build, cmd, cwd, timeout_s)


def _translate_alone(build: Path, cmd: list[str], cwd: str, timeout_s: float) -> subprocess.CompletedProcess:
    """The translator as a process of its own (no fork here, or the warm server gone)."""
    return _run(cmd, cwd, timeout_s, env={**os.environ, "PYTHONPATH": str(build)})


WARM = True  # translate in a child of the warm translator (tests turn it off to compare with a process)


def _warm() -> bool:
    return WARM and hasattr(os, "fork")


class WarmTranslator:
    """One long-lived `translate_server.py` per process, started at the first plan, that has
    imported Fast Downward's translator and forks a child per translation (that file says how).

    It saves the translator's Python start and imports on every plan and keeps what a process of
    its own guarantees: nothing carried from one task to the next, a timeout (or Ctrl-C) kills
    that translation only, and the server dies with this process (it reads its requests from
    this process's pipe and ends when the pipe does; a fork of this process, e.g. a worker,
    closes its copy and starts a server of its own).  A server that died is started again."""

    def __init__(self) -> None:
        self._proc: subprocess.Popen | None = None
        self._build: Path | None = None
        self._lock = threading.Lock()
        if hasattr(os, "register_at_fork"):  # where there is no fork, there is no server (`_translate`)
            os.register_at_fork(after_in_child=self._forget)

    def start(self, build: Path) -> None:
        """Start the server now if it is not running (it imports the translator while the caller works)."""
        with self._lock:
            self._server(build)

    def run(self, build: Path, cmd: list[str], args: list[str], cwd: str,
            timeout_s: float) -> subprocess.CompletedProcess:
        with self._lock:
            proc = self._server(build)
            assert proc.stdin is not None and proc.stdout is not None
            try:
                proc.stdin.write(json.dumps({"cwd": cwd, "argv": args}).encode() + b"\n")  # unbuffered: one write
                pid = int(self._answer(proc, "pid", time.monotonic() + DEFAULT_TIMEOUT_S))
            except (OSError, ValueError, subprocess.TimeoutExpired):  # the server died: translate without it
                self.close()
                return _translate_alone(build, cmd, cwd, timeout_s)
            try:
                code = int(self._answer(proc, "exit", time.monotonic() + timeout_s))
            except BaseException:
                with contextlib.suppress(ProcessLookupError):
                    os.kill(pid, signal.SIGKILL)
                try:  # the server reaps it and says so; then it is ready for the next task
                    self._answer(proc, "exit", time.monotonic() + 5.0)
                except BaseException:
                    self.close()
                raise
        out, err = (Path(cwd, name).read_text(errors="replace") for name in ("translate.out", "translate.err"))
        return subprocess.CompletedProcess(cmd, code, out, err)

    def _server(self, build: Path) -> subprocess.Popen:
        if self._proc is None or self._proc.poll() is not None or self._build != build:
            self.close()
            self._proc = subprocess.Popen([sys.executable, "-S", str(Path(__file__).with_name("translate_server.py"))],
                                          stdin=subprocess.PIPE, stdout=subprocess.PIPE, bufsize=0, cwd="/",
                                          stderr=subprocess.DEVNULL,  # a server that cannot start: the fallback says why
                                          env={**os.environ, "PYTHONPATH": str(build)}, start_new_session=True)
            self._build = build
        return self._proc

    @staticmethod
    def _answer(proc: subprocess.Popen, word: str, deadline: float) -> str:
        """The server's next line, `WORD VALUE`: its VALUE.  TimeoutExpired at `deadline`,
        ValueError if the server ended or said something else."""
        assert proc.stdout is not None
        left = deadline - time.monotonic()
        if left <= 0 or not select.select([proc.stdout], [], [], left)[0]:
            raise subprocess.TimeoutExpired(proc.args, left)
        said, _, value = proc.stdout.readline().decode().partition(" ")
        if said != word:
            raise ValueError(f"the warm translator said {said!r}, not {word!r}")
        return value.strip()

    def close(self) -> None:
        """Stop the server (its pipe's end stops it; a kill if it does not go)."""
        proc, self._proc = self._proc, None
        if proc is None:
            return
        self._close_pipes(proc)
        try:
            proc.wait(timeout=5.0)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()

    @staticmethod
    def _close_pipes(proc: subprocess.Popen) -> None:
        for f in (proc.stdin, proc.stdout):
            with contextlib.suppress(OSError):
                f.close()  # type: ignore[union-attr]

    def _forget(self) -> None:
        """In a forked child: close the copies of the parent's pipes (so the parent's server still
        sees its end when the parent goes) and start a server of one's own when asked."""
        proc, self._proc = self._proc, None
        self._lock = threading.Lock()
        if proc is not None:
            self._close_pipes(proc)
            proc.returncode = 0  # not ours to wait for: Popen's finaliser must not reap the parent's child


_WARM = WarmTranslator()
atexit.register(_WARM.close)


def _run(cmd: list[str], cwd: str, timeout_s: float, env: dict[str, str] | None = None,
         stdin=None) -> subprocess.CompletedProcess:
    """`cmd` in `cwd`, its scratch folder, in a session of its own: on any way out before it
    ends (a timeout, Ctrl-C, SIGTERM raised by the CLI's handler) every process it started
    (Fast Downward's translator and search) is killed and reaped before the folder is removed,
    so none outlives the call or writes into the folder as it goes."""
    with subprocess.Popen(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                          stdin=stdin, start_new_session=True) as proc:
        try:
            out, err = proc.communicate(timeout=timeout_s)
        except BaseException:
            with contextlib.suppress(ProcessLookupError):  # gone already if it ended as the signal came
                os.killpg(proc.pid, signal.SIGKILL)
            raise
    return subprocess.CompletedProcess(cmd, proc.returncode, out, err)


def _fd_reason(proc) -> str:
    """What Fast Downward said went wrong: the line before its `Usage error occurred.` (a bad
    search string), else the last lines it printed."""
    said = [line.strip() for line in f"{proc.stdout}\n{proc.stderr}".splitlines() if line.strip()]
    if "Usage error occurred." in said:
        before = said[:said.index("Usage error occurred.")]
        return before[-1] if before else "usage error"
    return " | ".join((proc.stderr or proc.stdout).strip().splitlines()[-5:])


# ---- Unified Planning ---------------------------------------------------------------------------

def up_environment(name: str):
    """Unified Planning's environment, quiet (it prints engine credits on stdout otherwise)."""
    try:
        from unified_planning.shortcuts import get_environment
    except ImportError:
        raise PlannerError("missing", f"{name} needs Unified Planning, which is not installed: {EXTRA}") from None
    env = get_environment()
    env.credits_stream = None
    return env


def _up_planner(name: str, config: str) -> Planner:
    env = up_environment(name)
    from unified_planning.engines import OptimalityGuarantee
    from unified_planning.engines.mixins import OneshotPlannerMixin
    from unified_planning.model import ProblemKind

    oneshot = sorted(n for n in env.factory.engines if issubclass(env.factory.engine(n), OneshotPlannerMixin))
    if config not in oneshot:
        raise PlannerError("unknown", f"{name}: Unified Planning has no oneshot engine `{config}` (installed: "
                                      f"{', '.join(oneshot) or 'none'}; more come with their packages, e.g. "
                                      f"pip install up-enhsp)")
    engine = env.factory.engine(config)
    costed = ProblemKind({"ACTION_BASED", "FLAT_TYPING", "ACTIONS_COST", "INT_NUMBERS_IN_ACTIONS_COST"})
    return Planner(name, config, _up_solve, costs=engine.supports(costed),
                   optimal=engine.satisfies(OptimalityGuarantee.SOLVED_OPTIMALLY))


def _up_solve(domain: str, problem: str, engine: str, timeout_s: float) -> Plan:
    """Solve with the Unified Planning engine `engine`, which reads the problem UP parsed."""
    env = up_environment(f"up:{engine}")
    from unified_planning.engines import PlanGenerationResultStatus as Status

    start = time.perf_counter()
    task = up_task(env, domain, problem)
    supported = env.factory.engine(engine).supported_kind()
    lacking = sorted(task.kind.features - supported.features)
    if lacking:
        raise PlannerError("unsupported", f"up:{engine} cannot solve this problem: it does not support "
                                          f"{', '.join(lacking)}")
    with warnings.catch_warnings():  # in-process engines warn that they ignore the timeout
        warnings.simplefilter("ignore")
        with env.factory.OneshotPlanner(name=engine) as p:
            result = p.solve(task, timeout=timeout_s)
    wall = time.perf_counter() - start
    if result.status in (Status.UNSOLVABLE_PROVEN, Status.UNSOLVABLE_INCOMPLETELY):
        raise PlannerError("unsolvable", "the problem has no plan in this domain")
    if result.status == Status.TIMEOUT:
        raise PlannerError("timeout", f"up:{engine} found no plan within {timeout_s:g} s")
    if result.plan is None:
        said = " | ".join(m.message for m in result.log_messages or ())[-300:]
        raise PlannerError("error", f"up:{engine} failed ({result.status.name}){': ' + said if said else ''}")
    return Plan(up_steps(result.plan), up_cost(result.plan, task), wall)


def up_task(env, domain: str, problem: str):
    """The UP Problem UP's own PDDL reader makes of the two texts; PlannerError('error') if it cannot."""
    from unified_planning.io import PDDLReader

    try:
        return PDDLReader(environment=env).parse_problem_string(domain, problem)
    except Exception as e:  # UP's reader raises its own errors and plain ones alike
        raise PlannerError("error", f"Unified Planning cannot read the PDDL: {type(e).__name__}: {e}") from None


def up_steps(plan) -> tuple[Step, ...]:
    """A Unified Planning SequentialPlan's steps, named as cpsdsl's PDDL names them (lower case)."""
    return tuple(Step(a.action.name.lower(), tuple(str(x.object().name if x.is_object_exp() else x).lower()
                                                   for x in a.actual_parameters))
                 for a in plan.actions)


def up_cost(plan, task) -> float:
    """A UP plan's cost under `task`'s action costs (`MinimizeActionCosts`); its length without them."""
    from unified_planning.model.metrics import MinimizeActionCosts

    metric = next((m for m in (task.quality_metrics if task is not None else ()) if isinstance(m, MinimizeActionCosts)),
                  None)
    if metric is None:
        return float(len(plan.actions))
    return sum(float(metric.get_action_cost(a.action).constant_value()) for a in plan.actions)


PLANNERS: dict[str, Callable[[str, str], Planner]] = {"fd": _fd_planner, "up": _up_planner}


# ---- Plan validation: Unified Planning's validator --------------------------------------------

def require_validator() -> None:
    """PlannerError 'missing' naming the extra if Unified Planning, whose validator checks plans,
    is not installed; found without importing it (the CLI asks before a run starts)."""
    if importlib.util.find_spec("unified_planning") is None:
        raise PlannerError("missing", f"checking plans needs Unified Planning's validator, which is not installed: "
                                      f"{EXTRA}")


def validate_plan(domain: str, problem: str, p: Plan) -> None:
    """Unified Planning's sequential plan validator's verdict on `p` for `problem` in `domain`
    (PDDL texts): PlannerError('invalid') naming the step or the goals that fail, or the cost
    the validator computes (under the problem's action costs, else the plan's length) differing
    from the planner's; None if valid.

    The plan goes across as text, `p.text()` (what the run directory's plan files hold), read by
    UP's own plan reader: the check covers the file a user hands to another tool as well."""
    require_validator()
    env = up_environment("--validate")
    from unified_planning.io import PDDLReader

    task = up_task(env, domain, problem)
    try:
        up_plan = PDDLReader(environment=env).parse_plan_string(task, p.text())
    except Exception as e:  # UP's plan reader raises UPValueError for a name, a bare assertion for an arity
        raise PlannerError("invalid", f"Unified Planning cannot read the plan: {type(e).__name__}: {e}") from None
    with env.factory.PlanValidator(name="sequential_plan_validator") as check:
        result = check.validate(task, up_plan)
    if not result.status:
        why = "; ".join(m.message for m in result.log_messages or ()) or str(result.reason)
        raise PlannerError("invalid", f"Unified Planning's validator rejects the plan: {why}")
    value = float(next(iter(result.metric_evaluations.values()))) if result.metric_evaluations else len(p.steps)
    if not math.isclose(value, p.cost, abs_tol=1e-6):
        raise PlannerError("invalid", f"Unified Planning's validator computes the plan's cost as {ir.number(value)}, "
                                      f"the planner said {ir.number(p.cost)}")
