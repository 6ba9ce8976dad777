"""The warm translator (issue 25): Fast Downward's translator forked from one long-lived server
(`pddl/translate_server.py`, `planner.WarmTranslator`) gives what its own process gave (exit code,
output, `output.sas`), a timeout kills that translation only, and no server outlives its process
or is shared with a fork of it.  Every translation here is the real translator."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest

from cpsdsl.lang import load
from cpsdsl.pddl import planner
from cpsdsl.pddl.compile import compile_model
from conftest import working_in

pytestmark = pytest.mark.integration

ROOT = Path(__file__).resolve().parents[1]
BUILD = planner._components(planner.fast_downward_script())
# what the translator measures of itself, not its answer: clock readings, its peak memory
MEASURED = re.compile(r"\[[0-9.]+s CPU, [0-9.]+s wall-clock\]|peak memory: [0-9]+ KB")

# a task the translator grounds for minutes: 40 objects, an action of six parameters
SLOW_DOMAIN = ("(define (domain slow) (:requirements :strips) (:predicates (o ?x) (done))\n"
               "  (:action a :parameters (?a ?b ?c ?d ?e ?f) :precondition (and (o ?a) (o ?b) (o ?c) (o ?d) (o ?e) "
               "(o ?f)) :effect (done)))\n")
SLOW_PROBLEM = ("(define (problem slow) (:domain slow) (:objects " + " ".join(f"x{i}" for i in range(40)) +
                ") (:init " + " ".join(f"(o x{i})" for i in range(40)) + ") (:goal (done)))\n")


def scenario_texts(name: str) -> tuple[str, str]:
    return compile_model(load(str(ROOT / "scenarios" / f"{name}.cps")), None)


def translate(domain: str, problem: str, folder: Path, warm: bool, timeout_s: float = 60.0):
    """The translator on the two texts in `folder`: (exit code, stdout without its measurements, stderr, output.sas)."""
    folder.mkdir()
    (folder / "domain.pddl").write_text(domain)
    (folder / "problem.pddl").write_text(problem)
    old, planner.WARM = planner.WARM, warm
    try:
        done = planner._translate(BUILD, [str(folder / "domain.pddl"), str(folder / "problem.pddl")], str(folder),
                                  timeout_s)
    finally:
        planner.WARM = old
    sas = folder / "output.sas"
    said = [MEASURED.sub("[M]", text).replace(str(folder), "FOLDER") for text in (done.stdout, done.stderr)]
    return done.returncode, *said, sas.read_bytes() if sas.exists() else None


CASES = {
    "probe": (planner._PROBE_DOMAIN, planner._PROBE_PROBLEM),
    "a syntax error": ("(define (domain x) (:predicates (p)", planner._PROBE_PROBLEM),
    "an undeclared predicate": (planner._PROBE_DOMAIN, planner._PROBE_PROBLEM.replace("(done)))", "(gone)))")),
    "a goal false from the start": (planner._PROBE_DOMAIN.replace(":effect (done)", ":effect (and)"),
                                    planner._PROBE_PROBLEM),
}


@pytest.mark.parametrize("case", [*CASES, "heavy_cover", "burner", "crates_by_walls"])
def test_the_warm_translator_answers_as_its_own_process_did(case, tmp_path):
    domain, problem = CASES[case] if case in CASES else scenario_texts(case)
    cold = translate(domain, problem, tmp_path / "cold", warm=False)
    warm = translate(domain, problem, tmp_path / "warm", warm=True)
    assert warm == cold
    if case == "a syntax error":
        assert cold[0] == 31 and cold[3] is None  # the translator's input error, not a crash of the server
    if case in ("heavy_cover", "burner"):
        assert cold[0] == 0 and cold[3]


def test_a_second_task_does_not_see_the_first(tmp_path):
    """Each translation starts from the server's imports: one task's state (the translator's options,
    its parsed task) never reaches the next, so A then B gives B alone."""
    a, b = scenario_texts("burner"), CASES["probe"]
    translate(*a, tmp_path / "a", warm=True)
    after = translate(*b, tmp_path / "b", warm=True)
    assert after == translate(*b, tmp_path / "b_cold", warm=False)


def _alive(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def _gone(pid: int, within_s: float = 10.0) -> bool:
    deadline = time.monotonic() + within_s
    while _alive(pid) and time.monotonic() < deadline:
        time.sleep(0.05)
    return not _alive(pid)


def test_a_timeout_kills_that_translation_only(tmp_path):
    translate(*CASES["probe"], tmp_path / "first", warm=True)
    server = planner._WARM._proc
    assert server is not None and server.poll() is None
    start = time.monotonic()
    with pytest.raises(subprocess.TimeoutExpired):
        translate(SLOW_DOMAIN, SLOW_PROBLEM, tmp_path / "slow", warm=True, timeout_s=1.0)
    assert time.monotonic() - start < 10.0
    assert not working_in(tmp_path / "slow")  # the translation was killed and reaped
    assert planner._WARM._proc is server and server.poll() is None  # the server lives on ...
    assert translate(*CASES["probe"], tmp_path / "after", warm=True) == \
        translate(*CASES["probe"], tmp_path / "after_cold", warm=False)  # ... and answers the next task
    with pytest.raises(planner.PlannerError) as e:  # and a plan that runs out of time says so
        planner.plan(SLOW_DOMAIN, SLOW_PROBLEM, timeout_s=1.0)
    assert e.value.kind == "timeout"


CHILD = """
import json, sys
from cpsdsl.pddl import planner
planner.plan(planner._PROBE_DOMAIN, planner._PROBE_PROBLEM)
print(json.dumps(planner._WARM._proc.pid), flush=True)
sys.stdin.read()
"""


@pytest.mark.parametrize("end", ["exit", "kill"])
def test_the_server_dies_with_its_process(end):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen([sys.executable, "-c", CHILD], stdin=subprocess.PIPE, stdout=subprocess.PIPE, env=env,
                            text=True)
    assert proc.stdout is not None and proc.stdin is not None
    server = json.loads(proc.stdout.readline())
    assert _alive(server)
    if end == "kill":
        proc.kill()  # no chance to clean up: the server must notice on its own
    else:
        proc.stdin.close()
    proc.wait(timeout=30)
    assert _gone(server)


def test_a_forked_worker_starts_a_server_of_its_own(tmp_path):
    expected = translate(*CASES["probe"], tmp_path / "parent", warm=True)
    parent_server = planner._WARM._proc
    assert parent_server is not None
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:  # the worker: plans, and says with which server
        code = 1
        try:
            got = translate(*CASES["probe"], tmp_path / "child", warm=True)
            ours = planner._WARM._proc
            os.write(write, json.dumps([got == expected, ours.pid if ours else None]).encode())
            planner._WARM.close()
            code = 0
        finally:
            os._exit(code)
    os.close(write)
    with os.fdopen(read) as f:
        same, child_server = json.loads(f.read() or "[false, null]")
    assert os.waitstatus_to_exitcode(os.waitpid(pid, 0)[1]) == 0
    assert same and child_server not in (None, parent_server.pid)
    assert parent_server.poll() is None and planner._WARM._proc is parent_server
    assert translate(*CASES["probe"], tmp_path / "again", warm=True) == expected


def test_a_fork_does_not_keep_the_parents_server_alive(tmp_path):
    """A worker forked while the server runs holds no copy of its pipe: closing it in the parent
    ends the server at once (exit 0), while the worker still lives."""
    translate(*CASES["probe"], tmp_path / "parent", warm=True)
    server = planner._WARM._proc
    assert server is not None
    pid = os.fork()
    if pid == 0:
        time.sleep(20)
        os._exit(0)
    try:
        planner._WARM.close()
        assert server.returncode == 0  # ended by its pipe's end, not killed after close()'s wait
    finally:
        os.kill(pid, 9)
        os.waitpid(pid, 0)


def test_resolving_the_planner_starts_the_server_before_the_first_plan():
    """A run resolves its planner before its world loads (cps/run.py), so the translator's imports
    overlap the scene's instead of delaying the first plan."""
    planner._WARM.close()
    planner.resolve(planner.DEFAULT_PLANNER, costs=True)
    server = planner._WARM._proc
    assert server is not None and server.poll() is None


def test_a_server_that_cannot_start_falls_back_to_the_translators_own_process(tmp_path):
    """A build without the translator: the server dies at its imports, silently, and the answer is
    the one its own process gives (here: the import error), not a hang or a protocol error."""
    def run(warm: bool, folder: Path):
        folder.mkdir()
        old, planner.WARM = planner.WARM, warm
        try:
            return planner._translate(tmp_path / "no-build", ["domain.pddl", "problem.pddl"], str(folder), 60.0)
        finally:
            planner.WARM = old

    warm, cold = run(True, tmp_path / "warm"), run(False, tmp_path / "cold")
    assert (warm.returncode, warm.stdout, warm.stderr) == (cold.returncode, cold.stdout, cold.stderr)
    assert cold.returncode == 1 and "fast_downward" in cold.stderr
    planner._WARM.close()
