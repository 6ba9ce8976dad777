"""docs/run-directory.md is the run directory's specification, and the code is held to it.

Its tables are read here and compared both with what real runs write (symbolic
backend: the heavy cover, the two novelties and the burner, one from --knowledge)
and with what the code can write (every traced kind of `cpsdsl.events` and every
summary key, read from the source), so a new file, field or event type without
its line in the spec fails, and so does a line for something no code writes.
"""

import ast
import json
import re
from pathlib import Path

import pytest
import yaml

import cpsdsl
from cpsdsl.events import TRACED, record_fields
from cpsdsl.rundir.layout import FORMAT
from cpsdsl.rundir.layout import RUN_FILES
from cpsdsl.provenance import Provenance
from conftest import ROOT

pytestmark = pytest.mark.physics

SPEC = ROOT / "docs" / "run-directory.md"
RULES = ROOT / "scenarios" / "kitchen.rules.yaml"
WALL = {"planning_wall_s", "reset_wall_s", "incubation_wall_s", "wall_s"}


def spec_tables(text: str) -> dict[str, set[str]]:
    """The names in the first column of each table, by section: `## X` gives "X",
    `### \\`t\\`` under it "X/t" (the trace's event types)."""
    tables: dict[str, set[str]] = {}
    section = None
    for line in text.splitlines():
        if line.startswith("## "):
            top = section = line[3:].strip()
        elif line.startswith("### "):
            section = f"{top}/{line[4:].strip().strip('`')}"
        elif line.startswith("| `"):
            tables.setdefault(section, set()).add(line.split("|")[1].strip().strip("`"))
    return tables


SPEC_TABLES = spec_tables(SPEC.read_text(encoding="utf-8"))
EVENTS = {name.split("/", 1)[1]: fields for name, fields in SPEC_TABLES.items() if name.startswith("trace.jsonl/")}


def written_events() -> dict[str, set[str]]:
    """Event type -> fields of every traced kind of cpsdsl.events: the only way a record is
    written (`Trace.add` takes an event; tests/test_api.py checks that every kind is emitted)."""
    return {name: {f.name for f in record_fields(kind)} for name, kind in TRACED.items()}


def written_summary_keys() -> set[str]:
    """The keys of `Agent.summary()` and those `cps/run.py` adds (`summary["key"] = ...`)."""
    agent = ast.parse((ROOT / "cpsdsl/cps/agent.py").read_text(encoding="utf-8"))
    method = next(n for n in ast.walk(agent) if isinstance(n, ast.FunctionDef) and n.name == "summary")
    returned = next(n.value for n in ast.walk(method) if isinstance(n, ast.Return))
    assert isinstance(returned, ast.Dict), "Agent.summary() no longer returns a dict literal: update this reader"
    keys = {k.value for k in returned.keys}
    run = ast.parse((ROOT / "cpsdsl/cps/run.py").read_text(encoding="utf-8"))
    keys |= {n.slice.value for n in ast.walk(run) if isinstance(n, ast.Subscript) and isinstance(n.ctx, ast.Store)
             and isinstance(n.value, ast.Name) and n.value.id == "summary"}
    return keys


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> dict[str, Path]:
    """Real runs on the symbolic backend, between them every event type but `unplannable`
    and every optional field: resumed incubations, look_ahead (informed), refine (the narrow window),
    revised preconditions and bound variants (the burner's button), a conditioned variant
    (tall_block), a learned motion (sideways_crate), knowledge."""
    base = tmp_path_factory.mktemp("spec-runs")
    out = {}
    for scenario, strategy in (("heavy_cover", "paper"), ("two_novelties", "informed"), ("burner", "informed")):
        model = cpsdsl.load(ROOT / "scenarios" / f"{scenario}.cps")
        out[scenario] = base / scenario
        summary = cpsdsl.run(model, model.default_novelty(), options=cpsdsl.Options(strategy=strategy),
                             out=out[scenario], backend="symbolic", rules=RULES)
        assert summary["solved"], scenario
    model = cpsdsl.load(ROOT / "scenarios/tall_block.cps")  # a conditioned variant
    out["tall_block"] = base / "tall_block"
    assert cpsdsl.run(model, "sand", options=cpsdsl.Options(strategy="informed"), out=out["tall_block"],
                      backend="symbolic", rules=ROOT / "scenarios/tall_block.rules.yaml")["solved"]
    model = cpsdsl.load(ROOT / "scenarios/narrow_window.cps")  # a window between grid values: refine
    out["narrow_window"] = base / "narrow_window"
    assert cpsdsl.run(model, model.default_novelty(), options=cpsdsl.Options(strategy="informed"),
                      out=out["narrow_window"], backend="symbolic",
                      rules=ROOT / "scenarios/narrow_window.rules.yaml")["solved"]
    model = cpsdsl.load(ROOT / "scenarios/sideways_crate.cps")  # a motion search: search_end, mode=motion
    out["sideways_crate"] = base / "sideways_crate"
    assert cpsdsl.run(model, "aside", options=cpsdsl.Options(strategy="informed"), out=out["sideways_crate"],
                      backend="symbolic", rules=ROOT / "scenarios/crates.rules.yaml")["solved"]
    model = cpsdsl.load(ROOT / "scenarios/heavy_cover.cps")
    out["knowledge"] = base / "knowledge"
    cpsdsl.run(model, "heavier", out=out["knowledge"], knowledge=out["heavy_cover"], backend="symbolic", rules=RULES)
    return out


def written_files(d: Path) -> set[str]:
    """Every file under a run directory, numbers written as the spec writes them (`episode-NNN.plan`)."""
    return {re.sub(r"[0-9]+", lambda m: "N" * len(m.group()), p.relative_to(d).as_posix())
            for p in d.rglob("*") if p.is_file()}


def test_every_file_a_run_writes_is_specified(runs):
    documented = SPEC_TABLES["Files"]
    written = set().union(*(written_files(d) for d in runs.values()))
    assert written | {"output.log", "report.html"} == documented  # a trial's log; the page, on request
    assert all(set(RUN_FILES) <= written_files(d) for d in runs.values())
    assert '"output.log"' in (ROOT / "cpsdsl/bench/trials.py").read_text()  # the one file a bench trial adds


def test_every_summary_field_is_specified_and_written(runs):
    documented = SPEC_TABLES["summary.json"]
    assert documented == written_summary_keys()
    for name, d in runs.items():
        summary = json.loads((d / "summary.json").read_text())
        optional = set() if name == "knowledge" else {"knowledge"}
        assert set(summary) == documented - optional, name
        assert summary["format"] == FORMAT


def test_every_controllers_field_is_specified(runs):
    documented = SPEC_TABLES["controllers.yaml"]
    seen = set()
    for d in runs.values():
        doc = yaml.safe_load((d / "controllers.yaml").read_text())
        seen |= set(doc)
        for entry in doc["controllers"].values():
            seen |= set(entry) | {f"provenance.{k}" for k in entry.get("provenance", {})}
    assert seen == documented
    assert {f"provenance.{k}" for k, _ in Provenance("push", ("rate",), ("1",), "focused", 1, 0).pairs()} <= documented


def test_every_trace_event_and_field_is_specified(runs):
    assert EVENTS == written_events()  # both ways: no undocumented record, no documented one nothing writes
    seen = set()
    for name, d in runs.items():
        for number, line in enumerate((d / "trace.jsonl").read_text().splitlines(), 1):
            record = json.loads(line)
            kind = record.pop("type")
            assert kind in EVENTS and set(record) <= EVENTS[kind], f"{name}/trace.jsonl:{number}: {kind} {sorted(record)}"
            seen.add(kind)
    assert seen == set(EVENTS) - {"unplannable"}, sorted(seen)
    assert next(k for k in EVENTS) == "episode" and list(EVENTS)[-1] == "end"


def test_the_format_is_versioned_in_the_spec():
    text = SPEC.read_text(encoding="utf-8")
    assert f"The current format is {FORMAT}." in text
    assert re.search(r"^## Format version$", text, re.M)


def test_same_file_and_seed_same_trace_and_learned_files(runs, tmp_path):
    """The format field is summary.json's only: the trace and the learned PDDL stay byte-identical."""
    model = cpsdsl.load(ROOT / "scenarios/heavy_cover.cps")
    cpsdsl.run(model, "heavier", out=tmp_path, backend="symbolic", rules=RULES)
    for name in RUN_FILES:
        if name != "summary.json":
            assert (tmp_path / name).read_bytes() == (runs["heavy_cover"] / name).read_bytes(), name
    a, b = (json.loads((d / "summary.json").read_text()) for d in (tmp_path, runs["heavy_cover"]))
    assert {k: v for k, v in a.items() if k not in WALL} == {k: v for k, v in b.items() if k not in WALL}
    assert "format" not in (tmp_path / "trace.jsonl").read_text()


def test_every_run_reads_back(runs):
    for name, d in runs.items():
        run = cpsdsl.read_run(d)
        assert run.format == FORMAT and run.summary == json.loads((d / "summary.json").read_text())
        assert [e.raw for e in run.events] == [json.loads(x) for x in (d / "trace.jsonl").read_text().splitlines()]
        assert run.events[-1].type == "end" and run.events[-1].solved == run.summary["solved"]
        assert set(run.summary["learned_actions"]) <= set(run.controllers), name
