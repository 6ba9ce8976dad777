"""Exit 3 only for real bugs (issue 10): every bad input ends in exit 1 or 2 with a
message that names the file and, where there is one, the place in it.

The cases are the entries of tests/data/bad/<surface>/ (files, or directories
where a case is a run or bench directory): a new entry there is a new case.
The surface's manifest.yaml says how its cases are run (`commands`, with
`{case}` the entry's path from the checkout, `{tmp}` a scratch folder and
`{copy}` the entry copied into it, for commands that write where they read),
the exit code they must give, whether the message carries `file:line:col:`
(`located`), what it must name (`names`, default the case's path) and any
`message` it must contain; `cases` overrides these per entry.  Inputs that
cannot be stored in git (a file over 8 MiB, a name with a newline) are made
here, at the bottom.

Each case runs the real CLI's `main` in-process from the checkout (the same
argument parsing, error handling and exit codes as the console script, at a
fraction of a subprocess's start-up), with an alarm against hangs; the first
case of each surface and command also runs as a real subprocess, with a cap
on its address space, so the console script itself is held to every command
and an input that makes cpsdsl eat memory (an alias bomb, the rules' first
case) fails fast instead of taking the machine.
"""

from __future__ import annotations

import os
import re
import resource
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest
import yaml

from conftest import ROOT, main_in_process

pytestmark = pytest.mark.integration

BAD = ROOT / "tests" / "data" / "bad"
TIMEOUT_S = 120
MEMORY_BYTES = 2**29  # a case needs a fraction of this, a symbolic run and its Fast Downward child included
DEFAULTS = {"located": False, "names": "{case}", "message": [], "last_line": None}


def cases():
    smoked: set[tuple[str, str]] = set()
    for manifest_file in sorted(BAD.glob("*/manifest.yaml")):
        group = manifest_file.parent
        manifest = yaml.safe_load(manifest_file.read_text(encoding="utf-8"))
        overrides = manifest.get("cases", {})
        ignored = {manifest_file.name, *manifest.get("support", ())}
        unknown = set(overrides) - {p.name for p in group.iterdir()}
        assert not unknown, f"{manifest_file}: cases without a file: {sorted(unknown)}"
        for entry in sorted(p for p in group.iterdir() if p.name not in ignored):
            spec = {**DEFAULTS, **{k: v for k, v in manifest.items() if k not in ("cases", "support")},
                    **overrides.get(entry.name, {})}
            assert spec["exit"] in (1, 2), f"{manifest_file}: {entry.name}: a bad input exits 1 or 2"
            for command in spec["commands"]:
                name = f"{group.name}/{entry.name}" + (f":{command[0]}" if len(spec["commands"]) > 1 else "")
                first = (group.name, command[0]) not in smoked
                smoked.add((group.name, command[0]))
                yield pytest.param(entry, command, spec, first, id=name,
                                   marks=pytest.mark.physics if _subcommand(entry, command) in IN_PHYSICS else ())


IN_PHYSICS = ("render", "replay")  # commands that open a PyBullet world in-process before they refuse


def _subcommand(entry: Path, command: list[str]) -> str:
    """The cpsdsl command a case runs (an .args file's first argument, for `{args}`)."""
    if command[0] != "{args}":
        return command[0]
    return next((line for line in entry.read_text(encoding="utf-8").splitlines() if not line.startswith("#")), "")


@pytest.fixture
def scratch():
    """A folder outside pytest's own: conftest.py holds every run directory under that to
    the strict PDDL checks, and a run from tampered knowledge is no run to hold to them."""
    with tempfile.TemporaryDirectory() as d:
        yield Path(d)


def limited():
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_BYTES, MEMORY_BYTES))


def run_cli(args: list[str]) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k != "CPSDSL_DEBUG"}  # the output a user sees
    try:
        return subprocess.run([sys.executable, "-m", "cpsdsl", *args], cwd=ROOT, env=env, capture_output=True,
                              encoding="utf-8", errors="replace", timeout=TIMEOUT_S, preexec_fn=limited)
    except subprocess.TimeoutExpired:
        pytest.fail(f"cpsdsl {' '.join(args)}: still running after {TIMEOUT_S} s")


def expand(command: list[str], entry: Path, tmp: Path) -> tuple[list[str], dict[str, str]]:
    """The argument vector of one case, and the values its placeholders took."""
    values = {"{case}": str(entry.relative_to(ROOT)), "{tmp}": str(tmp), "{copy}": str(tmp / entry.name)}
    if any("{copy}" in a for a in command):
        (shutil.copytree if entry.is_dir() else shutil.copy)(entry, tmp / entry.name)
    args = []
    for a in command:
        if a == "{args}":  # the case file holds the arguments, one a line, after its comment lines
            args += [line for line in entry.read_text(encoding="utf-8").splitlines() if not line.startswith("#")]
        else:
            args.append(a)
    return [_fill(a, values) for a in args], values


def _fill(text: str, values: dict[str, str]) -> str:
    for key, value in values.items():
        text = text.replace(key, value)
    return text


def assert_refused(proc: subprocess.CompletedProcess, spec: dict, values: dict[str, str]) -> None:
    """Exit 1 or 2 (the one the spec says), no traceback, the file named and, if located, placed;
    every way the case falls short is listed at once."""
    named = _fill(spec["names"], values)
    messages = spec["message"] if isinstance(spec["message"], list) else [spec["message"]]
    lines = proc.stderr.rstrip("\n").splitlines()
    problems = [f"{word!r} in the output" for word in ("Traceback", "internal error")
                if word in proc.stdout or word in proc.stderr]
    if proc.returncode != spec["exit"]:
        problems.append(f"exit {proc.returncode}, not {spec['exit']}")
    if named not in proc.stderr:
        problems.append(f"{named!r} is not named")
    elif spec["located"] and not re.search(re.escape(named) + r":\d+:\d+: error: ", proc.stderr):
        problems.append(f"no `{named}:line:col: error:`")
    problems += [f"{m!r} not in the message" for m in (_fill(m, values) for m in messages) if m not in proc.stderr]
    if spec["last_line"] is not None and lines[-1:] != [spec["last_line"]]:
        problems.append(f"the last line is not {spec['last_line']!r}")
    if problems:
        pytest.fail("; ".join(problems) + f"\n--- exit {proc.returncode}\n--- stdout\n{proc.stdout[-2000:]}"
                    f"\n--- stderr\n{proc.stderr[-2000:]}", pytrace=False)


@pytest.mark.parametrize("entry, command, spec, smoke", list(cases()))
def test_bad_input_is_refused_with_a_message(entry, command, spec, smoke, scratch, monkeypatch):
    monkeypatch.delenv("CPSDSL_DEBUG", raising=False)  # the output a user sees
    args, values = expand(command, entry, scratch)
    assert_refused((run_cli if smoke else main_in_process)(args), spec, values)


def test_every_surface_has_cases():
    """A manifest that matched no files, or a surface lost, would pass vacuously."""
    surfaces = {p.values[0].parent.name for p in cases()}
    assert surfaces == {"scenarios", "pddl", "knowledge", "rules", "bench", "cli", "replay"}


# ---- inputs git cannot hold ---------------------------------------------------------------------

def _big_pddl(path: Path) -> None:
    """A well-formed domain just over 8 MiB: the size, not the content, is what is refused."""
    action = "  (:action a{} :parameters () :effect (p))\n"
    n = 8 * 2**20 // len(action.format(0)) + 1
    path.write_text("(define (domain big)\n  (:predicates (p))\n" + "".join(action.format(i) for i in range(n)) + ")\n")
    assert path.stat().st_size > 8 * 2**20


@pytest.mark.parametrize("command", [["fmt-pddl", "{big}"], ["diff", "{big}", "tests/data/pddl/blocksworld.pddl"]])
def test_a_pddl_file_over_8_mib_is_refused_unread(scratch, command):
    big = scratch / "big.pddl"
    _big_pddl(big)
    proc = run_cli([a.replace("{big}", str(big)) for a in command])
    spec = {**DEFAULTS, "exit": 2, "located": True, "names": str(big),
            "message": "more than the 8 MiB cpsdsl reads"}
    assert_refused(proc, spec, {})


def test_knowledge_with_a_learned_domain_over_8_mib_is_refused(scratch):
    run = scratch / "run"
    run.mkdir()
    shutil.copy(BAD / "knowledge" / "binary-domain" / "controllers.yaml", run)  # the untampered one
    _big_pddl(run / "domain.learned.pddl")
    proc = run_cli(["run", "scenarios/heavy_cover.cps", "--backend", "symbolic", "--max-episodes", "2", "--json",
                    "--knowledge", str(run), "--out", str(scratch / "again")])
    spec = {**DEFAULTS, "exit": 2, "located": True, "names": str(run / "domain.learned.pddl"),
            "message": "more than the 8 MiB cpsdsl reads"}
    assert_refused(proc, spec, {})


@pytest.mark.parametrize("command", ["check", "compile"])
def test_a_file_whose_name_holds_a_newline_is_named_as_it_is(scratch, command):
    shutil.copytree(BAD / "scenarios" / "domains", scratch / "domains")
    path = scratch / "two\nlines.cps"
    path.write_text((BAD / "scenarios" / "unknown-object.cps").read_text())
    proc = run_cli([command, str(path)])
    spec = {**DEFAULTS, "exit": 1, "located": True, "names": str(path), "message": "unknown object `cupp`"}
    assert_refused(proc, spec, {})
