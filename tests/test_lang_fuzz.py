"""Property: a randomly mutated shipped text either checks clean or gives located diagnostics.

Mutations of the three scenarios and of domains/kitchen.cpsd (characters and
tokens deleted, duplicated, swapped; punctuation and keywords inserted; the
text truncated) are loaded with `cpsdsl.lang.load` from a folder laid out like
the repository (the scenario beside a `domains/` folder, so `use kitchen`
resolves).  The outcome must be a Model -- which then also compiles to PDDL --
or a `LangError` whose every diagnostic points at a real line and column of
the file it names.  Any other exception, or a slow example, fails the test.
"""

from __future__ import annotations

import re
import shutil

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cpsdsl.lang import LangError, load
from cpsdsl.pddl.compile import compile_model
from conftest import ROOT

pytestmark = pytest.mark.unit

SOURCES = {p.name: p.read_text(encoding="utf-8") for p in sorted((ROOT / "scenarios").glob("*.cps"))}
SOURCES["kitchen.cpsd"] = (ROOT / "domains" / "kitchen.cpsd").read_text(encoding="utf-8")
KITCHEN = SOURCES["kitchen.cpsd"]

PUNCTUATION = list("()[]{},.:;=*+-/%#\"<>!@?'\\|&^~`$") + [":=", "*=", "+-", "..", ">=", "<=", "\n", "\t", "\x00"]
WORDS = ["not", "and", "or", "exists", "forall", "latched", "true", "in", "of", "at", "on", "pre", "eff",
         "controller", "entity", "goal", "novelty", "predicate", "action", "type", "use", "redefine", "add",
         "remove", "location", "region", "robot", "table", "init", "jitter", "static", "mass", "cup", "kitchen",
         "7.0", "-1", "1e9", "1e999", "0", "cm/s", "Hz", "item", "location"]
TOKEN = re.compile(r"\s+|[A-Za-z0-9_.]+|[^\sA-Za-z0-9_.]")


def _tokens(text: str) -> list[str]:
    return TOKEN.findall(text)


@st.composite
def mutation(draw, text: str) -> str:
    kind = draw(st.sampled_from(
        ["delete_chars", "duplicate_chars", "swap_chars", "punctuation", "word",
         "delete_token", "duplicate_token", "swap_tokens", "truncate"]))
    n = len(text)
    i = draw(st.integers(0, n))
    if kind == "delete_chars":
        return text[:i] + text[i + draw(st.integers(1, 12)):]
    if kind == "duplicate_chars":
        return text[:i] + text[i:i + draw(st.integers(1, 40))] + text[i:]
    if kind == "swap_chars":
        j = draw(st.integers(0, n))
        a, b = sorted((i, j))
        return text if a == b or b >= n else text[:a] + text[b] + text[a + 1:b] + text[a] + text[b + 1:]
    if kind == "punctuation":
        return text[:i] + draw(st.sampled_from(PUNCTUATION)) * draw(st.integers(1, 3)) + text[i:]
    if kind == "truncate":
        return text[:i]
    toks = _tokens(text)
    if not toks:
        return text
    j = draw(st.integers(0, len(toks) - 1))
    if kind == "word":
        toks.insert(j, " " + draw(st.sampled_from(WORDS)) + " ")
    elif kind == "delete_token":
        del toks[j]
    elif kind == "duplicate_token":
        toks.insert(j, toks[j])
    else:
        k = draw(st.integers(0, len(toks) - 1))
        toks[j], toks[k] = toks[k], toks[j]
    return "".join(toks)


@st.composite
def mutated_source(draw) -> tuple[str, str]:
    name = draw(st.sampled_from(sorted(SOURCES)))
    text = SOURCES[name]
    for _ in range(draw(st.integers(1, 4))):
        text = draw(mutation(text))
    return name, text


@pytest.fixture(scope="module")
def layout(tmp_path_factory):
    """scenarios/ beside domains/, as in the repository; the files are rewritten per example."""
    root = tmp_path_factory.mktemp("fuzz")
    shutil.copytree(ROOT / "domains", root / "domains")
    (root / "scenarios").mkdir()
    return root


def _assert_located(err: LangError) -> None:
    assert err.diagnostics, "a LangError without diagnostics"
    for d in err.diagnostics:
        assert d.file in err.sources, (d, sorted(err.sources))
        lines = err.sources[d.file].split("\n")
        assert 1 <= d.line <= len(lines), (d, len(lines))
        assert 1 <= d.col <= len(lines[d.line - 1]) + 1, (d, lines[d.line - 1][:200])
        assert d.message and "\n" not in d.message
        rendered = d.render(err.sources[d.file])
        assert rendered.startswith(f"{d.file}:{d.line}:{d.col}: error: ")
    assert "Traceback" not in err.render()


@settings(max_examples=200, deadline=2000, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(mutated_source())
def test_mutations_check_clean_or_give_located_diagnostics(layout, case):
    name, text = case
    kitchen = layout / "domains" / "kitchen.cpsd"
    if name == "kitchen.cpsd":
        # the mutated module, loaded through an unmodified scenario that uses it
        kitchen.write_text(text, encoding="utf-8")
        main = layout / "scenarios" / "burner.cps"
        main.write_text(SOURCES["burner.cps"], encoding="utf-8")
    else:
        kitchen.write_text(KITCHEN, encoding="utf-8")
        main = layout / "scenarios" / name
        main.write_text(text, encoding="utf-8")
    try:
        model = load(main)
    except LangError as err:
        _assert_located(err)
        return
    # a clean text is a usable model: it compiles, in every world it describes
    for world in [None, *(n.name for n in model.novelties)]:
        domain, problem = compile_model(model, world)
        assert domain.startswith("; domain ") and "(define (problem " in problem


def test_the_mutations_do_change_the_text():
    # the strategy is not a no-op: most drawn texts differ from their source
    seen = []

    @settings(max_examples=30, database=None)
    @given(mutated_source())
    def collect(case):
        seen.append(case[1] != SOURCES[case[0]])

    collect()
    assert sum(seen) >= len(seen) // 2
