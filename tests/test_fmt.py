"""`cpsdsl fmt`: the canonical layout is idempotent, keeps every comment, and never changes
what a file means (the formatted file loads to an equal Model, spans aside).

Checked on every shipped scenario and domain module (copies: the repository's files are
not rewritten), on the examples of docs/language.md, on a text written carelessly (its
expected layout pinned here, as the style docs/language.md describes), and on randomly
re-spaced, re-commented and mutated shipped texts (hypothesis)."""

from __future__ import annotations

import dataclasses
import re
import shutil
import stat
from functools import lru_cache

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cpsdsl.cli import main
from cpsdsl.lang import LangError, load
from cpsdsl.lang.fmt import format_text
from cpsdsl.lang.parse import parse_text
from cpsdsl.model import Span
from conftest import ROOT

pytestmark = pytest.mark.unit

SHIPPED = sorted((ROOT / "scenarios").glob("*.cps")) + sorted((ROOT / "scenarios").glob("*.cpsd")) \
    + sorted((ROOT / "domains").glob("*.cpsd"))
SOURCES = {p.name: p.read_text(encoding="utf-8") for p in SHIPPED}
DOC_BLOCKS = re.findall(r"^```\n(.*?)^```", (ROOT / "docs" / "language.md").read_text(encoding="utf-8"), re.M | re.S)


def plain(x):
    """A model (or AST) as plain values, without source spans or the file it came from."""
    if isinstance(x, Span):
        return None
    if dataclasses.is_dataclass(x):
        return (type(x).__name__,) + tuple(plain(getattr(x, f.name)) for f in dataclasses.fields(x)
                                     if f.name != "source" and f.compare)
    if isinstance(x, (tuple, list)):
        return tuple(plain(v) for v in x)
    return x


@lru_cache(maxsize=1024)
def _formatted(text: str, name: str) -> tuple[str | None, tuple]:
    """`format_text`, once per text: each shipped-file case formats every shipped file (the
    modules its scenario uses among them), the same texts in every case."""
    out, diags = format_text(text, name)
    return out, tuple(diags)


def fmt(text: str, name: str = "x.cps") -> str:
    out, diags = _formatted(text, name)
    assert not diags, diags
    return out


@pytest.fixture
def layout(tmp_path):
    """A copy of the repository's scenarios/ and domains/, to format and load."""
    shutil.copytree(ROOT / "scenarios", tmp_path / "scenarios")
    shutil.copytree(ROOT / "domains", tmp_path / "domains")
    return tmp_path


@pytest.mark.integration
@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.name)
def test_shipped_files_format_idempotently_to_the_same_model(path, layout):
    out = fmt(SOURCES[path.name], path.name)
    assert fmt(out, path.name) == out
    for p in (layout / "scenarios").glob("*.cps"):  # every file formatted, the module each scenario uses too
        p.write_text(fmt(p.read_text(encoding="utf-8")), encoding="utf-8")
    for p in (layout / "domains").glob("*.cpsd"):
        p.write_text(fmt(p.read_text(encoding="utf-8"), p.name), encoding="utf-8")
    copy = layout / path.parent.name / path.name
    assert plain(load(copy)) == plain(load(path))
    comments = [line.strip() for line in SOURCES[path.name].splitlines() if line.lstrip().startswith("#")]
    assert [line.strip() for line in out.splitlines() if line.lstrip().startswith("#")] == comments


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.name)
def test_every_shipped_file_is_clean_under_fmt_check(path):
    """The library is written in the canonical style it teaches (`cpsdsl fmt --check` passes on
    each file): a new scenario is formatted before it ships."""
    assert fmt(SOURCES[path.name], path.name) == SOURCES[path.name], f"run `cpsdsl fmt {path.relative_to(ROOT)}`"


def test_the_examples_of_the_language_reference(tmp_path):
    formatted = 0
    for block in DOC_BLOCKS:
        if parse_text(block, "doc")[1]:
            continue  # a template (`predicate NAME(PARAM: TYPE, ...)`) or a diagnostic, not cpsdsl text
        out = fmt(block)
        assert fmt(out) == out, block
        assert plain(parse_text(out, "doc")[0]) == plain(parse_text(block, "doc")[0])
        formatted += 1
    assert formatted >= 10
    # the complete example loads to the same model
    toy = {b.split("\n", 1)[0].removeprefix("# "): b for b in DOC_BLOCKS if b.startswith("# ")}
    for name, text in toy.items():
        for root, content in (("orig", text), ("fmt", fmt(text, name))):
            (tmp_path / root / name).parent.mkdir(parents=True, exist_ok=True)
            (tmp_path / root / name).write_text(content, encoding="utf-8")
    assert plain(load(tmp_path / "fmt" / "scenarios/toy.cps")) == plain(load(tmp_path / "orig" / "scenarios/toy.cps"))


CARELESS = """\
# A scenario written carelessly.
scenario   style
use kitchen   # the kitchen domain
robot panda at(0, 0) table at (0.375,0.0) size (0.55,0.9) height 0.625


location loc_a=(0.50,0.00)
region ws = (0.1,-0.4)..(0.9,0.4)
entity cup : container cylinder(r=0.035,h=0.08) mass 1.0 friction 1.0 at loc_a color blue
entity cover:lid box(0.09,0.07,0.02) mass 0.3 friction 0.5 on cup color(0.1, 0.7, 0.2)  # green
entity burner : heater plate(0.12,0.12) static at (0.45, -0.2) color red
init lid_of(cover,cup) , shaken( cup )
goal cooking(cup)   # the goal,
   and not at(cover,loc_a)  # on two lines
novelty heavier "the cover is heavy" { cover.mass=6.0 cover.friction *= 2

  add entity weight : item box(0.05,0.05,0.05) mass 2.0 on cover
  redefine powered(h : heater) := latched(pressed(r_btn) or not exists b:button.pressed(b))
  controller push.rate=2.5 }
jitter cup.x +-0.005
jitter cover.mass +- 5%
"""

CANONICAL = """\
# A scenario written carelessly.
scenario style
use kitchen  # the kitchen domain
robot panda at (0, 0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625

location loc_a = (0.50, 0.00)
region ws = (0.1, -0.4) .. (0.9, 0.4)
entity cup    : container cylinder(r=0.035, h=0.08)  mass 1.0  friction 1.0  at loc_a  color blue
entity cover  : lid       box(0.09, 0.07, 0.02)      mass 0.3  friction 0.5  on cup    color (0.1, 0.7, 0.2)  # green
entity burner : heater    plate(0.12, 0.12)          static  at (0.45, -0.2)  color red
init lid_of(cover, cup), shaken(cup)
# the goal,
goal cooking(cup) and not at(cover, loc_a)  # on two lines
novelty heavier "the cover is heavy" {
  cover.mass = 6.0
  cover.friction *= 2

  add entity weight : item box(0.05, 0.05, 0.05)  mass 2.0  on cover
  redefine powered(h: heater) := latched (pressed(r_btn) or not exists b: button . pressed(b))
  controller push.rate = 2.5
}
jitter cup.x +- 0.005
jitter cover.mass +- 5 %
"""

ACTIONS = """\
domain d   # header
type item
predicate at(o: item, l: location) := near(o, l, 0.05)
predicate   gone(o:item):=not  at(o, loc_a)   # named loc_a
action push(o: item, from: location) controller push(target=o) {
    rate = 7.0 cm/s in [1.0, 150.0]    # speed
  # about the angle
    orientation = 0 deg in [0,180]
    mode = fast of {fast,slow}
    # the last spec
  } pre at(o,from) eff not at(o, from)
action rest() controller wait
action hold(o: item) controller pick_place() {} pre at(o, loc_a)


# the end
"""

ACTIONS_CANONICAL = """\
domain d  # header
type item
predicate at(o: item, l: location)  := near(o, l, 0.05)
predicate gone(o: item)             := not at(o, loc_a)  # named loc_a
action push(o: item, from: location)
  controller push(target = o) {
    rate        = 7.0 cm/s in [1.0, 150.0]  # speed
    # about the angle
    orientation = 0 deg    in [0, 180]
    mode        = fast     of {fast, slow}
    # the last spec
  }
  pre at(o, from)
  eff not at(o, from)
action rest()
  controller wait
action hold(o: item)
  controller pick_place() {}
  pre at(o, loc_a)

# the end
"""


def test_the_canonical_layout():
    assert fmt(CARELESS) == CANONICAL
    assert fmt(ACTIONS, "d.cpsd") == ACTIONS_CANONICAL
    assert fmt(CANONICAL) == CANONICAL and fmt(ACTIONS_CANONICAL, "d.cpsd") == ACTIONS_CANONICAL


def test_layout_edge_cases():
    assert fmt("") == "" and fmt("\n\n  \n") == ""
    assert fmt("# only\n\n\n\n# comments   \n") == "# only\n\n# comments\n"
    assert fmt("domain d\r\n\r\n\r\ntype a # c\r\n", "d.cpsd") == "domain d\n\ntype a  # c\n"
    assert fmt("domain d type a type b : a", "d.cpsd") == "domain d\ntype a\ntype b : a\n"
    # a `#` in a description is text, and comments keep their own characters
    text = 'scenario s\nnovelty n "a # b" {}  #\ttab and ünïcode\n'
    assert fmt(text) == text


def test_fmt_rewrites_and_check_reports(tmp_path, capsys):
    messy, clean = tmp_path / "messy.cps", tmp_path / "clean.cps"
    messy.write_text(CARELESS, encoding="utf-8")
    clean.write_text(CANONICAL, encoding="utf-8")

    assert main(["fmt", "--check", str(messy), str(clean)]) == 1
    out = capsys.readouterr().out
    assert f"{messy}: would be reformatted" in out and str(clean) not in out
    assert messy.read_text(encoding="utf-8") == CARELESS  # --check writes nothing

    assert main(["fmt", "--diff", str(messy)]) == 0
    diff = capsys.readouterr().out
    assert diff.startswith(f"--- {messy}\n+++ {messy} (formatted)\n")
    assert "\n-scenario   style\n" in diff and "\n+scenario style\n" in diff
    assert messy.read_text(encoding="utf-8") == CARELESS

    assert main(["fmt", str(messy), str(clean)]) == 0
    assert capsys.readouterr().out == f"{messy}: reformatted\n"
    assert messy.read_text(encoding="utf-8") == CANONICAL
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []  # no temporary file left
    assert main(["fmt", "--check", str(messy), str(clean)]) == 0


def test_fmt_keeps_a_files_mode_and_its_symbolic_link(tmp_path, capsys):
    target, link = tmp_path / "real.cps", tmp_path / "link.cps"
    target.write_text(CARELESS, encoding="utf-8")
    target.chmod(0o640)
    link.symlink_to(target.name)
    assert main(["fmt", str(link)]) == 0
    assert link.is_symlink() and target.read_text(encoding="utf-8") == CANONICAL
    assert stat.S_IMODE(target.stat().st_mode) == 0o640


def test_a_file_with_syntax_errors_is_not_formatted(tmp_path, capsys):
    broken = tmp_path / "broken.cps"
    text = CARELESS.replace("location loc_a=(0.50,0.00)", "location loc_a=(0.50 0.00)")
    broken.write_text(text, encoding="utf-8")
    assert main(["fmt", str(broken)]) == 1
    err = capsys.readouterr().err
    assert f"{broken}:7:22: error: unexpected `0.00`" in err
    assert f"{broken}: not formatted (syntax errors)" in err
    assert broken.read_text(encoding="utf-8") == text
    assert main(["fmt", "--check", str(broken)]) == 1
    assert main(["fmt", str(tmp_path / "missing.cps"), str(broken)]) == 2
    assert "missing.cps: no such file" in capsys.readouterr().err


# ---- property: any text that loads formats to a text that loads to the same model -------
TOKEN = re.compile(r'#[^\n]*|"[^"\n]*"|:=|\*=|\+-|\.\.|[<>]=|[-+]?[0-9][A-Za-z0-9_.]*|[A-Za-z0-9_.]+|\S')
SEPARATORS = [" ", "  ", "\t", "\n", "\n\n\n", "\r\n", " # a comment\n", "\n  # its own line\n  ", "\n    "]


@st.composite
def respaced_source(draw) -> tuple[str, str]:
    """A shipped text, perhaps with a token deleted, duplicated or swapped, and re-spaced at random."""
    name = draw(st.sampled_from(sorted(SOURCES)))
    rnd = draw(st.randoms(use_true_random=False))
    parts = re.split(f"({TOKEN.pattern})", SOURCES[name])  # gap, token, gap, token, ..., gap
    gaps, tokens = parts[0::2], parts[1::2]
    for _ in range(draw(st.integers(0, 2))):
        i, j = rnd.randrange(len(tokens)), rnd.randrange(len(tokens))
        kind = rnd.choice(["delete", "duplicate", "swap"])
        if kind == "delete" and not tokens[i].startswith("#"):
            tokens[i] = ""
        elif kind == "duplicate":
            tokens[i] = tokens[i] + " " + tokens[i]
        else:
            tokens[i], tokens[j] = tokens[j], tokens[i]
    share = draw(st.sampled_from([0.05, 0.3, 1.0]))
    out = [gaps[0]]
    for tok, gap in zip(tokens, gaps[1:]):
        out.append(tok)
        out.append(rnd.choice(SEPARATORS) if rnd.random() < share and not tok.startswith("#") else gap)
    return name, "".join(out)


def _load(root, name: str, text: str):
    """The model of `text` standing as the shipped file `name` (a module through burner.cps), or its errors."""
    if name.endswith(".cpsd"):
        (root / "domains" / name).write_text(text, encoding="utf-8")
        main_file = root / "scenarios" / "burner.cps"
        main_file.write_text(SOURCES["burner.cps"], encoding="utf-8")
    else:
        (root / "domains" / "kitchen.cpsd").write_text(SOURCES["kitchen.cpsd"], encoding="utf-8")
        main_file = root / "scenarios" / name
        main_file.write_text(text, encoding="utf-8")
    try:
        return plain(load(main_file))
    except LangError as e:
        return sorted(d.message for d in e.diagnostics)


@pytest.fixture(scope="module")
def fuzz_root(tmp_path_factory):
    root = tmp_path_factory.mktemp("fmt-fuzz")
    (root / "scenarios").mkdir()
    (root / "domains").mkdir()
    return root


@settings(max_examples=150, deadline=None, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(respaced_source())
def test_formatting_never_changes_what_a_text_means(fuzz_root, case):
    name, text = case
    out, diags = format_text(text, name)
    if diags:
        assert out is None and diags == parse_text(text, name)[1]
        return
    assert format_text(out, name)[0] == out
    assert _load(fuzz_root, name, out) == _load(fuzz_root, name, text)


def test_the_fuzzed_texts_often_parse():
    # the property is not vacuous: many drawn texts are formatted, not refused (20 of the 100 draws with
    # the library of 2026-12-20; which texts are drawn shifts as scenarios are added, so the bound is loose)
    seen = []

    @settings(max_examples=100, database=None, derandomize=True, deadline=None, suppress_health_check=[HealthCheck.too_slow])
    @given(respaced_source())
    def collect(case):
        seen.append(not parse_text(case[1], case[0])[1])

    collect()
    assert sum(seen) >= len(seen) // 10
