"""The run directory, in one home: `layout` (the names of its files, its format number, what
`diff RUN_DIR` compares), `write` (the trace as it happens, the final files atomically) and
`read` (a run directory read back and checked: `RunDir`, `read_run`, `read_events`,
`read_media`, controllers.yaml; the field tables docs/run-directory.md specifies).  Everyone
imports it downward; it imports only the leaves (`io`, `events`, `diagnostics`,
`provenance`) and, to read PDDL, `pddl.read`.

The reader's names are importable from here (`cpsdsl.rundir.read_events`), loaded on first use
so that `rundir.layout` stays as light as a list of names.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .read import (FIELDS, FORMAT, OPTIONAL, TYPES, Clip, Event, PDDLFile, RunDir, learned_meanings,
                       read_controllers, read_events, read_media, read_run)

__all__ = ["FIELDS", "FORMAT", "OPTIONAL", "TYPES", "Clip", "Event", "PDDLFile", "RunDir", "learned_meanings",
           "read_controllers", "read_events", "read_media", "read_run"]


def __getattr__(name: str) -> Any:
    if name in __all__:
        from . import read

        return getattr(read, name)
    raise AttributeError(f"module 'cpsdsl.rundir' has no attribute {name!r}")
