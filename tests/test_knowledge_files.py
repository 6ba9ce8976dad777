"""`--knowledge RUN_DIR` refuses, with exit 2 and one line naming the file, every
run directory that is not this domain's sound knowledge (issue 10): missing or
malformed files, another domain, tampered settings, costs, provenance, YAML
tags and alias bombs, learned formulas that are not conjunctions of literals."""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

from cpsdsl.cps.agent import Options
from cpsdsl.cps.run import run_scenario
from cpsdsl.lang import load

pytestmark = pytest.mark.physics

HEAVY = "scenarios/heavy_cover.cps"


@pytest.fixture(scope="module")
def heavy_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("heavy")
    assert run_scenario(load(HEAVY), "heavier", Options(seed=0, knowledge_form="costs"), out)["solved"]  # the paper's files
    return out


def knowledge(run_dir: Path, scenario: str = HEAVY):
    return subprocess.run([sys.executable, "-m", "cpsdsl", "run", scenario, "--knowledge", str(run_dir), "--json",
                           "--out", str(run_dir.parent / (run_dir.name + "-again"))], capture_output=True, text=True,
                          timeout=300)


@pytest.fixture
def scratch():
    """A folder outside pytest's own: the learned-PDDL check of conftest.py holds every
    run directory under that, and these are invalid on purpose."""
    with tempfile.TemporaryDirectory() as d:
        yield Path(d)


def tampered(heavy_dir: Path, tmp_path: Path, file: str, change) -> Path:
    d = tmp_path / "k"
    shutil.copytree(heavy_dir, d)
    path = d / file
    if change is None:
        path.unlink()
    elif callable(change):
        path.write_text(change(path.read_text()))
    else:
        path.write_text(change)
    return d


def _first_learned(text: str) -> str:
    return next(line.split(":")[0].strip() for line in text.splitlines() if line.startswith("  push_"))


CASES = [
    ("controllers.yaml", None, "controllers.yaml: not a file"),
    ("controllers.yaml", "", "expected a mapping `controllers:`"),
    ("controllers.yaml", "- a\n- b\n", "expected a mapping `controllers:`"),
    ("controllers.yaml", "other: {}\n", "expected a mapping `controllers:`"),
    ("controllers.yaml", "controllers: [\n", "not a controllers file"),
    ("controllers.yaml", "controllers: !!python/object/apply:os.system ['true']\n", "not a controllers file"),
    ("controllers.yaml", "a: &a [x, x, x]\nb: &b [*a, *a, *a]\ncontrollers: {}\n", "aliases are not allowed"),
    ("controllers.yaml", lambda t: t.replace("rate: 7.0", "rate: .nan", 1), "is not a value of `push.rate`"),
    ("controllers.yaml", lambda t: t.replace("rate: 7.0", "rate: fast", 1), "is not a value of `push.rate`"),
    ("controllers.yaml", lambda t: t.replace("rate: 7.0", "speed: 7.0", 1), "but `push` has"),
    ("controllers.yaml", lambda t: t.replace("base: push", "base: teleport", 1), "base action `teleport`"),
    ("controllers.yaml", lambda t: t.replace("cost: 1", "cost: 1.7", 1), "cost must be a whole number"),
    ("controllers.yaml", lambda t: t.replace("mode: focused", 'mode: "focused\\n(:action pwned)"', 1),
     "provenance must map names to one-line words"),
    ("domain.learned.pddl", None, "not a run directory (no domain.learned.pddl)"),
    ("domain.learned.pddl", "(define (domain kitchen", "domain.learned.pddl:1:"),
    ("domain.learned.pddl", lambda t: t.replace("(domain kitchen)", "(domain pantry)"), "knowledge of domain `pantry`"),
    ("domain.learned.pddl", lambda t: t.replace(":precondition (at ?o ?from)", ":precondition (or (at ?o ?from) (reachable ?o))", 1),
     "only conjunctions of literals"),
    ("domain.learned.pddl", lambda t: t.replace(":precondition (at ?o ?from)", ":precondition (at ?o cover9)", 1),
     "error: unknown"),
    ("domain.learned.pddl", lambda t: t.replace("(at ?o ?from)", "(at ?from ?o)", 1), "not this domain's knowledge"),
]


@pytest.mark.parametrize("file, change, message", CASES, ids=[f"{f}-{i}" for i, (f, _, _) in enumerate(CASES)])
def test_tampered_knowledge_is_refused_with_a_message(heavy_dir, scratch, file, change, message):
    d = tampered(heavy_dir, scratch, file, change)
    proc = knowledge(d)
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    assert message in proc.stderr and "Traceback" not in proc.stderr and "internal error" not in proc.stderr
    assert str(d) in proc.stderr  # the file is named


def test_a_directory_where_a_file_should_be(heavy_dir, scratch):
    d = scratch / "k"
    shutil.copytree(heavy_dir, d)
    (d / "controllers.yaml").unlink()
    (d / "controllers.yaml").mkdir()
    proc = knowledge(d)
    assert proc.returncode == 2 and "not a file" in proc.stderr


def test_the_untampered_directory_still_replays(heavy_dir):
    proc = knowledge(heavy_dir)
    assert proc.returncode == 0, proc.stderr
