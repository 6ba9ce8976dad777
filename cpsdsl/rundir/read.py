"""Reading a run directory back: summary.json, trace.jsonl, the domains, controllers.yaml,
scenario.cps, and the media index of a recorded run.

`cps.run` and `rundir.write` write a run directory (file names in `rundir.layout`); this is
the one reader of it as a whole, for notebooks and scripts (`cpsdsl.read_run`), and of
controllers.yaml for `--knowledge`.
The format, every file and every field: docs/run-directory.md.  What `--knowledge`,
`diff` and the bench read they read themselves, with their own checks; the
pieces here wrap those same readers (`pddl.read`, and `read_controllers`, which
`--knowledge` uses) so that no second parser of any file exists.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Generic, TypeVar

from ..diagnostics import InputError
from ..events import TRACED, Event, record_fields
from ..io import MAX_RECORDS_BYTES, MAX_SOURCE_BYTES, MAX_YAML_BYTES, load_yaml, read_input
from .layout import (CONTROLLERS, DOMAIN, FORMAT, LEARNED_DOMAIN, LEARNED_MODULE, LESSONS, MEDIA_FORMAT, MEDIA_INDEX,
                     RUN_FILES, SCENARIO, SUMMARY, TRACE)
from ..pddl import ir as pddl_ir  # the IR's classes only (no parser): PDDLFile's hints resolve
from ..provenance import typed

__all__ = ["FIELDS", "FORMAT", "OPTIONAL", "TYPES", "Clip", "Event", "PDDLFile", "RunDir", "learned_meanings",
           "read_controllers", "read_events", "read_media", "read_run"]


# ---- what each file holds ------------------------------------------------------------------------
#
# Every field docs/run-directory.md lists, with its type in that page's words (a test holds the two to
# each other), checked by `_check` on everything read: a required field missing or any field of the
# wrong type is an InputError naming the file, the line and the field, so no reader trips over it
# later.  Optional: written only sometimes, or added after format 1 (older directories lack it).
# Fields and record types this cpsdsl does not know are left alone (additions do not bump the format).

TYPES: dict[str, Callable[[Any], bool]] = {
    "int": lambda v: isinstance(v, int) and not isinstance(v, bool),
    "float": lambda v: isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v),
    "bool": lambda v: isinstance(v, bool),
    "string": lambda v: isinstance(v, str),
    "list": lambda v: isinstance(v, list),
    "mapping": lambda v: isinstance(v, dict),
    "list of strings": lambda v: isinstance(v, list) and all(isinstance(x, str) for x in v),
    "list of mappings": lambda v: isinstance(v, list) and all(isinstance(x, dict) for x in v),
    "[int, int]": lambda v: isinstance(v, list) and len(v) == 2 and all(TYPES["int"](x) for x in v),
    "mapping of {file, path}": lambda v: isinstance(v, dict) and all(
        isinstance(a, dict) and all(isinstance(a.get(k), str) for k in ("file", "path")) for a in v.values()),
}
TYPES.update({
    "int or null": lambda v: v is None or TYPES["int"](v),
    "string or null": lambda v: v is None or isinstance(v, str),
    "list of strings or null": lambda v: v is None or TYPES["list of strings"](v),
    "string, or a list of strings": lambda v: isinstance(v, str) or TYPES["list of strings"](v) and len(v) >= 2,
    "number or string, or a list of them": lambda v: _value(v) or isinstance(v, list) and len(v) >= 2
                                                     and all(map(_value, v)),
})


def _value(v: Any) -> bool:
    return isinstance(v, str) or TYPES["float"](v)


_EVENT = {"episode": "int", "incubation": "int"}  # of every record that has them, known type or not
RECORD_TYPES = {  # a trace field's annotation in cpsdsl.events -> its type in docs/run-directory.md's words
    "int": "int", "float": "float", "bool": "bool", "str": "string", "dict": "mapping", "list": "list",
    "list[str]": "list of strings", "list[dict]": "list of mappings", "int | None": "int or null",
    "str | None": "string or null", "list[str] | None": "list of strings or null",
    "str | list[str]": "string, or a list of strings", "Value | list[Value]": "number or string, or a list of them"}
FIELDS: dict[str, dict[str, str]] = {  # a file (or a trace record type) -> field -> type
    SUMMARY: {
        "format": "int", "scenario": "string", "novelty": "string or null", "seed": "int", "strategy": "string",
        "delta": "int", "grid": "string", "accept": "string", "planner": "string", "solved": "bool",
        "end": "string", "interrupted": "bool", "noe": "int", "episodes": "int", "failures": "list of strings",
        "tac_sim_s": "float", "exec_sim_s": "float", "final_exec_sim_s": "float", "explore_sim_s": "float",
        "sim_s_total": "float", "variant_executions": "int", "variant_executions_to_success": "int or null",
        "success_actions": "list of strings", "learned_actions": "list of strings", "learned_emitted": "int",
        "planning_wall_s": "float", "reset_wall_s": "float", "incubation_wall_s": "float", "wall_s": "float",
        "jobs": "int", "rollouts_unread": "int", "knowledge": "string",
        "backend": "string", "scenario_file": "string or null", "scenario_digest": "string",
        "assets": "mapping of {file, path}", "jitter_seed": "int or null", "world": "mapping"},
    CONTROLLERS: {  # an entry of `controllers:` (provenance.*: inside its `provenance`)
        "skill": "string", "base": "string", "settings": "mapping", "cost": "int", "bound": "mapping",
        "provenance": "mapping", "provenance.parent": "string", "provenance.param": "string",
        "provenance.value": "string", "provenance.mode": "string", "provenance.episode": "string",
        "provenance.seed": "string"},
    **{name: {f.name: RECORD_TYPES[str(f.type)] for f in record_fields(kind)} for name, kind in TRACED.items()},
    MEDIA_INDEX: {"format": "int", "fps": "int", "size": "[int, int]", "clips": "list"},
    f"{MEDIA_INDEX} clip": {"kind": "string", "episode": "int", "action": "string or null",
                             "verdict": "string or null", "file": "string", "poster": "string", "frames": "int",
                             "sim_s": "float"},
}
OPTIONAL: dict[str, set[str]] = {
    SUMMARY: {"format", "knowledge", "backend", "scenario_file", "scenario_digest", "assets", "jitter_seed", "world",
              "incubation_wall_s", "jobs", "rollouts_unread"},  # the last three: added with --jobs (issue 25)
    CONTROLLERS: {"bound", "provenance"},
    MEDIA_INDEX: {"fps", "size"},  # a page does without them; a replay's recorder requires them (sim.record)
    **{name: {f.name for f in record_fields(kind) if f.metadata.get("optional")} for name, kind in TRACED.items()},
}


def _check(record: Any, kind: str, where: str, what: str = "") -> dict[str, Any]:
    """`record` if it is an object with every field FIELDS[kind] requires and each field of its type;
    else an InputError at `where` (`file`, `file:line`) naming `what` (a record, an entry) and the field."""
    at = f"{where}: {what}: " if what else f"{where}: "
    if not isinstance(record, dict):
        raise InputError(f"{at}not a mapping")
    fields, optional = (FIELDS[kind], OPTIONAL.get(kind, set())) if kind in FIELDS else (_EVENT, set(_EVENT))
    for name, type_ in fields.items():
        owner, _, key = name.rpartition(".")
        holder: Any = record.get(owner) if owner else record
        if owner and not isinstance(holder, dict):  # its owner is optional and absent
            continue
        if key not in holder:
            if name in optional:
                continue
            raise InputError(f"{at}`{name}` missing ({_article(type_)}); docs/run-directory.md lists every field")
        if not TYPES[type_](holder[key]):
            raise InputError(f"{at}`{name}` is {_shown(holder[key])}, not {_article(type_)}")
    return record


def _shown(value: Any) -> str:
    text = json.dumps(value, allow_nan=True, default=str)
    return text if len(text) <= 40 else text[:37] + "..."


def _article(type_: str) -> str:
    return type_ if type_.startswith("[") else f"an {type_}" if type_[0] in "aeiou" else f"a {type_}"


def _json(text: str) -> Any:
    """JSON as the run wrote it: NaN and Infinity are not JSON, and no writer of a run makes them."""
    return json.loads(text, parse_constant=_no_constant)


def _no_constant(name: str):
    raise ValueError(f"{name} is not a JSON number")


IR = TypeVar("IR", pddl_ir.DomainIR, pddl_ir.ProblemIR)


@dataclass(frozen=True)
class PDDLFile(Generic[IR]):
    """A PDDL file of the run: its text and the IR `pddl.read` makes of it (`IR`: a DomainIR or a
    ProblemIR; a run directory's files are domains, `PDDLFile[DomainIR]`)."""

    path: Path
    text: str
    ir: IR


@dataclass(frozen=True)
class RunDir:
    """A finished run directory, read and checked (see `read_run`)."""

    path: Path
    format: int  # summary.json's `format` (0: written before the field existed, the same files)
    summary: dict[str, Any]  # summary.json as written
    events: tuple[Event, ...]  # trace.jsonl, in order
    domain: PDDLFile[pddl_ir.DomainIR]  # domain.pddl: the original domain
    learned_domain: PDDLFile[pddl_ir.DomainIR]  # domain.learned.pddl: Σ', original and learned actions with costs
    controllers: dict[str, dict[str, Any]]  # controllers.yaml: action name -> its entry (skill, base, settings, ...;
    # a learned action's `provenance` typed by `provenance.typed`)
    scenario: str | None = None  # scenario.cps: the scenario's text as the run read it; None if it has none

    def of_type(self, kind: str) -> tuple[Event, ...]:
        """The events of one type, in order (`run.of_type("learned")`); a kind the trace never
        writes (`plan`, a typo) is a ValueError naming the kinds, not an empty answer."""
        if kind not in TRACED and not any(e.type == kind for e in self.events):
            raise ValueError(f"no event kind {kind!r} in a trace: the kinds are {', '.join(TRACED)} "
                             f"(cpsdsl.events; docs/run-directory.md)")
        return tuple(e for e in self.events if e.type == kind)


def read_run(path: str | Path) -> RunDir:
    """The run directory at `path`; InputError, naming the file, when it is not a
    finished run of a format this cpsdsl reads (a missing file, a malformed line)."""
    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: no such run directory")
    if not path.is_dir():
        raise InputError(f"{path}: not a directory (a run directory holds {', '.join(RUN_FILES)})")
    strange = next((path / name for name in RUN_FILES if (path / name).exists() and not (path / name).is_file()), None)
    if strange is not None:  # a FIFO or a folder where a run writes a file: never opened, so never a hang
        raise InputError(f"{strange}: not a regular file (a run writes each of {', '.join(RUN_FILES)} as one)")
    missing = [name for name in RUN_FILES if not (path / name).is_file()]
    if missing:
        raise InputError(f"{path}: not a finished run directory, it has no {', '.join(missing)} "
                         f"(a run writes them all when it ends; a killed one leaves trace.jsonl only, "
                         f"which `cpsdsl.rundir.read_events` reads)")
    summary = _summary(path / SUMMARY)
    version = _format(summary, path / SUMMARY)
    _check(summary, SUMMARY, str(path / SUMMARY))
    events = read_events(path / TRACE)
    if not any(e.type == "end" for e in events):  # written however a run ended, before summary.json
        raise InputError(f"{path / TRACE}: no `end` record, which every finished run's trace has (cut short, "
                         f"or not this run's)")
    controllers = read_controllers(path / CONTROLLERS)
    for name, entry in controllers.items():
        _check(entry, CONTROLLERS, str(path / CONTROLLERS), f"`{name}`")
        if "provenance" in entry:  # text in the file, numbers once read (episode 3, not '3')
            entry["provenance"] = typed(entry["provenance"])
    return RunDir(path, version, summary, events, _domain(path / DOMAIN), _domain(path / LEARNED_DOMAIN), controllers,
                  _text(path / SCENARIO, MAX_SOURCE_BYTES) if (path / SCENARIO).exists() else None)


def read_events(path: str | Path) -> tuple[Event, ...]:
    """The records of a trace.jsonl (or of a run directory's), finished or still being written:
    a run appends whole lines only, so any line that is not a record is an InputError."""
    path = Path(path)
    if path.is_dir():
        path = path / TRACE
    try:
        lines = read_input(path, MAX_RECORDS_BYTES).decode("utf-8").splitlines()
    except (OSError, UnicodeDecodeError) as e:
        raise InputError(f"{path}: cannot read the trace ({getattr(e, 'strerror', None) or e})") from None
    events = []
    for number, text in enumerate(lines, 1):
        try:
            record = _json(text)
        except (ValueError, RecursionError) as e:
            raise InputError(f"{path}:{number}: not a JSON record ({getattr(e, 'msg', e)})") from None
        if not isinstance(record, dict) or not isinstance(record.get("type"), str):
            raise InputError(f"{path}:{number}: not a trace record (a JSON object with a string `type`)")
        kind = record["type"]
        events.append(Event.from_record(_check(record, kind, f"{path}:{number}", f"`{kind}` record"), number))
    return tuple(events)


@dataclass(frozen=True)
class Clip:
    """One video of media/index.json (`cpsdsl run --record`): an episode's, or one variant's."""

    kind: str  # "episode" or "variant"
    episode: int  # as in the trace, from 1
    action: str | None  # a variant's action name
    verdict: str | None  # a variant's verdict, as in the trace
    file: str  # the video, relative to the run directory (media/...)
    poster: str  # its first frame as a picture, relative to the run directory
    frames: int
    sim_s: float


def read_media(path: str | Path) -> tuple[Clip, ...] | None:
    """The clips of a run directory's media/index.json, in its order; None when the run was
    not recorded (no index).  InputError naming the file when it is not an index of this format
    or a clip's file lies outside the run directory (a page must not point anywhere else)."""
    index = Path(path) / MEDIA_INDEX
    if not index.is_file():
        return None
    try:
        doc = _json(_text(index, MAX_YAML_BYTES))
    except (ValueError, RecursionError) as e:
        raise InputError(f"{index}: not a media index ({e})") from None
    if not isinstance(doc, dict) or doc.get("format") != MEDIA_FORMAT:
        raise InputError(f"{index}: not a media index of format {MEDIA_FORMAT} "
                         f"(an object with `format`: {MEDIA_FORMAT})")
    _check(doc, MEDIA_INDEX, str(index))
    return tuple(_clip(c, index, n) for n, c in enumerate(doc["clips"], 1))


def _clip(c: Any, index: Path, n: int) -> Clip:
    where = f"{index}: clip {n}"
    _check(c, f"{MEDIA_INDEX} clip", str(index), f"clip {n}")
    if c["kind"] not in ("episode", "variant"):
        raise InputError(f"{where}: `kind` is {c['kind']!r}, not episode or variant")
    for key in ("file", "poster"):
        parts = Path(c[key]).parts
        if Path(c[key]).is_absolute() or ".." in parts or "\\" in c[key] or not parts or parts[0] != "media":
            raise InputError(f"{where}: `{key}` {c[key]!r} is not a path under media/")
    return Clip(c["kind"], c["episode"], c["action"], c["verdict"], c["file"], c["poster"], c["frames"],
                float(c["sim_s"]))


def _text(path: Path, limit: int) -> str:
    try:
        return read_input(path, limit).decode("utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise InputError(f"{path}: cannot read ({getattr(e, 'strerror', None) or e})") from None


def _summary(path: Path) -> dict[str, Any]:
    try:
        summary = _json(read_input(path, MAX_YAML_BYTES).decode("utf-8"))
    except (OSError, UnicodeDecodeError, ValueError, RecursionError) as e:
        raise InputError(f"{path}: not a run summary ({' '.join(str(e).split())})") from None
    if not isinstance(summary, dict):
        raise InputError(f"{path}: not a run summary (a JSON object)")
    return summary


def _format(summary: dict[str, Any], path: Path) -> int:
    version = summary.get("format", 0)
    if not isinstance(version, int) or isinstance(version, bool) or version < 0:
        raise InputError(f"{path}: `format` must be a whole number, not {version!r}")
    if version > FORMAT:
        raise InputError(f"{path}: run-directory format {version}, but this cpsdsl reads formats up to {FORMAT} "
                         f"(written by a newer cpsdsl)")
    return version


def _domain(path: Path) -> PDDLFile[pddl_ir.DomainIR]:
    from ..pddl.read import MAX_PDDL_BYTES, PDDLError, read_file

    try:
        text, read = read_input(path, MAX_PDDL_BYTES).decode("utf-8-sig"), read_file(path)
    except PDDLError as e:
        raise InputError(e.render()) from None
    except (OSError, UnicodeDecodeError) as e:
        raise InputError(f"{path}: cannot read ({getattr(e, 'strerror', None) or e})") from None
    if not isinstance(read, pddl_ir.DomainIR):
        raise InputError(f"{path}: a problem, where the run directory holds a domain")
    return PDDLFile(path, text, read)


def read_controllers(path: Path) -> dict:
    """The `controllers:` mapping of a controllers.yaml (for --knowledge and `read_run`);
    InputError naming the file if it is not one."""
    import yaml

    try:
        doc = load_yaml(path)  # safe: no Python tags, no aliases, a RecursionError is a YAMLError
    except (yaml.YAMLError, UnicodeDecodeError) as e:
        raise InputError(f"{path}: not a controllers file ({' '.join(str(e).split())})") from None
    if not isinstance(doc, dict) or not isinstance(doc.get("controllers"), dict):
        raise InputError(f"{path}: expected a mapping `controllers:` of action name -> controller entry")
    return doc["controllers"]


MAX_LESSONS_BYTES = 64 * 2**20  # as cps.lessons reads lessons.json


def learned_meanings(run: Path) -> dict[str, str]:
    """What each learned predicate of the run directory `run` means (none elsewhere): its
    grounding in the scenario language, as learned.cpsd declares it (read by the language's
    checker), and the objects it holds of by name (lessons.json); a file that does not read
    says so in place of the meaning."""
    out: dict[str, str] = {}
    module, evidence = run / LEARNED_MODULE, run / LESSONS
    if module.is_file():
        from ..lang import LangError, load as load_module  # only here: reading a run loads no scenario language

        try:
            text = read_input(module, MAX_SOURCE_BYTES).decode("utf-8").splitlines()  # capped, as every source
            for p in load_module(str(module), (str(run),)).predicates:
                if p.span is not None and Path(p.span.file).resolve() == module.resolve():
                    out[p.name] = text[p.span.line - 1].strip().removeprefix("predicate ").split(":=", 1)[1].strip()
        except (LangError, OSError, UnicodeDecodeError, IndexError) as e:
            return {"": f"{module} does not read: {' '.join(str(e).split())[:200]}"}
    if evidence.is_file():
        try:
            facts = json.loads(read_input(evidence, MAX_LESSONS_BYTES).decode("utf-8")).get("facts", {})
            for name, args in sorted(facts.items()):
                objects = ", ".join("(" + " ".join(map(str, a)) + ")" if len(a) > 1 else str(a[0]) for a in args)
                out[name] = f"{out[name]}, or by name: {objects}" if name in out else f"by name: {objects}"
        except (ValueError, OSError, AttributeError, TypeError, IndexError) as e:
            out[""] = f"{evidence} does not read: {' '.join(str(e).split())[:200]}"
    return out
