"""The JSON Schemas of the run directory and the bench (issue 27): generated from the readers'
own descriptions, shipped as they are generated, valid JSON Schema, and in agreement with the
readers: a real run and bench validate, and what the schema refuses `read_run` refuses too."""

from __future__ import annotations

import json

import jsonschema
import pytest
import yaml

from cpsdsl import schema
from cpsdsl.cli import main
from cpsdsl.diagnostics import InputError
from cpsdsl.rundir import read_run
from conftest import ROOT

pytestmark = pytest.mark.unit

RULES = ROOT / "scenarios" / "kitchen.rules.yaml"


def validator(name: str):
    return jsonschema.Draft202012Validator(schema.load(name))


def test_the_shipped_schemas_are_the_generated_ones_and_valid():
    for name, generated in schema.schemas().items():
        assert (schema.FOLDER / name).read_text() == schema.text(generated), f"run `python -m cpsdsl.schema`: {name}"
        jsonschema.Draft202012Validator.check_schema(generated)
    assert sorted(p.name for p in schema.FOLDER.glob("*.json")) == sorted(schema.schemas())


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("schemas") / "run"
    assert main(["run", str(ROOT / "scenarios" / "burner.cps"), "--backend", "symbolic", "--rules", str(RULES),
                 "--strategy", "informed", "--out", str(out)]) == 0
    return out


def test_a_real_run_validates(run_dir):
    assert not list(validator("summary.schema.json").iter_errors(json.loads((run_dir / "summary.json").read_text())))
    record = validator("trace-record.schema.json")
    lines = (run_dir / "trace.jsonl").read_text().splitlines()
    kinds = set()
    for line in lines:
        r = json.loads(line)
        kinds.add(r["type"])
        assert not list(record.iter_errors(r)), r
    assert {"episode", "action", "variant", "learned", "end"} <= kinds
    controllers = yaml.safe_load((run_dir / "controllers.yaml").read_text())
    assert not list(validator("controllers.schema.json").iter_errors(controllers))


@pytest.mark.parametrize("field", ["solved", "noe", "tac_sim_s", "failures"])
def test_what_the_summary_schema_refuses_read_run_refuses(run_dir, tmp_path, field):
    import shutil

    copy = tmp_path / "run"
    shutil.copytree(run_dir, copy)
    summary = json.loads((copy / "summary.json").read_text())
    summary[field] = "tampered"
    (copy / "summary.json").write_text(json.dumps(summary))
    assert list(validator("summary.schema.json").iter_errors(summary))
    with pytest.raises(InputError, match=f"`{field}`"):
        read_run(copy)


def test_a_trace_record_the_schema_refuses_read_run_refuses(run_dir, tmp_path):
    import shutil

    copy = tmp_path / "run"
    shutil.copytree(run_dir, copy)
    lines = (copy / "trace.jsonl").read_text().splitlines()
    i = next(i for i, line in enumerate(lines) if json.loads(line)["type"] == "variant")
    bad = json.loads(lines[i])
    bad["margins"] = "close"
    lines[i] = json.dumps(bad)
    (copy / "trace.jsonl").write_text("\n".join(lines) + "\n")
    assert list(validator("trace-record.schema.json").iter_errors(bad))
    with pytest.raises(InputError, match=f"trace.jsonl:{i + 1}"):
        read_run(copy)


@pytest.mark.integration  # the bench runs its trials in a worker process
def test_a_real_bench_validates(tmp_path):
    out = tmp_path / "bench"
    assert main(["bench", str(ROOT / "scenarios" / "heavy_cover.cps"), "--trials", "2", "--workers", "1",
                 "--world-backend", "symbolic", "--rules", str(RULES), "--out", str(out)]) == 0
    row = validator("bench-row.schema.json")
    for line in (out / "trials.jsonl").read_text().splitlines():
        assert not list(row.iter_errors(json.loads(line)))
    assert not list(validator("bench.schema.json").iter_errors(json.loads((out / "bench.json").read_text())))
    assert list(row.iter_errors({**json.loads(line), "status": "lost"}))
    assert list(row.iter_errors({**json.loads(line), "noe": -1}))
