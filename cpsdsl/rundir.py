"""Reading a run directory back: summary.json, trace.jsonl, the domains, controllers.yaml,
scenario.cps, and the media index of a recorded run.

`cps.run` and `cps.trace` write a run directory (file names in `io`); this is
the one reader of it as a whole, for notebooks and scripts (`cpsdsl.read_run`).
The format, every file and every field: docs/run-directory.md.  What `--knowledge`,
`diff` and the bench read they read themselves, with their own checks; the
pieces here wrap those same readers (`pddl.read`, `cps.run`'s controllers
loader) so that no second parser of any file exists.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .cps.trace import FORMAT
from .diagnostics import InputError
from .io import CONTROLLERS, DOMAIN, LEARNED_DOMAIN, MEDIA_INDEX, RUN_FILES, SCENARIO, SUMMARY, TRACE

if TYPE_CHECKING:
    from .pddl import ir as pddl_ir

__all__ = ["FORMAT", "Clip", "Event", "PDDLFile", "RunDir", "read_events", "read_media", "read_run"]


@dataclass(frozen=True)
class Event:
    """One trace.jsonl record.  `type`, `episode` and `incubation` are typed (None for a
    record that has no such field: `end` has no episode, `action` no incubation); every
    other field is an attribute too (`e.plan`, `e.verdict`), and `raw` is the record as written."""

    type: str
    episode: int | None
    incubation: int | None
    line: int  # its line in trace.jsonl, from 1
    raw: dict[str, Any] = field(hash=False, repr=False)

    @classmethod
    def from_record(cls, record: dict[str, Any], line: int) -> "Event":
        return cls(record["type"], record.get("episode"), record.get("incubation"), line, record)

    def __getattr__(self, name: str) -> Any:
        raw = self.__dict__.get("raw")  # absent while unpickling or copying: no recursion
        if raw is None or name.startswith("__") or name not in raw:
            raise AttributeError(f"`{self.__dict__.get('type', '?')}` events have no field `{name}`")
        return raw[name]

    def __getitem__(self, name: str) -> Any:
        return self.raw[name]

    def get(self, name: str, default: Any = None) -> Any:
        return self.raw.get(name, default)


@dataclass(frozen=True)
class PDDLFile:
    """A PDDL file of the run: its text and the IR `pddl.read` makes of it."""

    path: Path
    text: str
    ir: pddl_ir.DomainIR | pddl_ir.ProblemIR


@dataclass(frozen=True)
class RunDir:
    """A finished run directory, read and checked (see `read_run`)."""

    path: Path
    format: int  # summary.json's `format` (0: written before the field existed, the same files)
    summary: dict[str, Any]  # summary.json as written
    events: tuple[Event, ...]  # trace.jsonl, in order
    domain: PDDLFile  # domain.pddl: the original domain
    learned_domain: PDDLFile  # domain.learned.pddl: Σ', original and learned actions with costs
    controllers: dict[str, dict[str, Any]]  # controllers.yaml: action name -> its entry (skill, base, settings, ...)
    scenario: str | None = None  # scenario.cps: the scenario's text as the run read it; None if it has none

    def of_type(self, kind: str) -> tuple[Event, ...]:
        """The events of one type, in order (`run.of_type("learned")`)."""
        return tuple(e for e in self.events if e.type == kind)


def read_run(path: str | Path) -> RunDir:
    """The run directory at `path`; InputError, naming the file, when it is not a
    finished run of a format this cpsdsl reads (a missing file, a malformed line)."""
    from .cps.run import read_controllers  # the loader --knowledge uses: no YAML aliases, a `controllers:` mapping

    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: no such run directory")
    if not path.is_dir():
        raise InputError(f"{path}: not a directory (a run directory holds {', '.join(RUN_FILES)})")
    missing = [name for name in RUN_FILES if not (path / name).is_file()]
    if missing:
        raise InputError(f"{path}: not a finished run directory, it has no {', '.join(missing)} "
                         f"(a run writes them all when it ends; a killed one leaves trace.jsonl only, "
                         f"which `cpsdsl.rundir.read_events` reads)")
    summary = _summary(path / SUMMARY)
    return RunDir(path, _format(summary, path / SUMMARY), summary, read_events(path / TRACE),
                  _pddl(path / DOMAIN), _pddl(path / LEARNED_DOMAIN), read_controllers(path / CONTROLLERS),
                  _text(path / SCENARIO) if (path / SCENARIO).is_file() else None)


def read_events(path: str | Path) -> tuple[Event, ...]:
    """The records of a trace.jsonl (or of a run directory's), finished or still being written:
    a run appends whole lines only, so any line that is not a record is an InputError."""
    path = Path(path)
    if path.is_dir():
        path = path / TRACE
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError) as e:
        raise InputError(f"{path}: cannot read the trace ({getattr(e, 'strerror', None) or e})") from None
    events = []
    for number, text in enumerate(lines, 1):
        try:
            record = json.loads(text)
        except json.JSONDecodeError as e:
            raise InputError(f"{path}:{number}: not a JSON record ({e.msg})") from None
        if not isinstance(record, dict) or not isinstance(record.get("type"), str):
            raise InputError(f"{path}:{number}: not a trace record (a JSON object with a string `type`)")
        events.append(Event.from_record(record, number))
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


MEDIA_FORMAT = 1  # media/index.json's `format` this reader knows


def read_media(path: str | Path) -> tuple[Clip, ...] | None:
    """The clips of a run directory's media/index.json, in its order; None when the run was
    not recorded (no index).  InputError naming the file when it is not an index of this format
    or a clip's file lies outside the run directory (a page must not point anywhere else)."""
    index = Path(path) / MEDIA_INDEX
    if not index.is_file():
        return None
    try:
        doc = json.loads(_text(index))
    except (json.JSONDecodeError, RecursionError) as e:
        raise InputError(f"{index}: not a media index ({e})") from None
    if not isinstance(doc, dict) or doc.get("format") != MEDIA_FORMAT or not isinstance(doc.get("clips"), list):
        raise InputError(f"{index}: not a media index of format {MEDIA_FORMAT} "
                         f"(an object with `format`: {MEDIA_FORMAT} and a list `clips`)")
    return tuple(_clip(c, index, n) for n, c in enumerate(doc["clips"], 1))


_TEXT, _WHOLE, _NAME_OR_NULL = (str, "a string"), (int, "a whole number"), ((str, type(None)), "a string or null")
_CLIP_TYPES = {"kind": _TEXT, "episode": _WHOLE, "action": _NAME_OR_NULL, "verdict": _NAME_OR_NULL, "file": _TEXT,
               "poster": _TEXT, "frames": _WHOLE, "sim_s": ((int, float), "a number")}


def _clip(c: Any, index: Path, n: int) -> Clip:
    where = f"{index}: clip {n}"
    if not isinstance(c, dict):
        raise InputError(f"{where} is not an object")
    for key, (kind, what) in _CLIP_TYPES.items():
        if not isinstance(c.get(key), kind) or isinstance(c.get(key), bool):
            raise InputError(f"{where}: `{key}` missing or not {what}")
    if c["kind"] not in ("episode", "variant"):
        raise InputError(f"{where}: `kind` is {c['kind']!r}, not episode or variant")
    for key in ("file", "poster"):
        parts = Path(c[key]).parts
        if Path(c[key]).is_absolute() or ".." in parts or "\\" in c[key] or not parts or parts[0] != "media":
            raise InputError(f"{where}: `{key}` {c[key]!r} is not a path under media/")
    return Clip(c["kind"], c["episode"], c["action"], c["verdict"], c["file"], c["poster"], c["frames"],
                float(c["sim_s"]))


def _text(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise InputError(f"{path}: cannot read ({getattr(e, 'strerror', None) or e})") from None


def _summary(path: Path) -> dict[str, Any]:
    try:
        summary = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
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


def _pddl(path: Path) -> PDDLFile:
    from .pddl.read import PDDLError, read_file

    try:
        return PDDLFile(path, path.read_text(encoding="utf-8"), read_file(path))
    except PDDLError as e:
        raise InputError(e.render()) from None
    except (OSError, UnicodeDecodeError) as e:
        raise InputError(f"{path}: cannot read ({getattr(e, 'strerror', None) or e})") from None
