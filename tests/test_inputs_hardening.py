"""Inputs that are not what they claim (issue 24): a FIFO, /dev/zero or a huge file given as
any input file, duplicate YAML keys, a bench resumed on a changed world, PDDL keywords as
names, control and bidi characters in user text, a novelty moving both limits of a joint."""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import threading
from pathlib import Path

import pytest

from conftest import lower_names, strict_domain, strict_problem
from cpsdsl.cli import main

pytestmark = pytest.mark.integration

HEAVY = Path("scenarios/heavy_cover.cps")
RULES = Path("scenarios/kitchen.rules.yaml")


def cli(capsys, *argv: str) -> tuple[int, str, str]:
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


@contextlib.contextmanager
def fifo_at(path: Path):
    """A FIFO at `path`; should a reader open it (the bug), a writer appears after a few seconds
    and closes at once, so the reader sees an empty file and the test fails instead of hanging.
    Removed afterwards: the suite's own checks after each test read the run directories left."""
    os.mkfifo(path)
    stop = threading.Event()

    def unblock():
        while not stop.wait(3.0):
            try:
                os.close(os.open(path, os.O_WRONLY | os.O_NONBLOCK))  # ENXIO while nobody reads
            except OSError:
                continue

    watchdog = threading.Thread(target=unblock, daemon=True)
    watchdog.start()
    try:
        yield path
    finally:
        stop.set()
        watchdog.join()
        if path.is_fifo():
            path.unlink()


@pytest.fixture
def fifo(tmp_path):
    with fifo_at(tmp_path / "input.cps") as path:
        yield path


def commands(path: Path, tmp: Path) -> dict[str, list]:
    """Every command that reads `path`, as the file it reads."""
    return {
        "check": ["check", path],
        "fmt": ["fmt", "--diff", path],
        "compile": ["compile", path],
        "diff": ["diff", path, path],
        "fmt-pddl": ["fmt-pddl", path],
        "--rules": ["run", HEAVY, "--backend", "symbolic", "--rules", path, "--out", tmp / "run"],
        "bench --rules": ["bench", HEAVY, "--world-backend", "symbolic", "--rules", path, "--out", tmp / "bench"],
    }


@pytest.mark.parametrize("command", list(commands(Path("x"), Path("y"))))
def test_a_fifo_is_refused_unopened_by_every_reader(capsys, tmp_path, fifo, command):
    code, _, err = cli(capsys, *commands(fifo, tmp_path)[command])
    assert code == 2 and f"{fifo}: not a regular file (a FIFO)" in err and "Traceback" not in err, err
    assert not (tmp_path / "run").exists() and not (tmp_path / "bench").exists()


@pytest.mark.parametrize("command", list(commands(Path("x"), Path("y"))))
def test_dev_zero_is_refused_by_every_reader(capsys, tmp_path, command):
    code, _, err = cli(capsys, *commands(Path("/dev/zero"), tmp_path)[command])
    assert code == 2 and "/dev/zero: not a regular file (a character device)" in err, err


def test_the_python_api_and_knowledge_refuse_a_fifo(tmp_path, fifo, capsys):
    import cpsdsl

    with pytest.raises(cpsdsl.InputError, match="not a regular file"):
        cpsdsl.load(fifo)
    knowledge = tmp_path / "k"
    knowledge.mkdir()
    for name in ("domain.learned.pddl", "controllers.yaml"):
        os.mkfifo(knowledge / name)
    code, _, err = cli(capsys, "run", HEAVY, "--backend", "symbolic", "--knowledge", knowledge, "--out", tmp_path / "r")
    assert code == 2 and "not a run directory (no domain.learned.pddl)" in err, err


@pytest.mark.parametrize("suffix, limit", [(".cps", "1 MiB"), (".pddl", "8 MiB"), (".yaml", "8 MiB")])
def test_a_file_over_its_cap_is_refused(capsys, tmp_path, suffix, limit):
    from cpsdsl.io import MAX_SOURCE_BYTES, MAX_YAML_BYTES, NotReadable, load_yaml, read_input
    from cpsdsl.pddl.read import MAX_PDDL_BYTES

    big = tmp_path / f"big{suffix}"
    cap = {".cps": MAX_SOURCE_BYTES, ".pddl": MAX_PDDL_BYTES, ".yaml": MAX_YAML_BYTES}[suffix]
    with open(big, "wb") as f:
        f.truncate(cap + 1)  # sparse: no disk, no time
    if suffix == ".yaml":
        with pytest.raises(NotReadable, match=f"larger than the {limit} cpsdsl reads"):
            load_yaml(big)
        return
    code, _, err = cli(capsys, "check" if suffix == ".cps" else "fmt-pddl", big)
    assert code == 2 and (f"{limit} cpsdsl reads" in err), err
    assert read_input(big, cap + 1) == bytes(cap + 1)  # at its cap a file is read whole


# ---- duplicate YAML keys ------------------------------------------------------------------------

@pytest.mark.parametrize("text, where", [
    ('push:\n  - when: {target.mass: ">= 3"}\n    then: stuck\npush:\n  - then: fail\n', "line 4, column 1: duplicate key 'push' (first at line 1"),
    ('push:\n  - when: {rate: "< 1 cm/s", rate: "> 2 cm/s"}\n    then: stuck\n', "line 2, column 30: duplicate key 'rate' (first at line 2"),
    ('push:\n  - when: {rate: "< 1 cm/s"}\n    then: stuck\n    then: fail\n', "line 4, column 5: duplicate key 'then' (first at line 3"),
])
def test_a_duplicate_key_in_a_rules_file_is_a_located_error(capsys, tmp_path, text, where):
    rules = tmp_path / "dup.rules.yaml"
    rules.write_text(text)
    code, _, err = cli(capsys, "run", HEAVY, "--backend", "symbolic", "--rules", rules, "--out", tmp_path / "run")
    assert code == 2 and err == f"cpsdsl: error: {rules}: not a rules file ({where}; give each key once))\n", err


def test_a_duplicate_key_in_controllers_yaml_is_refused(tmp_path):
    from cpsdsl.rundir.read import read_controllers
    from cpsdsl.diagnostics import InputError

    path = tmp_path / "controllers.yaml"
    path.write_text("controllers:\n  push: {base: push}\n  push: {base: pick}\n")
    with pytest.raises(InputError, match="line 3, column 3: duplicate key 'push'"):
        read_controllers(path)
    path.write_text("controllers:\n  push: {base: push}\n  pick: {base: pick}\n")  # distinct keys still read
    assert set(read_controllers(path)) == {"push", "pick"}


# ---- bench --resume on a changed world ----------------------------------------------------------

def test_bench_resume_refuses_a_scenario_or_rules_file_changed_at_the_same_path(capsys, tmp_path):
    scenario, rules, out = tmp_path / "heavy.cps", tmp_path / "k.rules.yaml", tmp_path / "bench"
    shutil.copy(HEAVY, scenario)
    shutil.copy(RULES, rules)
    out.mkdir()
    row = {"scenario": "heavy_cover", "novelty": "heavier", "delta": 10, "trial": 0, "seed": 7, "jitter_seed": 8,
           "strategy": "paper", "status": "ok", "error": "", "solved": True, "end": "solved", "noe": 2,
           "episodes": 3, "tac_sim_s": 41.5, "exec_sim_s": 20.0, "explore_sim_s": 21.5, "variant_executions": 6,
           "variant_executions_to_success": 5, "success_actions": ["push_orientation_90"], "learned": 1,
           "learned_emitted": 1, "planning_wall_s": 0.4, "reset_wall_s": 0.1, "wall_s": 12.0, "host": "h"}
    (out / "trials.jsonl").write_text(json.dumps(row) + "\n")
    (out / "bench.json").write_text(json.dumps({"world": "symbolic", "rules": str(rules.resolve()), "options": {}}))
    bench = ("bench", scenario, "--world-backend", "symbolic", "--rules", rules, "--trials", "1", "--delta", "10",
             "--out", out, "--resume")

    def resume() -> str:
        code, _, err = cli(capsys, *bench)
        assert code == 2, err
        return err

    # a directory from before the digests: nothing to compare; the row's seed (7) is what stops it
    assert "another --seed" in resume()
    assert set(json.loads((out / "bench.json").read_text())["inputs"]) == {"scenarios", "rules"}
    scenario.write_text(scenario.read_text() + "\n# a comment changes no world\n")
    assert "another --seed" in resume()
    scenario.write_text(scenario.read_text().replace("cover.mass = 6.0", "cover.mass = 7.0"))
    assert f"{out}: scenario `heavy_cover` has changed since this directory's trials were run" in resume()
    scenario.write_text(scenario.read_text().replace("cover.mass = 7.0", "cover.mass = 6.0"))
    rules.write_text(rules.read_text().replace('">= 3"', '">= 2"', 1))
    assert f"the rules file {rules.resolve()} has changed" in resume()


# ---- PDDL keywords as names ---------------------------------------------------------------------

NAMES_SCENARIO = """scenario {S}

type {T}
predicate {P}(o: {T}, l: location) := near(o, l, 0.05)
action {A}(o: {T}, from: location)
  controller push(target = o)
  pre {P}(o, from)
  eff not {P}(o, from)

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5
location {L} = (0.50, 0.00)
entity {E} : {T} box(0.09, 0.07, 0.02) mass 0.5 friction 0.5 at {L}
goal not {P}({E}, {L})
"""


def pddl_grammar_keywords() -> set[str]:
    """The words both PDDL grammars reserve that a scenario's name (`[a-z][a-z0-9_]*`) can spell."""
    import re

    from pddl.parser.symbols import ALL_SYMBOLS

    import cpsdsl.pddl.read as reader

    ours = set(re.findall(r'"([a-z][a-z-]*)"i', reader.GRAMMAR.read_text()))
    return {w for w in ALL_SYMBOLS | ours if re.fullmatch(r"[a-z][a-z0-9_]*", w)}


def test_the_keyword_list_is_both_grammars_keywords():
    from cpsdsl.lang.check.context import PDDL_KEYWORDS

    assert PDDL_KEYWORDS == pddl_grammar_keywords() | {"number"}


def _names():
    """Six names, one of them (in about half the examples) a PDDL keyword."""
    from hypothesis import strategies as st

    from cpsdsl.lang.check.context import PDDL_KEYWORDS

    name = lower_names(7)
    keyword = st.tuples(st.sampled_from("STPALE"), st.sampled_from(sorted(PDDL_KEYWORDS)))
    return st.tuples(st.fixed_dictionaries({k: name for k in "STPALE"}), st.none() | keyword).map(
        lambda d: d[0] | dict([d[1]]) if d[1] else d[0])


def test_every_name_the_checker_accepts_compiles_to_pddl_the_strict_parser_reads():
    from hypothesis import given, settings

    from cpsdsl import compile
    from cpsdsl.lang.check import analyse
    from cpsdsl.lang.check.context import PDDL_KEYWORDS

    seen = {"refused": 0, "compiled": 0}

    @settings(max_examples=60, deadline=None, database=None)
    @given(_names())
    def prop(names):
        text = NAMES_SCENARIO.format(**names)
        model, report = analyse("names.cps", text=text)
        keywords = {v for v in names.values() if v in PDDL_KEYWORDS}
        if keywords:
            assert model is None, names
            said = {d.message.split("`")[1] for d in report.errors if "is a PDDL keyword and cannot name" in d.message}
            assert said, report.render()
            assert said <= keywords
            seen["refused"] += 1
        elif model is not None:
            domain, problem = compile(model)
            strict_domain(domain)
            strict_problem(problem)
            seen["compiled"] += 1

    prop()
    assert seen["refused"] >= 10 and seen["compiled"] >= 10, seen  # both sides drawn


def test_a_keyword_name_is_a_located_error_with_a_hint(capsys, tmp_path):
    path = tmp_path / "kw.cps"
    path.write_text(NAMES_SCENARIO.format(S="s", T="t", P="p", A="a", L="define", E="and"))  # `at define` too
    code, _, err = cli(capsys, "check", path)
    assert code == 1, err
    assert f"{path}:12:10: error: `define` is a PDDL keyword and cannot name a location" in err
    assert f"{path}:13:8: error: `and` is a PDDL keyword and cannot name an entity" in err
    assert "hint: the compiled PDDL would not parse; rename it, e.g. `and_entity`" in err
    assert "unknown" not in err and err.endswith("2 errors\n")  # its uses are not reported again


# ---- user text shown inert ------------------------------------------------------------------------

HOSTILE = "\x1b]0;pwned\x07\x1b[2J\rFAKE \u202eevil\x9b"  # retitle, clear, overwrite, reverse, C1 CSI


def test_terminal_text_escapes_every_control_and_keeps_lines():
    from cpsdsl.diagnostics import inert

    assert inert(HOSTILE) == "\\x1b]0;pwned\\x07\\x1b[2J\\x0dFAKE \\u202eevil\\x9b"
    assert inert("a\n\tb é 中") == "a\n\tb é 中"
    assert inert(inert(HOSTILE)) == inert(HOSTILE)


def _controls(text: str) -> set[str]:
    return {ch for ch in text if not ch.isprintable() and ch not in "\n\t"}


def test_fmt_diff_check_and_errors_show_user_text_inert(capsys, tmp_path):
    path = tmp_path / f"x{HOSTILE[:9]}.cps"
    path.write_text(f"#{HOSTILE}   \n" + HEAVY.read_text())  # trailing blanks: fmt changes that line
    code, out, err = cli(capsys, "fmt", "--diff", path)
    assert code == 0 and not _controls(out + err), repr(out + err)
    assert "\\x1b]0;pwned\\x07\\x1b[2J\\x0dFAKE \\u202eevil\\x9b   \n" in out  # one line, as the file has it
    code, out, err = cli(capsys, "check", path)
    assert code == 0 and not _controls(out + err) and "x\\x1b]0;pwned.cps: ok" in out, repr(out)
    path.write_text(f"scenario s\n{HOSTILE}\n")
    code, out, err = cli(capsys, "check", path)
    assert code == 1 and not _controls(out + err), repr(err)
    code, _, err = cli(capsys, "diff", tmp_path / f"no{HOSTILE}.pddl", tmp_path / "b.pddl")
    assert code == 2 and not _controls(err) and "no\\x1b]0;pwned" in err, repr(err)


def test_a_page_isolates_bidi_controls_in_user_text():
    from cpsdsl.pages import _env

    page = _env().from_string('<p title="{{ d }}">The world of <b>{{ d }}</b>: solved.</p>')
    html = page.render(d="a\u2069\u202eevil\u2066")
    # each value in an isolate of its own; its stray PDI dropped, its overrides closed inside it
    assert html == ('<p title="\u2068a\u202eevil\u2066\u2069\u202c\u2069">The world of '
                    '<b>\u2068a\u202eevil\u2066\u2069\u202c\u2069</b>: solved.</p>')
    assert page.render(d="heavy_cover") == '<p title="heavy_cover">The world of <b>heavy_cover</b>: solved.</p>'


# ---- a novelty's changes together; what a module needs -------------------------------------------

DRAWER = Path("scenarios/workshop_jammed_drawer.cps")


@pytest.mark.parametrize("changes, error", [
    ("drawer1.slide.lower = -0.05\n  drawer1.slide.upper = 0.0", None),  # each alone against [0, 0.12]: upper 0 fails
    ("drawer1.slide.upper = 0.0\n  drawer1.slide.lower = -0.05", None),  # in either order
    ("drawer1.slide.upper = 0.3\n  drawer1.slide.upper *= 4", "20:26: error: after the novelty, joint `slide` would have limits [0, 1.2]"),
    ("drawer1.slide.lower = 0.05\n  drawer1.slide.friction = 3", "19:25: error: after the novelty, joint `slide` would have limits [0.05, 0.12]"),
])
def test_a_novelty_s_joint_changes_are_checked_together(tmp_path, changes, error):
    from cpsdsl.lang.check import analyse

    path = tmp_path / "drawer.cps"
    path.write_text(DRAWER.read_text().replace("  drawer1.slide.friction = 70\n", f"  drawer1.slide.friction = 70\n  {changes}\n"))
    model, report = analyse(path)
    if error is None:
        assert model is not None, report.render()
        joint = model.world(model.default_novelty()).entity("drawer1").joint("slide")
        assert (joint.lower, joint.upper) == (-0.05, 0.0)
    else:
        assert model is None and f"{path}:{error}" in report.render(), report.render()


def test_a_module_checked_alone_says_its_scenario_declares_the_world(capsys, tmp_path):
    module = tmp_path / "shelfy.cpsd"
    module.write_text("domain shelfy\ntype item\npredicate stored(o: item) := inside(o, shelf)\n")
    code, _, err = cli(capsys, "check", module)
    assert code == 1 and f"{module}:3:40: error: unknown variable or object `shelf` in `inside`" in err
    assert "hint: a domain module declares no world: if `shelf` is a region of the scenario that uses this module, " \
           "check that scenario (`cpsdsl check SCENARIO.cps`)" in err, err
    (tmp_path / "s.cps").write_text(
        "scenario s\nuse shelfy\nrobot panda at (0.0, 0.0)\n"
        "table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5\n"
        "region shelf = (0.4, -0.1) .. (0.6, 0.1)\nentity cup : item box(0.05, 0.05, 0.05) mass 0.5 at (0.5, 0.0)\n"
        "goal stored(cup)\n")
    code, out, err = cli(capsys, "check", tmp_path / "s.cps")
    assert code == 0, err


def test_a_keyword_location_is_reported_once_not_again_where_it_is_used(capsys, tmp_path):
    path = tmp_path / "kw.cps"
    path.write_text(NAMES_SCENARIO.format(S="s", T="t", P="p", A="a", L="define", E="cup"))  # cup stands `at define`
    code, _, err = cli(capsys, "check", path)
    assert code == 1 and "unknown" not in err and err.endswith("\n1 error\n"), err


def test_a_knowledge_lessons_file_over_its_cap_is_refused_naming_it(tmp_path, capsys):
    """lessons.json, read back by --knowledge, goes through the one capped reader too."""
    import shutil

    from cpsdsl.cps.lessons import MAX_EVIDENCE_BYTES

    rules = "scenarios/kitchen.rules.yaml"
    code, _, _ = cli(capsys, "run", HEAVY, "--backend", "symbolic", "--rules", rules, "--out", tmp_path / "run")
    assert code == 0 and (tmp_path / "run" / "lessons.json").is_file()
    knowledge = tmp_path / "k"
    shutil.copytree(tmp_path / "run", knowledge)
    with open(knowledge / "lessons.json", "wb") as f:
        f.truncate(MAX_EVIDENCE_BYTES + 1)  # sparse
    code, _, err = cli(capsys, "run", HEAVY, "--backend", "symbolic", "--rules", rules, "--knowledge", knowledge,
                       "--out", tmp_path / "again")
    assert code == 2 and "lessons.json" in err and "larger than the 64 MiB cpsdsl reads" in err, err


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """A finished symbolic run and a one-trial bench of heavy_cover, copied by each test that
    puts a FIFO in place of one of their files."""
    root = tmp_path_factory.mktemp("finished")
    assert main(["run", str(HEAVY), "--backend", "symbolic", "--rules", str(RULES), "--out", str(root / "run")]) == 0
    assert main(["bench", str(HEAVY), "--world-backend", "symbolic", "--rules", str(RULES), "--trials", "1",
                 "--out", str(root / "bench")]) == 0
    return root


@pytest.mark.parametrize("where, name, argv", [
    ("run", "summary.json", ["report", "{dir}", "--out", "{tmp}/page.html"]),
    ("run", "trace.jsonl", ["report", "{dir}", "--out", "{tmp}/page.html"]),
    ("run", "scenario.cps", ["report", "{dir}", "--out", "{tmp}/page.html"]),
    ("run", "lessons.json", ["run", str(HEAVY), "--backend", "symbolic", "--rules", str(RULES), "--knowledge", "{dir}",
                             "--out", "{tmp}/again"]),
    ("bench", "bench.json", ["report", "{dir}"]),
    ("bench", "bench.json", ["bench", str(HEAVY), "--world-backend", "symbolic", "--rules", str(RULES), "--trials", "1",
                             "--out", "{dir}", "--resume"]),
])
def test_a_fifo_among_a_run_s_or_bench_s_own_files_is_an_error_naming_it(capsys, tmp_path, finished, where, name,
                                                                          argv):
    """What cpsdsl wrote and reads back goes through the one reader of regular files too: a FIFO
    put there (by a user, a sync tool) is refused unopened, naming it, never a hang or silently
    left out (a lessons.json that is not a file used to be ignored: knowledge lost without a word)."""
    folder = tmp_path / where
    shutil.copytree(finished / where, folder)
    (folder / name).unlink()
    with fifo_at(folder / name):
        code, _, err = cli(capsys, *[a.format(dir=folder, tmp=tmp_path) for a in argv])
    assert code == 2 and str(folder / name) in err and "not a regular file" in err and "Traceback" not in err, err


def test_a_figure_is_written_whole_over_whatever_held_its_name(capsys, tmp_path, finished):
    """Figures are drawn in memory and renamed into place (a killed report leaves no half figure);
    a FIFO at a figure's name is replaced, not written into (which failed: 'not seekable')."""
    from cpsdsl.bench.report import FIGURE_2

    folder = tmp_path / "bench"
    shutil.copytree(finished / "bench", folder)
    figure = (folder / FIGURE_2).with_suffix(".png")
    figure.unlink()
    with fifo_at(figure):
        code, _, err = cli(capsys, "report", folder)
    assert code == 0, err
    assert figure.is_file() and figure.read_bytes().startswith(b"\x89PNG")
    assert not [p for p in folder.iterdir() if p.name.startswith(".")]


@pytest.mark.unit
def test_a_runs_learned_module_too_large_or_a_fifo_is_said_not_read_by_diff(tmp_path):
    """What a run's learned predicates mean (`cpsdsl diff`) is read from learned.cpsd with the cap
    every source has: a sparse 2 MiB file is refused in place of the meaning, a FIFO never opened."""
    from cpsdsl.rundir.read import learned_meanings

    with open(tmp_path / "learned.cpsd", "wb") as f:
        f.truncate(2 * 2**20)
    (said,) = learned_meanings(tmp_path).values()
    assert "does not read" in said and "larger than the 1 MiB" in said, said
    (tmp_path / "learned.cpsd").unlink()
    with fifo_at(tmp_path / "learned.cpsd"):
        assert learned_meanings(tmp_path) == {}
