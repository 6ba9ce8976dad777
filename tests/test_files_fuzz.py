"""Property: a randomly tampered run directory or bench file is read as sound or refused
with a message naming the file -- never a crash, never a half-read answer (issue 10).

Beside the language fuzz (test_lang_fuzz.py), the two other files users hand
back to cpsdsl:
- `--knowledge DIR`: a real learned run directory (heavy_cover, symbolic
  backend) with its controllers.yaml or domain.learned.pddl mutated.
  `load_knowledge` must return knowledge whose domain the strict `pddl`
  package reads, that still has every action of the scenario's domain, or
  raise InputError whose message starts with the tampered file's path;
- `trials.jsonl`: rows of a real bench mutated line by line.  `report`'s
  reading must keep exactly the well-formed rows (each a trial it can count)
  and never put NaN or a non-number into Table IV.
"""

from __future__ import annotations

import json
import math
import re
import shutil
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cpsdsl.bench.report import summarize
from cpsdsl.bench.rows import latest_rows, load_rows, row_problem
from cpsdsl.cps.agent import Options
from cpsdsl.cps.run import load_knowledge, run_scenario
from cpsdsl.diagnostics import InputError
from cpsdsl.rundir.layout import CONTROLLERS, LEARNED_DOMAIN
from cpsdsl.lang import load
from cpsdsl.pddl.render import render_domain
from cpsdsl.symbolic.rules import load_rules
from conftest import ROOT

pytestmark = pytest.mark.integration

HEAVY = load(ROOT / "scenarios" / "heavy_cover.cps")
FUZZ = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@pytest.fixture(scope="module")
def learned(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("heavy")
    rules = load_rules(ROOT / "scenarios" / "kitchen.rules.yaml")  # the heavy cover stalls the default push
    assert run_scenario(HEAVY, "heavier", Options(seed=0), out, backend="symbolic", world_options={"rules": rules})["solved"]
    assert "(:action push_" in (out / LEARNED_DOMAIN).read_text()
    return out


# ---- mutations ---------------------------------------------------------------------------------

TOKEN = re.compile(r"\s+|[A-Za-z0-9_.?-]+|[^\sA-Za-z0-9_.?-]")
YAML_BITS = ["&a ", "*a", "!!python/object:os.system ", "!!binary ", ".nan", ".inf", "-.inf", "~", "null", "- ",
             ": ", "{", "}", "[", "]", "'", '"', "\n", "\t", "  ", "1e999", "-1", "0x1f", "yes", "push", "rate",
             "settings", "base", "cost", "provenance", "controllers", "<<: *a", "? ", "|\n", "%YAML 1.1\n", "\x00"]
PDDL_BITS = ["(", ")", "?o", "?x", "- item", "- nosuch", "and", "or", "not", "forall", "exists", "when", "=",
             "increase", "(total-cost)", ":action", ":parameters", ":precondition", ":effect", "at", "covered",
             "teleport", "cover", "loc_a", ";", "\n", "\x00", "1.7", "-1", "kitchen", "(define"]


def mutate(text: str, data, bits: list[str]) -> str:
    tokens = TOKEN.findall(text)
    for _ in range(data.draw(st.integers(1, 4), label="edits")):
        if not tokens:
            break
        i = data.draw(st.integers(0, len(tokens) - 1), label="at")
        op = data.draw(st.sampled_from(["delete", "duplicate", "swap", "insert", "replace", "truncate"]), label="op")
        if op == "delete":
            del tokens[i]
        elif op == "duplicate":
            tokens.insert(i, tokens[i])
        elif op == "swap" and i + 1 < len(tokens):
            tokens[i], tokens[i + 1] = tokens[i + 1], tokens[i]
        elif op == "insert":
            tokens.insert(i, data.draw(st.sampled_from(bits), label="bit"))
        elif op == "replace":
            tokens[i] = data.draw(st.sampled_from(bits), label="bit")
        elif op == "truncate":
            tokens = tokens[:i]
    return "".join(tokens)


def outcome(run_dir: Path, tampered: Path):
    """The knowledge, or the refusal's message, after checking what the property demands of it."""
    try:
        kb = load_knowledge(HEAVY, run_dir)
    except InputError as e:
        assert str(e).startswith(str(tampered)), str(e)  # the tampered file is the one named
        assert "Traceback" not in str(e)
        return str(e)
    from conftest import strict_domain

    strict_domain(render_domain(kb.domain(costs=True)))  # the strict parser reads what it would plan with
    assert {a.name for a in HEAVY.actions} <= set(kb.actions)
    return kb


@pytest.mark.parametrize("file, bits", [(CONTROLLERS, YAML_BITS), (LEARNED_DOMAIN, PDDL_BITS)])
@FUZZ
@given(data=st.data())
def test_tampered_knowledge_is_sound_or_refused_naming_the_file(learned, file, bits, data):
    with tempfile.TemporaryDirectory() as d:  # outside pytest's folder: conftest validates every run dir there
        k = Path(d) / "k"
        shutil.copytree(learned, k)
        original = (k / file).read_text()
        (k / file).write_text(mutate(original, data, bits))
        outcome(k, k / file)


def test_the_mutations_reach_both_outcomes(learned):
    """The fuzz is not vacuous: some mutation is refused, and a harmless one (a blank
    line) is read as the same knowledge."""
    with tempfile.TemporaryDirectory() as d:
        k = Path(d) / "k"
        shutil.copytree(learned, k)
        text = (k / CONTROLLERS).read_text()
        (k / CONTROLLERS).write_text(text + "\n")
        assert not isinstance(outcome(k, k / CONTROLLERS), str)
        (k / CONTROLLERS).write_text(text.replace("settings:", "settings: *a", 1))
        assert "aliases" in outcome(k, k / CONTROLLERS) and "not allowed" in outcome(k, k / CONTROLLERS)


# ---- trials.jsonl ------------------------------------------------------------------------------

ROW = {"scenario": "heavy_cover", "novelty": "heavier", "delta": 3, "trial": 0, "seed": 7, "jitter_seed": 8,
       "strategy": "paper", "status": "ok", "error": "", "solved": True, "end": "solved", "noe": 2, "episodes": 3,
       "tac_sim_s": 41.5, "exec_sim_s": 20.0, "explore_sim_s": 21.5, "variant_executions": 6,
       "variant_executions_to_success": 5, "success_actions": ["push_orientation_90"], "learned": 1,
       "learned_emitted": 1, "planning_wall_s": 0.4, "reset_wall_s": 0.1, "wall_s": 12.0, "host": "h"}
VALUES = st.one_of(st.none(), st.booleans(), st.integers(-2, 10**20), st.floats(allow_nan=True, allow_infinity=True),
                   st.text(max_size=5), st.lists(st.text(max_size=3), max_size=2), st.just({}))
LINE_BITS = ["{", "}", "[", "]", ",", ":", '"', "NaN", "Infinity", "-Infinity", "null", "\x00", "\\", "1e999", "\n",
             "\r", "\x1c", "\u2028", "[" * 5000, "9" * 5000]


@st.composite
def rows_file(draw) -> tuple[str, int]:
    """A trials.jsonl text of mutated rows; also how many lines it has."""
    lines = []
    for trial in range(draw(st.integers(1, 6))):
        row = dict(ROW, trial=trial, seed=trial + 7)
        kind = draw(st.sampled_from(["intact", "value", "drop", "text"]))
        if kind == "value":
            row[draw(st.sampled_from(sorted(ROW)))] = draw(VALUES)
        elif kind == "drop":
            del row[draw(st.sampled_from(sorted(ROW)))]
        line = json.dumps(row, sort_keys=True)
        if kind == "text":
            i = draw(st.integers(0, len(line)))
            line = line[:i] + draw(st.sampled_from(LINE_BITS)) + line[i + draw(st.integers(0, 3)):]
        lines.append(line)
    if draw(st.booleans()):
        lines.append(draw(st.sampled_from(["", "null", "[]", "{}", '"row"', "{\"scenario\": 1}"])))
    return "\n".join(lines) + ("\n" if draw(st.booleans()) else ""), len(lines)


def well_formed(line: str) -> bool:
    try:
        return row_problem(json.loads(line)) is None
    except (ValueError, RecursionError):
        return False


@FUZZ
@given(rows_file())
def test_bench_rows_are_kept_exactly_when_well_formed(tmp_path_factory, case):
    text, _ = case
    out = tmp_path_factory.mktemp("bench")
    (out / "trials.jsonl").write_text(text, encoding="utf-8")
    heard = []
    rows = load_rows(out, warn=heard.append)
    lines = text.split("\n")[:-1] if text.endswith("\n") else text.split("\n")  # numbered as an editor does
    assert len(rows) == sum(well_formed(line) for line in lines)
    bad = [n for n, line in enumerate(lines, 1) if not well_formed(line)]
    torn_last = (bad and bad[-1] == len(lines) and _parsed(lines[-1]) is None  # a kill mid-write: not warned of
                 and not text.endswith("\n"))
    assert [int(h.split(":")[1]) for h in heard if "not a trial row" in h] == (bad[:-1] if torn_last else bad)
    if rows:
        for group in summarize(latest_rows(rows))["groups"]:
            for value in _numbers(group):
                assert math.isfinite(value), group


@pytest.mark.parametrize("key, value", [("learned", 5.992310449541053e+307), ("noe", 2.5), ("episodes", -1),
                                        ("wall_s", 1e300), ("tac_sim_s", -0.5)])
def test_a_row_with_an_impossible_measure_is_refused(tmp_path, key, value):
    """Found by the fuzz in CI: three rows whose `learned` was 6e307 summed to inf and
    Table IV showed NaN. Counts are whole and non-negative, seconds bounded."""
    rows = [dict(ROW, trial=t, seed=t + 7) for t in range(3)]
    rows[2][key] = value
    (tmp_path / "trials.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    heard = []
    kept = load_rows(tmp_path, warn=heard.append)
    assert len(kept) == 2 and len(heard) == 1 and f"`{key}` is" in heard[0] and ":3:" in heard[0]


def _parsed(line: str):
    try:
        return json.loads(line)
    except (ValueError, RecursionError):
        return None


def _numbers(x):
    if isinstance(x, bool):
        return
    if isinstance(x, (int, float)):
        yield float(x)
    elif isinstance(x, dict):
        for v in x.values():
            yield from _numbers(v)
    elif isinstance(x, (list, tuple)):
        for v in x:
            yield from _numbers(v)
