"""A tampered run directory is refused by `cpsdsl report` and `cpsdsl replay` with exit 2 naming
the file, the line (trace.jsonl) and the field, never exit 3; and a page is never written over
one of the run's files (issue 24).

One real symbolic run is made, then copied and tampered with in every way listed here: each
required field of summary.json, of every trace record type, of a controllers.yaml entry and of
media/index.json dropped, each field given values of the wrong types, NaN and Infinity, lines
truncated or not JSON, empty files, an unknown record type.  The many cases call
`cpsdsl.cli.main` in-process; one real subprocess per command checks the same from outside.
A replay never reaches physics here: each case is refused before a world is built.
"""

from __future__ import annotations

import contextlib
import io
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

import cpsdsl
from cpsdsl.cli import main
from cpsdsl.rundir import FIELDS, OPTIONAL, TYPES
from conftest import ROOT

pytestmark = pytest.mark.physics

RULES = ROOT / "scenarios" / "kitchen.rules.yaml"
WRONG = (None, "x", 1.5, 7, [], ["a", 1], {}, {"a": 1}, True)  # each case uses those its field's type refuses


@pytest.fixture(scope="module")
def pristine(tmp_path_factory) -> Path:
    """A finished symbolic run of the heavy cover (every record type but unplannable, refine,
    look_ahead, revised and conditioned), a media index of two clips and an asset entry added."""
    out = tmp_path_factory.mktemp("hardening") / "run"
    model = cpsdsl.load(ROOT / "scenarios" / "heavy_cover.cps")
    assert cpsdsl.run(model, "heavier", out=out, backend="symbolic", rules=RULES)["solved"]
    (out / "media").mkdir()
    clip = {"kind": "episode", "episode": 1, "action": None, "verdict": None, "file": "media/episode-001.mp4",
            "poster": "media/episode-001.png", "frames": 3, "sim_s": 0.25}
    (out / "media" / "index.json").write_text(json.dumps({"format": 1, "fps": 10, "size": [32, 24], "clips": [
        clip, {**clip, "kind": "variant", "action": "push", "verdict": "rejected", "file": "media/variant-0001.mp4",
               "poster": "media/variant-0001.png"}]}))
    return out


class Copies:
    """One folder a case at a time: the pristine run copied in, tampered, then the command run
    in-process.  Removed at the end, so the suite's check of every learned domain skips it."""

    def __init__(self, pristine: Path, where: Path):
        self.pristine, self.dir = pristine, where / "copy"

    def fresh(self) -> Path:
        shutil.rmtree(self.dir, ignore_errors=True)
        shutil.copytree(self.pristine, self.dir)
        return self.dir

    def each(self, file: str, texts):
        """The copy with `file` replaced by each of `texts` in turn (the fuzz loops: a copy once, not per case)."""
        run = self.fresh()
        for text in texts:
            (run / file).write_text(text)
            yield run

    def read(self, run: Path) -> tuple[int, str]:
        """What `report` does first, without the parser's and the page's cost per case: read the run.
        An InputError is exit 2 (the tests below show `main` maps it so); anything else fails the test."""
        try:
            cpsdsl.read_run(run)
        except cpsdsl.InputError as e:
            return 2, str(e)
        return 0, ""

    def run(self, *argv: str) -> tuple[int, str]:
        err = io.StringIO()
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            code = main(list(argv))
        return code, err.getvalue()


@pytest.fixture
def copies(pristine, tmp_path):
    c = Copies(pristine, tmp_path)
    yield c
    shutil.rmtree(c.dir, ignore_errors=True)


def records(run: Path) -> list[dict]:
    return [json.loads(line) for line in (run / "trace.jsonl").read_text().splitlines()]


def write_records(run: Path, recs: list[dict]) -> None:
    (run / "trace.jsonl").write_text("".join(json.dumps(r, sort_keys=True) + "\n" for r in recs))


def field_cases(doc: dict, kind: str):
    """(label, the document changed, the field) for every field of `kind` in `doc`: dropped
    (when required) and given each wrong value its type refuses."""
    for name, type_ in FIELDS[kind].items():
        owner, _, key = name.rpartition(".")
        holder = doc.get(owner) if owner else doc
        if not isinstance(holder, dict) or key not in holder:
            continue
        if name not in OPTIONAL.get(kind, ()):
            yield f"drop {name}", _changed(doc, owner, key, None, drop=True), name
        for value in (*WRONG, float("nan"), float("inf")):
            if not TYPES[type_](value):
                yield f"{name}={value!r}", _changed(doc, owner, key, value), name


def _changed(doc: dict, owner: str, key: str, value, drop: bool = False) -> dict:
    doc = json.loads(json.dumps(doc))
    holder = doc[owner] if owner else doc
    if drop:
        del holder[key]
    else:
        holder[key] = value
    return doc


def assert_refused(code: int, err: str, named: str, field: str | None = None, label: str = ""):
    assert code == 2, f"{label}: exit {code}\n{err}"
    assert named in err, f"{label}: {named!r} not named\n{err}"
    assert field is None or f"`{field}`" in err, f"{label}: field `{field}` not named\n{err}"
    assert "Traceback" not in err and "internal error" not in err, f"{label}\n{err}"


# ---- report -----------------------------------------------------------------------------------------

def test_every_summary_and_controllers_field_tampered_is_refused_by_name(copies, pristine):
    summary = json.loads((pristine / "summary.json").read_text())
    cases = list(field_cases(summary, "summary.json"))
    for (label, _, field), run in zip(cases, copies.each("summary.json", (json.dumps(c[1]) for c in cases))):
        code, err = copies.read(run)
        assert_refused(code, err, f"{run / 'summary.json'}: ", None if label.endswith(("=nan", "=inf")) else field,
                       label)
    controllers = yaml.safe_load((pristine / "controllers.yaml").read_text())["controllers"]
    learned = next(a for a, e in controllers.items() if "provenance" in e)
    controllers = {a: controllers[a] for a in ("push", learned)}  # a short file: YAML is read slowly
    entries = [(a, *case) for a in controllers for case in field_cases(controllers[a], "controllers.yaml")]
    texts = (yaml.safe_dump({"controllers": {**controllers, a: entry}}) for a, _, entry, _ in entries)
    for (action, label, _, field), run in zip(entries, copies.each("controllers.yaml", texts)):
        code, err = copies.read(run)
        assert_refused(code, err, f"{run / 'controllers.yaml'}: `{action}`: ", field, f"{action} {label}")
    assert len(cases) + len(entries) > 250


def test_every_trace_record_tampered_is_refused_at_its_line(copies, pristine):
    recs = records(pristine)
    first = {r["type"]: i for i, r in reversed(list(enumerate(recs)))}  # each type's first record
    cases = [(i, *case) for i in sorted(first.values()) for case in field_cases(recs[i], recs[i]["type"])]
    texts = ("".join(json.dumps(r) + "\n" for r in [*recs[:i], changed, *recs[i + 1:]]) for i, _, changed, _ in cases)
    for (i, label, _, field), run in zip(cases, copies.each("trace.jsonl", texts)):
        code, err = copies.read(run)
        named = None if label.endswith(("=nan", "=inf")) else field  # NaN and Infinity: the line is no JSON
        assert_refused(code, err, f"{run / 'trace.jsonl'}:{i + 1}: ", named, f"{recs[i]['type']} {label}")
    assert set(first) >= {"episode", "action", "incubation", "aep_list", "aep", "variant", "learned", "resolved", "end"}
    assert len(cases) > 400


@pytest.mark.parametrize("file, text, located", [
    ("trace.jsonl", lambda t: t[:-20], ":{last}: not a JSON record"),  # the last line cut short
    ("trace.jsonl", lambda t: t.replace("\n", "\n{not json\n", 1), ":2: not a JSON record"),
    ("trace.jsonl", lambda t: t + "[1, 2]\n", ":{next}: not a trace record"),
    ("trace.jsonl", lambda t: t + '{"type": 7}\n', ":{next}: not a trace record"),
    ("trace.jsonl", lambda t: t + '{"type": "later", "episode": "one"}\n', ":{next}: `later` record: `episode` is"),
    ("trace.jsonl", lambda t: t + '{"type": "end", "solved": NaN}\n', ":{next}: not a JSON record (NaN"),
    ("trace.jsonl", lambda t: t + "[" * 100000 + "\n", ":{next}: not a JSON record"),
    ("trace.jsonl", lambda t: "\xff", "cannot read"),
    ("trace.jsonl", lambda t: "", "no `end` record"),
    ("trace.jsonl", lambda t: t.rsplit("\n", 2)[0] + "\n", "no `end` record"),
    ("summary.json", lambda t: "", "not a run summary"),
    ("summary.json", lambda t: "[]", "not a run summary"),
    ("summary.json", lambda t: re.sub(r'"noe": \d+', '"noe": Infinity', t), "not a run summary (Infinity"),
    ("summary.json", lambda t: re.sub(r'"format": \d+', '"format": 99', t), "format 99"),
    ("summary.json", lambda t: t.replace('"assets": {}', '"assets": {"cup": {"file": "x.obj"}}'), "`assets` is"),
    ("controllers.yaml", lambda t: "", "expected a mapping `controllers:`"),
    ("controllers.yaml", lambda t: "controllers: [push]\n", "expected a mapping `controllers:`"),
    ("controllers.yaml", lambda t: t + "  broken: 7\n", "`broken`: not a mapping"),
    ("controllers.yaml", lambda t: t + "  [\n", "not a controllers file"),
    ("domain.learned.pddl", lambda t: t[: len(t) // 2], "domain.learned.pddl:"),
    ("domain.pddl", lambda t: (ROOT / "tests/golden/heavy_cover/problem.pddl").read_text(),
     ": a problem, where the run directory holds a domain"),
])
def test_a_damaged_file_is_refused_by_name(copies, file, text, located):
    run = copies.fresh()
    path = run / file
    lines = len((run / "trace.jsonl").read_text().splitlines())
    path.write_text(text(path.read_text()), encoding="latin-1" if "cannot read" in located else "utf-8")
    code, err = copies.run("report", str(run))
    located = located.format(last=lines, next=lines + 1)
    assert_refused(code, err, f"{path}{located}" if located.startswith(":") else str(path), label=file)
    assert located in err, err


def test_what_the_format_lets_a_newer_cpsdsl_add_is_read(copies):
    """A new record type, a new field, an optional field absent: a page, exit 0 (the format rule)."""
    run = copies.fresh()
    recs = records(run)
    recs[1]["later_field"] = [1, 2]
    del recs[4]["context_step"]
    write_records(run, [*recs, {"type": "later", "what": {"x": 1}}])
    summary = json.loads((run / "summary.json").read_text())
    del summary["backend"], summary["format"]
    (run / "summary.json").write_text(json.dumps(summary))
    assert copies.run("report", str(run))[0] == 0
    assert (run / "report.html").is_file()


def test_a_damaged_media_index_is_said_on_the_page_and_refused_by_replay(copies):
    run = copies.fresh()
    index = json.loads((run / "media" / "index.json").read_text())
    index["clips"][1]["frames"] = "many"
    (run / "media" / "index.json").write_text(json.dumps(index))
    assert copies.run("report", str(run))[0] == 0
    html = (run / "report.html").read_text()
    assert "clip 2: `frames` is" in html and "not an int; no videos shown" in html
    pybullet_run(run)
    code, err = copies.run("replay", str(run), "--episode", "1", "--fps", "1", "--size", "32x24")
    assert_refused(code, err, f"{run / 'media' / 'index.json'}: clip 2: ", "frames")


# ---- replay -------------------------------------------------------------------------------------------

def pybullet_run(run: Path) -> None:
    """The symbolic run, said to be a pybullet one: replay then reads everything, and refuses
    each case below before it builds a world."""
    summary = json.loads((run / "summary.json").read_text())
    (run / "summary.json").write_text(json.dumps({**summary, "backend": "pybullet"}))


def _set(rec: dict, path: tuple, value) -> dict:
    rec = json.loads(json.dumps(rec))
    *owners, key = path
    holder = rec
    for o in owners:
        holder = holder[o]
    holder[key] = value
    return rec


@pytest.mark.parametrize("kind, path, value, said", [
    ("action", ("params", "rate"), float("nan"), "not a JSON record (NaN"),
    ("action", ("params", "rate"), "fast", "`push`'s rate = 'fast' is not a value of `push.rate`"),
    ("action", ("params", "rate"), [1, 2], "`push`'s rate = [1, 2] is not a value"),
    ("action", ("params", "rate"), 1e9, "`push`'s rate = 1000000000.0 is not a value"),
    ("action", ("params", "force"), 1.0, "`push` sets ['force', 'movement_magnitude', 'orientation', 'rate']"),
    ("action", ("params",), {}, "`push` sets [], but `push` has"),
    ("action", ("params",), [], "`action` record: `params` is [], not a mapping"),
    ("variant", ("value",), "fast", "`push`'s movement_magnitude = 'fast' is not a value"),
    ("variant", ("value",), float("-inf"), "not a JSON record (-Infinity"),
    ("variant", ("param",), "force", "`push` sets ['force', 'movement_magnitude', 'orientation', 'rate']"),
    ("variant", ("param",), ["rate", "force"], "`param` [\"rate\", \"force\"] and `value` 0.01 are not one value"),
    ("variant", ("value",), [1.0, 2.0], "`param` \"movement_magnitude\" and `value` [1.0, 2.0] are not one value"),
    ("variant", ("param",), ["rate"], "`param` is [\"rate\"], not a string, or a list of strings"),
])
def test_replay_refuses_settings_no_controller_has(copies, kind, path, value, said):
    run = copies.fresh()
    pybullet_run(run)
    recs = records(run)
    i = next(n for n, r in enumerate(recs) if r["type"] == kind)
    recs[i] = _set(recs[i], path, value)
    (run / "trace.jsonl").write_text("".join(json.dumps(r, sort_keys=True, allow_nan=True) + "\n" for r in recs))
    which = ("--episode", "1") if kind == "action" else ("--variant", "1")
    code, err = copies.run("replay", str(run), *which, "--fps", "1", "--size", "32x24")
    assert_refused(code, err, f"{run / 'trace.jsonl'}:{i + 1}: ", label=f"{kind} {path}={value!r}")
    assert said in err, err


def test_replay_refuses_what_it_cannot_rebuild_an_action_or_an_asset_folder_from(copies):
    run = copies.fresh()
    pybullet_run(run)
    recs = records(run)
    learned = next(n for n, r in enumerate(recs) if r["type"] == "learned")
    for change, said in ((lambda r: {**r, "params": ["o"]}, "a parameter is not `name: type`"),
                         (lambda r: {**r, "action": "nowhere"}, "controllers.yaml has no entry for it")):
        write_records(run, [*recs[:learned], change(recs[learned]), *recs[learned + 1:]])
        code, err = copies.run("replay", str(run), "--episode", "1", "--fps", "1", "--size", "32x24")
        assert_refused(code, err, f"{run / 'trace.jsonl'}:{learned + 1}: `learned` record of ")
        assert said in err, err
    write_records(run, recs)
    summary = json.loads((run / "summary.json").read_text())
    (run / "summary.json").write_text(json.dumps({**summary, "assets": {"cup": {"file": "a/b/c/d/e.obj",
                                                                               "path": "/e.obj"}}}))
    code, err = copies.run("replay", str(run), "--episode", "1", "--fps", "1", "--size", "32x24")
    assert_refused(code, err, f"{run / 'summary.json'}: `assets`: `cup`")


@pytest.mark.parametrize("change, said", [
    (lambda recs: [r for r in recs if r["type"] != "aep"],
     "no `aep` record of 'push(cover, loc_a)[movement_magnitude]'"),
    (lambda recs: [{**r, "aep": "push[rate"} if r["type"] in ("aep", "variant") else r for r in recs],
     "`aep` 'push[rate' is not an AEP"),
])
def test_replay_refuses_a_variant_its_trace_does_not_place(copies, change, said):
    run = copies.fresh()
    pybullet_run(run)
    recs = change(records(run))
    write_records(run, recs)
    line = next(n for n, r in enumerate(recs, 1) if r["type"] == "variant")
    code, err = copies.run("replay", str(run), "--variant", "1", "--fps", "1", "--size", "32x24")
    assert_refused(code, err, f"{run / 'trace.jsonl'}:{line}: `variant` record: ")
    assert said in err, err


def test_report_and_replay_exit_2_on_a_sample_of_those_cases(copies, pristine):
    """The commands on what `read_run` refused above: a sample (every record type, the summary,
    a controllers entry), each through `cpsdsl.cli.main`, in a run that says it is a pybullet one."""
    summary = {**json.loads((pristine / "summary.json").read_text()), "backend": "pybullet"}
    recs = records(pristine)
    first = {r["type"]: i for i, r in reversed(list(enumerate(recs)))}
    controllers = yaml.safe_load((pristine / "controllers.yaml").read_text())
    samples = [("summary.json", json.dumps(doc), "summary.json: ", None if label.endswith(("=nan", "=inf")) else field)
               for n, (label, doc, field) in enumerate(field_cases(summary, "summary.json")) if n % 9 == 0]
    for kind, i in first.items():
        for n, (_, changed, field) in enumerate(field_cases(recs[i], kind)):
            if n in (0, 5):  # a field dropped, and one of the wrong type
                text = "".join(json.dumps(r) + "\n" for r in [*recs[:i], changed, *recs[i + 1:]])
                samples.append(("trace.jsonl", text, f"trace.jsonl:{i + 1}: `{kind}` record: ", field))
    for _, entry, field in list(field_cases(controllers["controllers"]["push"], "controllers.yaml"))[::4]:
        text = yaml.safe_dump({"controllers": {**controllers["controllers"], "push": entry}})
        samples.append(("controllers.yaml", text, "controllers.yaml: `push`: ", field))
    run = copies.fresh()
    for file, text, where, field in samples:
        (run / "summary.json").write_text(json.dumps(summary))
        (run / file).write_text(text)
        for argv in (["report", str(run)], ["replay", str(run), "--episode", "1", "--fps", "1", "--size", "32x24"]):
            code, err = copies.run(*argv)
            assert_refused(code, err, f"{run}/{where}", field, f"{argv[0]} {where}")
        shutil.copy(pristine / file, run / file)
    assert len(samples) > 30


# ---- the page's file ------------------------------------------------------------------------------------

@pytest.mark.parametrize("target", ["trace.jsonl", "summary.json", "domain.learned.pddl", "controllers.yaml",
                                    "scenario.cps", "plans/episode-001.plan", "media/index.json", "media"])
def test_report_never_writes_over_a_file_of_the_run(copies, target):
    run = copies.fresh()
    before = {p: p.read_bytes() for p in run.rglob("*") if p.is_file()}
    code, err = copies.run("report", str(run), "--out", str(run / target))
    assert code == 2 and str(run / target) in err and "Traceback" not in err, err
    assert {p: p.read_bytes() for p in run.rglob("*") if p.is_file()} == before


def test_report_writes_a_new_file_or_over_a_page_and_not_through_a_link(copies, tmp_path):
    run = copies.fresh()
    assert copies.run("report", str(run), "--out", str(tmp_path / "page"))[0] == 0
    assert copies.run("report", str(run), "--out", str(tmp_path / "page.html"))[0] == 0
    assert copies.run("report", str(run), "--out", str(tmp_path / "page.html"))[0] == 0  # a page, again
    notes = tmp_path / "notes.txt"
    notes.write_text("mine")
    link = tmp_path / "link.html"
    link.symlink_to(run / "trace.jsonl")
    for out in (notes, tmp_path / "page", link):
        code, err = copies.run("report", str(run), "--out", str(out))
        assert code == 2 and "not an HTML page" in err, err
    assert notes.read_text() == "mine" and link.is_symlink()


def test_a_bench_report_never_writes_over_its_rows(tmp_path):
    bench = tmp_path / "bench"
    bench.mkdir()
    (bench / "trials.jsonl").write_text("{}\n")
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        assert main(["report", str(bench), "--out", str(bench / "trials.jsonl")]) == 2
    assert (bench / "trials.jsonl").read_text() == "{}\n" and not (bench / "summary.json").exists()
    assert "not an HTML page" in err.getvalue()


# ---- from outside, and the schema against its page ---------------------------------------------------------

def test_report_and_replay_refuse_from_a_real_process(copies):
    run = copies.fresh()
    pybullet_run(run)
    recs = records(run)
    recs[1]["params"]["rate"] = "fast"
    write_records(run, recs)
    proc = subprocess.run([sys.executable, "-m", "cpsdsl", "replay", str(run), "--episode", "1", "--fps", "1",
                           "--size", "32x24"], capture_output=True, text=True, cwd=ROOT, timeout=120)
    said = f"{run / 'trace.jsonl'}:2: `push`'s rate = 'fast' is not a value of `push.rate`"
    assert proc.returncode == 2 and said in proc.stderr and "Traceback" not in proc.stderr, proc.stderr
    recs[2]["episode"] = "one"
    write_records(run, recs)
    proc = subprocess.run([sys.executable, "-m", "cpsdsl", "report", str(run)], capture_output=True, text=True,
                          cwd=ROOT, timeout=120)
    said = f"{run / 'trace.jsonl'}:3: `incubation` record: `episode` is \"one\", not an int"
    assert proc.returncode == 2 and said in proc.stderr and "Traceback" not in proc.stderr, proc.stderr


def test_the_validator_checks_exactly_the_fields_and_types_the_spec_lists():
    """FIELDS is docs/run-directory.md's tables, type words and all: one cannot drift from the other."""
    spec = Path(ROOT / "docs" / "run-directory.md").read_text(encoding="utf-8")
    rows = {}
    section = None
    for line in spec.splitlines():
        if line.startswith("## "):
            top = section = line[3:].strip()
        elif line.startswith("### "):
            section = f"{top}/{line[4:].strip().strip('`')}"
        elif line.startswith("| `") and section and section != "Files" and not section.endswith("media/"):
            cells = [c.strip() for c in line.split("|")]
            rows.setdefault(section.removeprefix("trace.jsonl/").removeprefix("Recordings: media//"), {})[
                cells[1].strip("`")] = cells[2]
    ours = {k: dict(v) for k, v in FIELDS.items()}
    ours["index.json"] = {**ours.pop("media/index.json"), **ours.pop("media/index.json clip")}
    ours["controllers.yaml"]["controllers"] = "mapping"
    assert rows == ours
    assert all(t in TYPES for fields in FIELDS.values() for t in fields.values())
