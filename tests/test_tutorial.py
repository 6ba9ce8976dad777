"""docs/tutorial.md, executed: every `$ cpsdsl ...` line of its console blocks, in order, in
an empty folder, through the CLI in-process, with the exit code the line states (0 unless
`# exit N`).  And `cpsdsl new`: every template checks clean, is in the canonical layout,
and overwrites nothing."""

from __future__ import annotations

import re
import shlex

import pytest

from cpsdsl.cli import main
from cpsdsl.new import DOMAINS
from conftest import ROOT

pytestmark = pytest.mark.integration

TUTORIAL = ROOT / "docs" / "tutorial.md"


def tutorial_commands() -> list[tuple[list[str], int]]:
    commands, inside = [], False
    for line in TUTORIAL.read_text().splitlines():
        if line.startswith("```"):
            inside = line == "```console"
            continue
        if inside and line.startswith("$ "):
            command, _, comment = line[2:].partition("#")
            expected = re.fullmatch(r"\s*exit (\d+)\s*", comment)
            commands.append((shlex.split(command), int(expected.group(1)) if expected else 0))
    return commands


def test_the_tutorial_runs_as_written(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("CPSDSL_PATH", raising=False)
    commands = tutorial_commands()
    assert len(commands) >= 9 and all(c[0] == "cpsdsl" for c, _ in commands)
    for command, expected in commands:
        assert main(command[1:]) == expected, (command, capsys.readouterr())
    again = (tmp_path / "runs" / "again" / "summary.json").read_text()
    assert '"noe": 0' in again and '"solved": true' in again
    assert (tmp_path / "runs" / "heavier" / "report.html").is_file()


@pytest.mark.parametrize("domain", DOMAINS)
def test_every_template_checks_clean_is_canonical_and_overwrites_nothing(domain, tmp_path, capsys):
    assert main(["new", "my_world", "--domain", domain, "--out", str(tmp_path / "here")]) == 0
    scenario = tmp_path / "here" / "my_world.cps"
    assert main(["check", "--strict", str(scenario)]) == 0
    assert main(["fmt", "--check", str(scenario)]) == 0
    before = scenario.read_text()
    assert main(["new", "my_world", "--domain", domain, "--out", str(tmp_path / "here")]) == 2
    assert "overwrites nothing" in capsys.readouterr().err and scenario.read_text() == before


def test_a_name_the_language_cannot_take_is_refused_with_a_suggestion(tmp_path, capsys):
    assert main(["new", "9 lives", "--out", str(tmp_path)]) == 2
    assert "cannot name a scenario" in capsys.readouterr().err and not list(tmp_path.iterdir())
