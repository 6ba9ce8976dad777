"""JSON Schemas of every file a run or a bench writes, for tools outside cpsdsl.

They are made from the descriptions the readers check with (`rundir.FIELDS` and
`rundir.OPTIONAL` for a run directory, `bench.rows`' row rules for trials.jsonl),
so a schema and the exit-2 error a tampered file gets cannot disagree; the
generated files ship in `cpsdsl/schemas/` (`python -m cpsdsl.schema` writes them
again, and a test holds the shipped ones to this module).  JSON Schema draft
2020-12; fields a reader does not know are allowed, as the format's rule says.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from .bench import rows
from .rundir.layout import CONTROLLERS, MEDIA_INDEX, SUMMARY, TRACE
from .rundir.read import FIELDS, OPTIONAL

FOLDER = Path(__file__).with_name("schemas")
DRAFT = "https://json-schema.org/draft/2020-12/schema"
_STRINGS = {"type": "array", "items": {"type": "string"}}
_VALUE = {"anyOf": [{"type": "string"}, {"type": "number"}]}
TYPE_SCHEMAS: dict[str, dict[str, Any]] = {  # docs/run-directory.md's type words
    "int": {"type": "integer"},
    "float": {"type": "number"},
    "bool": {"type": "boolean"},
    "string": {"type": "string"},
    "list": {"type": "array"},
    "mapping": {"type": "object"},
    "list of strings": _STRINGS,
    "list of mappings": {"type": "array", "items": {"type": "object"}},
    "[int, int]": {"type": "array", "items": {"type": "integer"}, "minItems": 2, "maxItems": 2},
    "mapping of {file, path}": {"type": "object", "additionalProperties": {
        "type": "object", "required": ["file", "path"],
        "properties": {"file": {"type": "string"}, "path": {"type": "string"}}}},
    "int or null": {"type": ["integer", "null"]},
    "string or null": {"type": ["string", "null"]},
    "list of strings or null": {"anyOf": [_STRINGS, {"type": "null"}]},
    "string, or a list of strings": {"anyOf": [{"type": "string"}, {**_STRINGS, "minItems": 2}]},
    "number or string, or a list of them": {"anyOf": [_VALUE, {"type": "array", "items": _VALUE, "minItems": 2}]},
}


def _object(kind: str, title: str) -> dict[str, Any]:
    """The schema of one object of `rundir.FIELDS[kind]`: its fields' types, the required ones."""
    fields, optional = FIELDS[kind], OPTIONAL.get(kind, set())
    top = {name: t for name, t in fields.items() if "." not in name}
    schema: dict[str, Any] = {"title": title, "type": "object",
                              "properties": {name: TYPE_SCHEMAS[t] for name, t in top.items()},
                              "required": sorted(n for n in top if n not in optional)}
    nested = {name.split(".", 1)[1]: t for name, t in fields.items() if "." in name}
    for parent in {name.split(".", 1)[0] for name in fields if "." in name}:
        schema["properties"][parent] = {"type": "object", "required": sorted(nested),
                                        "properties": {n: TYPE_SCHEMAS[t] for n, t in nested.items()}}
    return schema


def _trace() -> dict[str, Any]:
    kinds = [k for k in FIELDS if k not in (SUMMARY, CONTROLLERS, MEDIA_INDEX, f"{MEDIA_INDEX} clip")]
    return {"$schema": DRAFT, "title": f"a record of {TRACE} (one JSON object per line)", "type": "object",
            "required": ["type"],
            "properties": {"type": {"type": "string"}, "episode": {"type": "integer"}, "incubation": {"type": "integer"}},
            "$defs": {k: _object(k, f"a `{k}` record") for k in kinds},
            "allOf": [{"if": {"properties": {"type": {"const": k}}, "required": ["type"]},
                       "then": {"$ref": f"#/$defs/{k}"}} for k in kinds]}


def _bench_row() -> dict[str, Any]:
    """trials.jsonl's rows, from the rules `bench.rows.row_problem` reads them by."""
    json_type = {str: "string", int: "integer"}
    measure: dict[str, Any] = {"type": ["number", "null"], "minimum": 0, "maximum": rows.MOST}
    props: dict[str, Any] = {k: {"type": json_type[t]} for k, t in rows.ROW_TYPES.items()}
    props["status"] = {"enum": list(rows.STATUSES)}
    props["novelty"] = {"type": ["string", "null"]}
    props |= {k: {**measure, "type": ["integer", "null"]} if k in rows.COUNTS else measure for k in rows.MEASURES}
    return {"$schema": DRAFT, "title": "a row of trials.jsonl (one trial)", "type": "object",
            "required": sorted([*rows.ROW_TYPES, "novelty"]), "properties": props,
            "if": {"properties": {"status": {"const": "ok"}}},
            "then": {"required": ["solved", "success_actions", *rows.FINISHED],
                     "properties": {"solved": {"type": "boolean"}, "success_actions": _STRINGS,
                                    **{k: {"type": "number"} for k in rows.FINISHED}}}}


def _bench_settings() -> dict[str, Any]:
    return {"$schema": DRAFT, "title": f"{rows.SETTINGS}: the world and options every trial of a bench shares",
            "type": "object", "required": ["world", "rules", "options"],
            "properties": {"world": {"type": "string"}, "rules": {"type": ["string", "null"]},
                           "options": {"type": "object"},
                           "inputs": {"type": "object", "required": ["scenarios", "rules"],
                                      "properties": {"scenarios": {"type": "object",
                                                                   "additionalProperties": {"type": "string"}},
                                                     "rules": {"type": ["string", "null"]}}}}}


def schemas() -> dict[str, dict[str, Any]]:
    """File name in cpsdsl/schemas/ -> its schema."""
    media = {"$schema": DRAFT, **_object(MEDIA_INDEX, f"{MEDIA_INDEX}: the recorded clips")}
    media["properties"]["clips"] = {"type": "array", "items": _object(f"{MEDIA_INDEX} clip", "one clip")}
    controllers = _object(CONTROLLERS, "an action's entry")
    return {
        "summary.schema.json": {"$schema": DRAFT, **_object(SUMMARY, f"{SUMMARY}: a run's outcome and measures")},
        "trace-record.schema.json": _trace(),
        "controllers.schema.json": {"$schema": DRAFT, "title": f"{CONTROLLERS}: M, every action's controller",
                                    "type": "object", "required": ["controllers"],
                                    "properties": {"controllers": {"type": "object",
                                                                   "additionalProperties": controllers}}},
        "media-index.schema.json": media,
        "bench-row.schema.json": _bench_row(),
        "bench.schema.json": _bench_settings(),
    }


def text(schema: dict[str, Any]) -> str:
    return json.dumps(schema, indent=2, sort_keys=True) + "\n"


def load(name: str) -> dict[str, Any]:
    """A shipped schema, by its file name (`summary.schema.json`, ...)."""
    return json.loads((FOLDER / name).read_text(encoding="utf-8"))


if __name__ == "__main__":  # write the shipped files again after a format change
    from .io import write_atomic

    FOLDER.mkdir(exist_ok=True)
    for name, schema in schemas().items():
        write_atomic(FOLDER / name, text(schema))
        print(f"wrote {FOLDER / name}")
