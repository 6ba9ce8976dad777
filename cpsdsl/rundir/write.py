"""Writing a run directory: trace.jsonl records as they happen, and the final files (their
contents are composed by `cps.run.write_outputs`; the recorder writes media/ through `io`).

Records are appended one complete line at a time (an interrupted run leaves a
valid prefix); everything else is written atomically.  Records hold simulated
quantities only -- wall-clock times go to summary.json -- so that the same file
and seed give an identical trace.
"""

from __future__ import annotations

import json
from pathlib import Path

from ..events import Event
from ..io import append_line, write_atomic
from .layout import MEDIA, MEDIA_INDEX, PLANS, REPORT, SCENARIO, TRACE

def _round(x):
    if isinstance(x, float):
        return round(x, 6)
    if isinstance(x, dict):
        return {k: _round(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_round(v) for v in x]
    return x


class Trace:
    """Appends records to `<dir>/trace.jsonl`; None as dir keeps them in memory only.
    A run into a folder that held one starts the trace, plans/ and media/ afresh."""

    def __init__(self, out_dir: Path | None):
        self.out_dir = out_dir
        self.records: list[dict] = []
        if out_dir is not None:
            out_dir.mkdir(parents=True, exist_ok=True)
            (out_dir / TRACE).write_text("")
            for stale in (out_dir / PLANS).glob("episode-*.plan"):  # a run again into the same folder
                stale.unlink()
            for name in (SCENARIO, REPORT):  # another run's: this one writes its own, or none
                (out_dir / name).unlink(missing_ok=True)
            for stale in (out_dir / MEDIA).glob("*"):  # its clips would pass for this run's
                if stale == out_dir / MEDIA_INDEX or stale.name.startswith(("episode-", "variant-")):
                    stale.unlink()

    def add(self, event: Event) -> dict:
        """Append the record of a traced event (cpsdsl.events): its fields, floats to 6 places."""
        rec = _round(event.record())
        self.records.append(rec)
        if self.out_dir is not None:
            append_line(self.out_dir / TRACE, json.dumps(rec, sort_keys=True))
        return rec

    def write(self, name: str, text: str) -> None:
        if self.out_dir is not None:
            write_atomic(self.out_dir / name, text)

    def write_json(self, name: str, data: dict) -> None:
        self.write(name, json.dumps(_round(data), indent=2, sort_keys=True) + "\n")
