"""The Python API (`import cpsdsl`, docs/api.md): the session in the docs runs as written,
and each function does what the page says, errors included.  Real runs on the symbolic
backend; no mocks."""

import ast
import dataclasses
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import cpsdsl
from cpsdsl import events
from cpsdsl.rundir.layout import FORMAT
from cpsdsl.rundir.write import _round
from cpsdsl.rundir.layout import RUN_FILES
from conftest import ROOT

pytestmark = pytest.mark.integration

API_DOC = ROOT / "docs" / "api.md"
RULES = ROOT / "scenarios" / "kitchen.rules.yaml"
HEAVY = ROOT / "scenarios" / "heavy_cover.cps"


def doc_section(title: str) -> str:
    text = API_DOC.read_text(encoding="utf-8")
    return text.split(f"\n## {title}\n", 1)[1].split("\n## ", 1)[0]


def table(section: str) -> dict[str, list[str]]:
    """First column -> the `names` in the second, of each row of the section's table."""
    rows = {}
    for line in doc_section(section).splitlines():
        if line.startswith("| `"):
            cells = line.split("|")
            rows[cells[1].strip().strip("`")] = re.findall(r"`([^`]+)`", cells[2])
    return rows


def constructed_events() -> set[str]:
    """The `cpsdsl.events` classes the code makes an event of (`events.Variant(...)`) anywhere."""
    found = set()
    for path in sorted((ROOT / "cpsdsl").rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                    and isinstance(node.func.value, ast.Name) and node.func.value.id == "events"
                    and node.func.attr[0].isupper()):  # a class, not a list called events
                assert all(k.arg for k in node.keywords), f"{path}:{node.lineno}: name an event's fields"
                found.add(node.func.attr)
    assert found, "no events.X(...) found in cpsdsl: has the agent's emitter moved?"
    return found


def rows(section: str) -> dict[str, dict[str, str]]:
    """First column -> {header: cell} of each row of the section's table."""
    lines = [line for line in doc_section(section).splitlines() if line.startswith("|")]
    header = [c.strip() for c in lines[0].strip("|").split("|")]
    return {cells[0].strip("`"): dict(zip(header[1:], cells[1:]))
            for cells in ([c.strip() for c in line.strip("|").split("|")] for line in lines[2:])}


@pytest.fixture(scope="module")
def heavy_run(tmp_path_factory) -> Path:
    """One finished run directory to read back (heavy cover, informed, symbolic: about a second)."""
    out = tmp_path_factory.mktemp("api") / "heavy"
    cpsdsl.run(cpsdsl.load(HEAVY), "heavier", options=cpsdsl.Options(strategy="informed"), out=out,
               backend="symbolic", rules=RULES)
    return out


def copy_run(run: Path, to: Path) -> Path:
    shutil.copytree(run, to)
    return to


# ---- the docs ----------------------------------------------------------------------------------

def test_the_session_in_the_docs_runs(tmp_path, monkeypatch, capsys):
    """Every ```python block of docs/api.md, in order, from a folder laid out like the checkout."""
    blocks = re.findall(r"^```python\n(.*?)^```$", API_DOC.read_text(encoding="utf-8"), re.S | re.M)
    assert blocks
    for name in ("scenarios", "domains"):
        (tmp_path / name).symlink_to(ROOT / name)
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    for block in blocks:
        exec(compile(block, str(API_DOC), "exec"), namespace)
    assert (tmp_path / "runs/heavy/summary.json").is_file()
    out = capsys.readouterr().out
    shown = [m for block in blocks for m in re.findall(r"^\s*print\(.*\)\s+# (.+)$", block, re.M) if "..." not in m]
    assert len(shown) >= 3 and all(line in out for line in shown), (shown, out)  # what the comments say it prints


def test_the_readme_example_runs(tmp_path, monkeypatch, capsys):
    section = (ROOT / "README.md").read_text(encoding="utf-8").split("\n## Python API\n", 1)[1].split("\n## ", 1)[0]
    (block,) = re.findall(r"^```python\n(.*?)^```$", section, re.S | re.M)
    for name in ("scenarios", "domains"):
        (tmp_path / name).symlink_to(ROOT / name)
    monkeypatch.chdir(tmp_path)
    exec(compile(block, "README.md", "exec"), {})
    assert "push_orientation_120" in capsys.readouterr().out


def test_every_public_name_and_option_is_documented():
    text = API_DOC.read_text(encoding="utf-8")
    named = {n for cell in table("Names") for n in re.findall(r"[A-Za-z]+", cell)}
    for name in cpsdsl.__all__:
        assert f"\n### `cpsdsl.{name}(" in text or name in named, f"{name} is not in docs/api.md"
        assert getattr(cpsdsl, name) is not None
    assert set(table("Options")) == {f.name for f in dataclasses.fields(cpsdsl.Options)}
    with pytest.raises(AttributeError):
        cpsdsl.no_such_name


def test_every_event_kind_is_documented_and_emitted_somewhere():
    documented = rows("Events")
    assert list(documented) == list(events.KINDS), "docs/api.md's Events table: one row per kind, in KINDS' order"
    for kind, row in documented.items():
        k = events.KINDS[kind]
        assert row == {"class": f"`{k.__name__}`", "traced": "yes" if k.TRACED else "no",
                       "fields": ", ".join(f"`{f.name}`" for f in events.record_fields(k)),
                       "when": " ".join((k.__doc__ or "").split())}, kind
    assert constructed_events() == {k.__name__ for k in events.KINDS.values()}, "an event kind nobody emits"


def test_import_is_cheap_and_a_symbolic_run_never_loads_pybullet(tmp_path):
    code = f"""
import sys, cpsdsl
heavy = {{m.split(".")[0] for m in sys.modules}} & {{"numpy", "lark", "yaml", "pybullet", "rich"}}
assert not heavy and "cpsdsl.lang" not in sys.modules, heavy
model = cpsdsl.load({str(HEAVY)!r})
assert cpsdsl.run(model, "heavier", backend="symbolic", rules={str(RULES)!r})["solved"]
assert "pybullet" not in sys.modules
"""
    proc = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert list(tmp_path.iterdir()) == []  # out=None writes nothing


# ---- load, loads, compile, open_world ------------------------------------------------------------

def test_loads_is_load_of_the_same_text():
    text = HEAVY.read_text()
    assert cpsdsl.compile(cpsdsl.loads(text, name=str(HEAVY)), "heavier") == cpsdsl.compile(cpsdsl.load(HEAVY), "heavier")


def test_loads_locates_diagnostics_under_its_name_and_searches_its_path(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # no domains/ here, and cpsdsl's library has no `mine`: it needs the path
    (tmp_path / "lib").mkdir()
    (tmp_path / "lib" / "mine.cpsd").write_text((ROOT / "domains" / "kitchen.cpsd").read_text().replace(
        "domain kitchen", "domain mine"))
    text = "scenario s\nuse mine\ngaol at(cup, loc_a)\n"
    with pytest.raises(cpsdsl.LangError) as e:
        cpsdsl.loads(text.replace("gaol", "goal"), name="mine.cps")
    first = e.value.diagnostics[0]
    assert (first.file, first.line, first.col) == ("mine.cps", 2, 5) and "no domain module `mine`" in first.message
    with pytest.raises(cpsdsl.LangError) as e:
        cpsdsl.loads(text, name="mine.cps", path=[tmp_path / "lib"])
    assert [(d.file, d.line, d.col, d.message) for d in e.value.diagnostics] == [("mine.cps", 3, 1, "unexpected `gaol`")]
    assert e.value.render().startswith("mine.cps:3:1: error: unexpected `gaol`\n    gaol at(cup, loc_a)\n    ^")
    model = cpsdsl.loads(HEAVY.read_text(), name="mine.cps", path=[ROOT / "domains"])
    assert model.name == "heavy_cover" and cpsdsl.compile(model)[0].splitlines()[0].endswith("from mine.cps")


def test_load_of_a_missing_file_is_an_input_error(tmp_path):
    with pytest.raises(cpsdsl.InputError, match="no such file"):
        cpsdsl.load(tmp_path / "none.cps")


def test_compile_writes_the_golden_files_and_refuses_an_unknown_novelty():
    golden = ROOT / "tests/golden/heavy_cover"
    model = cpsdsl.load(HEAVY)
    assert cpsdsl.compile(model, "heavier") == ((golden / "domain.pddl").read_text(), (golden / "problem.pddl").read_text())
    assert cpsdsl.compile(model)[1] == (golden / "problem.original.pddl").read_text()
    with pytest.raises(cpsdsl.InputError, match=r"no novelty `lighter` \(it has: heavier\)"):
        cpsdsl.compile(model, "lighter")


def test_open_world_opens_a_backend_and_refuses_options_it_does_not_take():
    from cpsdsl.model import Fact

    model = cpsdsl.load(HEAVY)
    world = cpsdsl.open_world(model, "heavier", "symbolic", rules=RULES)
    try:
        assert Fact("at", ("cover", "loc_a")) in world.observe() and world.objects()["cover"] == "lid"
        push = model.action("push")
        assert world.execute(push, ("cover", "loc_a"), {}).ok
        assert Fact("at", ("cover", "loc_a")) in world.observe()  # 6 kg: the rules say the default push stalls
    finally:
        world.close()
    for kwargs, message in (({"backend": "pybullet", "rules": RULES}, "symbolic backend"),
                            ({"backend": "symbolic", "gui": True}, "pybullet backend"),
                            ({"backend": "gazebo"}, r"unknown backend `gazebo` \(one of: mujoco, pybullet, symbolic\)")):
        with pytest.raises(cpsdsl.InputError, match=message):
            cpsdsl.open_world(model, **kwargs)
    with pytest.raises(cpsdsl.InputError, match="not a rules file"):
        cpsdsl.open_world(model, backend="symbolic", rules=HEAVY)


# ---- run -----------------------------------------------------------------------------------------

def test_run_calls_back_every_event_with_its_documented_fields(tmp_path):
    heard = []
    model = cpsdsl.load(ROOT / "scenarios/burner.cps")
    out = tmp_path / "burner"
    summary = cpsdsl.run(model, "needs_button", options=cpsdsl.Options(strategy="informed"), backend="symbolic",
                         rules=RULES, out=out, on_event=heard.append)
    assert summary["solved"] and summary["format"] == FORMAT
    # the burner, informed, meets every kind but a motion search's end (tests/test_motion.py has it), a
    # planner's refusal of a learned action, a finer search (narrow_window), a condition (tall_block) and
    # a later failure checked against an earlier discovery (tests/test_rest.py)
    assert {e.type for e in heard} == set(events.KINDS) - {"search_end", "unplannable", "refine", "conditioned",
                                                           "blame"}
    assert [(e.action, e.precondition) for e in heard if e.type == "revised"] == [("cook", "powered(h)")]
    # what was heard of the traced kinds is what the run wrote (floats to 6 places) and reads back, in order
    assert [e.raw for e in cpsdsl.read_run(out).events] == [
        json.loads(json.dumps(_round(e.record()))) for e in heard if e.TRACED]
    assert [type(e) for e in cpsdsl.read_run(out).events] == [type(e) for e in heard if e.TRACED]
    with pytest.raises(ValueError, match="no event kind 'plan'.*episode"):
        cpsdsl.read_run(out).of_type("plan")


def test_run_with_knowledge_and_out_writes_a_run_directory(heavy_run, tmp_path):
    summary = cpsdsl.run(cpsdsl.load(HEAVY), "heavier", out=tmp_path / "again", knowledge=heavy_run,
                         backend="symbolic", rules=RULES)
    assert summary["solved"] and summary["noe"] == 0 and summary["knowledge"] == str(heavy_run)
    assert all((tmp_path / "again" / name).is_file() for name in RUN_FILES)


@pytest.mark.parametrize("kwargs, message", [
    ({"options": {"strategy": "clever"}}, r"unknown strategy `clever` \(one of: informed, .*paper"),
    ({"options": {"grid": "fine"}}, "unknown grid `fine`"),
    ({"options": {"accept": "any"}}, "unknown accept `any`"),
    ({"emit": "some"}, r"unknown emit `some` \(one of: all, informative\)"),
    ({"novelty": "lighter"}, "no novelty `lighter`"),
    ({"backend": "symbolic", "knowledge": ROOT / "scenarios"}, "domain.learned.pddl: not a file"),
])
def test_run_refuses_bad_input_before_it_starts(tmp_path, kwargs, message):
    """Options with a bad field are refused as they are made (issue 24), before any run."""
    with pytest.raises(cpsdsl.InputError, match=message):
        if "options" in kwargs:
            kwargs = {**kwargs, "options": cpsdsl.Options(**kwargs["options"])}
        cpsdsl.run(cpsdsl.load(HEAVY), out=tmp_path / "run", **kwargs)
    assert not (tmp_path / "run" / "summary.json").exists()


# ---- read_run ------------------------------------------------------------------------------------

def test_read_run_gives_typed_records_of_what_the_run_wrote(heavy_run):
    run = cpsdsl.read_run(heavy_run)
    assert isinstance(run, cpsdsl.RunDir) and run.path == heavy_run and run.format == FORMAT
    assert run.summary == json.loads((heavy_run / "summary.json").read_text())
    lines = (heavy_run / "trace.jsonl").read_text().splitlines()
    assert [(e.line, e.raw) for e in run.events] == [(i, json.loads(x)) for i, x in enumerate(lines, 1)]
    first = run.events[0]
    assert (first.type, first.episode, first.incubation) == ("episode", 1, None)
    assert first.plan == ["push(cover, loc_a)"] and first["forced"] is None and first.get("error") is None
    with pytest.raises(AttributeError, match="`episode` events have no field `verdict`"):
        first.verdict
    with pytest.raises(dataclasses.FrozenInstanceError):
        first.type = "end"
    variant = run.of_type("variant")[0]
    assert variant.incubation == 1 and variant.verdict in ("accepted", "rejected")
    learned = {e.action for e in run.of_type("learned")}
    assert learned == set(run.summary["learned_actions"]) and learned <= set(run.controllers)
    assert run.controllers["push"] == {"skill": "push", "base": "push", "cost": 10,
                                       "settings": {"rate": 7.0, "orientation": 0.0, "movement_magnitude": 0.13}}
    assert run.learned_domain.text == (heavy_run / "domain.learned.pddl").read_text()
    assert set(run.summary["success_actions"]) <= {a.name for a in run.learned_domain.ir.actions}
    assert run.domain.ir.name == "kitchen" and run.domain.path == heavy_run / "domain.pddl"


def test_read_run_of_a_run_written_before_the_format_field(heavy_run, tmp_path):
    old = copy_run(heavy_run, tmp_path / "old")
    summary = json.loads((old / "summary.json").read_text())
    del summary["format"]
    (old / "summary.json").write_text(json.dumps(summary))
    assert cpsdsl.read_run(old).format == 0


def test_read_run_refuses_what_is_not_a_finished_run_naming_the_file(heavy_run, tmp_path):
    with pytest.raises(cpsdsl.InputError, match="no such run directory"):
        cpsdsl.read_run(tmp_path / "none")
    with pytest.raises(cpsdsl.InputError, match="not a directory"):
        cpsdsl.read_run(heavy_run / "summary.json")

    killed = copy_run(heavy_run, tmp_path / "killed")
    for name in set(RUN_FILES) - {"trace.jsonl"}:
        (killed / name).unlink()
    with pytest.raises(cpsdsl.InputError, match=r"not a finished run directory, it has no domain.pddl, .*summary.json"):
        cpsdsl.read_run(killed)
    from cpsdsl.rundir import read_events

    assert read_events(killed) == cpsdsl.read_run(heavy_run).events  # the trace alone still reads

    torn = copy_run(heavy_run, tmp_path / "torn")
    n = len((torn / "trace.jsonl").read_text().splitlines())
    with open(torn / "trace.jsonl", "a") as f:
        f.write('{"type": "episode", "epi')
    with pytest.raises(cpsdsl.InputError, match=rf"torn/trace.jsonl:{n + 1}: not a JSON record"):
        cpsdsl.read_run(torn)
    (torn / "trace.jsonl").write_text('["episode"]\n')
    with pytest.raises(cpsdsl.InputError, match=r"trace.jsonl:1: not a trace record"):
        cpsdsl.read_run(torn)

    newer = copy_run(heavy_run, tmp_path / "newer")
    summary = json.loads((newer / "summary.json").read_text())
    (newer / "summary.json").write_text(json.dumps({**summary, "format": FORMAT + 1}))
    with pytest.raises(cpsdsl.InputError, match=rf"format {FORMAT + 1}, but this cpsdsl reads formats up to {FORMAT}"):
        cpsdsl.read_run(newer)

    broken = copy_run(heavy_run, tmp_path / "broken")
    (broken / "domain.learned.pddl").write_text("(define (domain kitchen)\n  (:action\n")
    with pytest.raises(cpsdsl.InputError, match=r"broken/domain.learned.pddl:\d+:\d+: error"):
        cpsdsl.read_run(broken)
    (broken / "domain.learned.pddl").write_bytes((heavy_run / "domain.learned.pddl").read_bytes())
    (broken / "controllers.yaml").write_text("- a list\n")
    with pytest.raises(cpsdsl.InputError, match=r"controllers.yaml: expected a mapping `controllers:`"):
        cpsdsl.read_run(broken)


# ---- diff ----------------------------------------------------------------------------------------

def test_diff_of_a_run_directory_its_files_and_their_parsed_forms_agree(heavy_run):
    run = cpsdsl.read_run(heavy_run)
    by_dir = cpsdsl.diff(heavy_run)
    assert isinstance(by_dir, cpsdsl.Report) and not by_dir.equal and by_dir.a == str(heavy_run / "domain.pddl")
    names = {v.name for v in by_dir.variants}
    assert names and names <= set(run.summary["learned_actions"])
    by_files = cpsdsl.diff(heavy_run / "domain.pddl", str(heavy_run / "domain.learned.pddl"))
    for other in (by_files, cpsdsl.diff(run.domain, run.learned_domain)):
        assert other.variants == by_dir.variants and other.categories == by_dir.categories
    bare = cpsdsl.diff(run.domain.ir, run.learned_domain.ir)  # IR alone: no run directory says what lessons mean
    assert bare.variants == by_dir.variants
    assert {k: [e.text for e in v] for k, v in bare.categories.items()} == \
        {k: [e.text for e in v] for k, v in by_dir.categories.items()}
    assert any(e.details for e in by_dir.categories["lessons"]) and not any(e.details for e in bare.categories["lessons"])
    assert cpsdsl.diff(heavy_run / "domain.learned.pddl", heavy_run).equal  # a directory stands for its learned domain


def test_diff_refuses_what_it_cannot_compare(heavy_run, tmp_path):
    run = cpsdsl.read_run(heavy_run)
    with pytest.raises(cpsdsl.InputError, match="no such file"):
        cpsdsl.diff(tmp_path / "a.pddl", heavy_run / "domain.pddl")
    with pytest.raises(cpsdsl.InputError, match="compare two domains or two problems"):
        cpsdsl.diff(heavy_run / "domain.pddl", heavy_run / "problem.pddl")
    with pytest.raises(cpsdsl.InputError, match="compare two domains or two problems"):
        from cpsdsl.pddl.read import read_file

        cpsdsl.diff(run.domain, read_file(heavy_run / "problem.pddl"))
    with pytest.raises(cpsdsl.InputError, match="two paths .* or two parsed"):
        cpsdsl.diff(run.domain.ir, heavy_run / "domain.pddl")
    (tmp_path / "bad.pddl").write_text("(define (domain d)\n  (:predicates (p ?x)\n")
    with pytest.raises(cpsdsl.InputError, match=r"bad.pddl:\d+:\d+: error"):
        cpsdsl.diff(tmp_path / "bad.pddl", heavy_run / "domain.pddl")


def test_dir_shows_the_public_api_and_not_what_the_package_imported_for_itself():
    shown = {n for n in dir(cpsdsl) if not n.startswith("__")}
    assert shown == set(cpsdsl.__all__)
    assert "__version__" in dir(cpsdsl) and not {"Any", "Path", "TYPE_CHECKING", "Iterable"} & set(dir(cpsdsl))


def test_reading_a_run_directory_or_filming_loads_no_yaml_until_a_yaml_file_is_read():
    code = ("import sys, cpsdsl.rundir, cpsdsl.sim.record, cpsdsl.world, cpsdsl.cps.options; "
            "assert 'yaml' not in sys.modules, 'yaml'; "
            "from cpsdsl.io import load_yaml; load_yaml('scenarios/kitchen.rules.yaml'); "
            "assert 'yaml' in sys.modules")
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
