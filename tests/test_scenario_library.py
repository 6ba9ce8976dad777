"""The scenario library (docs/scenarios.md): every row's scenario, run as the table says.

The table is the one statement of what each scenario does: its original world
is solved at NOE 0, its novelty after the NOE the row gives (seed 0, the paper
strategy, PyBullet), or not at all for a control.  Physics is deterministic, so
the numbers are exact.  An original episode takes a few seconds; the originals
and one novelty run in the default suite, the other novelties are `slow`.
"""

from __future__ import annotations

import re

import pytest

import cpsdsl
from cpsdsl.cps.agent import Options
from conftest import ROOT

pytestmark = pytest.mark.physics

DOC = ROOT / "docs" / "scenarios.md"
FAST_NOVELTIES = ("sticky_cover", "wedge_push", "workshop_jammed_drawer")  # the novelties the default suite runs (each under 10 s)


def library() -> dict[str, tuple[str, str]]:
    """Scenario name -> (group, novelty NOE as written: a number or `unsolved (N)`)."""
    rows = {}
    for line in DOC.read_text().splitlines():
        m = re.match(r"^\| `(\w+)` \| ([^|]+) \| [^|]+ \| (\d+) \| ([^|]+) \| [^|]+ \|$", line)
        if m:
            name, group, original, novelty = m.groups()
            assert original == "0", f"{name}: the original world of a library scenario is solved at NOE 0"
            rows[name] = (group.strip(), novelty.strip())
    return rows


LIBRARY = library()


def test_the_library_has_every_group_and_a_render_per_scenario():
    assert len(LIBRARY) >= 10
    groups = {g.split(",")[0] for g, _ in LIBRARY.values()}
    assert {"object property", "new object", "hidden rule", "actuator (controller)", "actuator (robot)",
            "distractors", "two novelties", "table", "pose", "mechanism"} <= groups
    for name in LIBRARY:
        assert (ROOT / "scenarios" / f"{name}.cps").is_file(), name
        assert (ROOT / "docs" / "img" / f"{name}.png").is_file(), name
        assert f"![{name}](img/{name}.png)" in DOC.read_text(), name


def _run(name: str, novelty: bool, tmp_path) -> dict:
    model = cpsdsl.load(ROOT / "scenarios" / f"{name}.cps")
    return cpsdsl.run(model, model.default_novelty() if novelty else None, options=Options(seed=0), out=tmp_path / name)


@pytest.mark.parametrize("name", sorted(LIBRARY))
def test_the_original_world_is_solved_at_noe_0(name, tmp_path):
    summary = _run(name, False, tmp_path)
    assert summary["solved"] and summary["noe"] == 0


def _novelty_cases():
    for name in sorted(LIBRARY):
        marks = () if name in FAST_NOVELTIES else (pytest.mark.slow,)
        yield pytest.param(name, marks=marks, id=name)


@pytest.mark.parametrize("name", list(_novelty_cases()))
def test_the_novelty_is_solved_as_the_table_says(name, tmp_path):
    summary = _run(name, True, tmp_path)
    expected = LIBRARY[name][1]
    unsolved = re.fullmatch(r"unsolved \((\d+)\)", expected)
    if unsolved:
        assert not summary["solved"] and summary["end"] == "no candidates left to explore"
        assert summary["episodes"] == int(unsolved.group(1))
    else:
        assert summary["solved"] and summary["noe"] == int(expected)
