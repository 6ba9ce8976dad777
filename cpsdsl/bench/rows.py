"""The rows of a benchmark: what a trial's row holds, and DIR/trials.jsonl and DIR/trials.csv on disk.

One row per finished trial (`make_row`), appended to both files as it ends
(`record`); `load_rows` reads them back, leaving out (and warning of) lines
that are not well-formed rows (`row_problem`), and `latest_rows` keeps the
last row of each trial.  Both the batch (`bench.batch`) and the report
(`bench.report`) work from these rows alone.
"""

from __future__ import annotations

import csv
import io
import json
import math
import socket
import sys
from pathlib import Path

from ..diagnostics import InputError
from ..io import MAX_RECORDS_BYTES, MAX_SOURCE_BYTES, append_line, read_input, write_atomic

COLUMNS = ("scenario", "novelty", "delta", "trial", "seed", "jitter_seed", "strategy", "status", "error", "solved",
           "end", "noe", "episodes", "tac_sim_s", "exec_sim_s", "explore_sim_s", "variant_executions",
           "variant_executions_to_success", "success_actions", "learned", "learned_emitted", "planning_wall_s",
           "reset_wall_s", "wall_s", "host")
SUMMARY_FIELDS = ("solved", "end", "noe", "episodes", "tac_sim_s", "exec_sim_s", "explore_sim_s",
                  "variant_executions", "variant_executions_to_success", "success_actions", "learned_emitted",
                  "planning_wall_s", "reset_wall_s", "wall_s")
STATUSES = ("ok", "timeout", "crashed")  # ok = the run finished, solved or not
SETTINGS = "bench.json"  # the world (backend, rules) and agent options every trial of DIR shares (`bench.batch`)


def row_key(row: dict) -> tuple[str, str, int, int]:
    """A row's trial, as `Trial.key` (rows are matched to trials by it on --resume)."""
    return row["scenario"], row["strategy"], row["delta"], row["trial"]


def make_row(trial, status: str, summary: dict | None = None, error: str = "",
             wall_s: float | None = None, host: str | None = None) -> dict:
    """One trial's row (`trial`: a `trials.Trial`); a timed-out or crashed trial has no measures (None).  Apart from
    wall times and `host`, a row depends only on the trial, never on where or when it ran."""
    row = {"scenario": trial.scenario, "novelty": trial.novelty, "delta": trial.delta, "trial": trial.index,
           "seed": trial.seed, "jitter_seed": trial.jitter_seed, "strategy": trial.strategy, "status": status,
           "error": error, "host": host or socket.gethostname()}
    row.update({k: (summary or {}).get(k) for k in SUMMARY_FIELDS})
    learned = (summary or {}).get("learned_actions")
    row["learned"] = None if learned is None else len(learned)  # accepted variants, all in M
    row["solved"] = bool(row["solved"])
    if wall_s is not None:
        row["wall_s"] = wall_s
    return row


# ---- the rows on disk ----------------------------------------------------------------------------

def read_settings(out: Path) -> dict | None:
    """DIR/bench.json, the settings every trial of DIR shares; None where DIR has none (a bench
    from before it existed).  Read as every input is (a regular file, capped): a FIFO there is an
    error naming it, never a hang."""
    path = Path(out) / SETTINGS
    if not path.exists():
        return None
    try:
        held = json.loads(read_input(path, MAX_SOURCE_BYTES))
    except (ValueError, RecursionError, OSError) as e:  # not JSON (or too deep), not UTF-8, not a regular file
        raise InputError(f"{path}: not a bench settings file ({getattr(e, 'strerror', None) or e})") from None
    if not isinstance(held, dict):
        raise InputError(f"{path}: not a bench settings file (a JSON object)")
    return held


def load_rows(out: Path, warn=None) -> list[dict]:
    """The rows of DIR/trials.jsonl.  A torn last line (a kill mid-write) is not a row,
    nor is a line that is not a well-formed row (`warn`, if given, hears of each): it
    is left out of tables and its trial runs again on --resume."""
    path = Path(out) / "trials.jsonl"
    if not path.exists():
        return []
    if not path.is_file():
        raise InputError(f"{path}: not a file (a bench writes its rows there)")
    rows = []
    text = _read(path)
    lines = text.split("\n")  # line numbers as an editor counts them
    if lines and lines[-1] == "":
        lines.pop()
    torn = not text.endswith("\n")  # a row is written with its newline: without one, the last line was cut
    for number, line in enumerate(lines, 1):
        try:
            row = json.loads(line)
        except (ValueError, RecursionError):  # not JSON, a 5,000-digit number, 10,000 nested brackets
            row = None
        problem = row_problem(row)
        if problem is None:
            rows.append(row)
        elif warn is not None and not (torn and number == len(lines) and row is None):
            warn(f"{path}:{number}: not a trial row ({problem}); left out")
    return rows


def _read(path: Path) -> str:
    """The file's text as written: no newline translation (a \\r is no line end, and
    cutting a torn line must not rewrite the others), undecodable bytes replaced."""
    return read_input(path, MAX_RECORDS_BYTES).decode("utf-8", errors="replace")


def warn(text: str) -> None:
    """A warning on stderr (stdout carries tables)."""
    print(f"cpsdsl: warning: {text}", file=sys.stderr)


ROW_TYPES = {"scenario": str, "strategy": str, "delta": int, "trial": int, "seed": int, "status": str}
MEASURES = ("noe", "episodes", "tac_sim_s", "exec_sim_s", "explore_sim_s", "variant_executions",
             "variant_executions_to_success", "learned", "learned_emitted", "planning_wall_s", "reset_wall_s", "wall_s")
COUNTS = ("noe", "episodes", "variant_executions", "variant_executions_to_success", "learned", "learned_emitted")
MOST = 1e12  # far above any trial (a year is 3.2e7 s), far below where a sum of 10^6 rows overflows
FINISHED = ("noe", "episodes", "tac_sim_s", "wall_s")  # what every table and figure reads of a finished trial


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def row_problem(row) -> str | None:
    """Why `row` is not a trial row, or None: the keys a row is matched and counted by,
    of their types, a known status, measures that are finite numbers (or absent), and
    for a finished trial everything the report reads of it."""
    if not isinstance(row, dict):
        return "not an object"
    for key, kind in ROW_TYPES.items():
        if not isinstance(row.get(key), kind) or isinstance(row.get(key), bool):
            return f"`{key}` missing or not {kind.__name__}"
    if row["status"] not in STATUSES:
        return f"unknown status `{row['status']}`"
    if "novelty" not in row or not isinstance(row["novelty"], (str, type(None))):
        return "`novelty` missing or not a name"
    for key in MEASURES:
        v = row.get(key)
        if v is None:
            continue
        if not _number(v):
            return f"`{key}` is {v!r}, not a finite number"
        if key in COUNTS and not isinstance(v, int):
            return f"`{key}` is {v!r}, not a count"
        if not 0 <= v <= MOST:
            return f"`{key}` is {v!r}, outside [0, {MOST:g}]"
    if row["status"] == "ok":
        if not isinstance(row.get("solved"), bool):
            return "`solved` missing or not true/false"
        missing = [k for k in FINISHED if row.get(k) is None]
        if missing:
            return f"a finished trial without `{missing[0]}`"
        actions = row.get("success_actions")
        if not isinstance(actions, list) or not all(isinstance(a, str) for a in actions):
            return "`success_actions` is not a list of names"
    return None


def latest_rows(rows: list[dict], warn=None) -> list[dict]:
    """One row per trial, the last written (a crashed trial re-run on --resume has two).

    Two `ok` rows of one trial mean it ran twice to the end (two benches on
    one DIR before bench.lock, or a hand-merged file): it is counted once,
    and `warn`, if given, hears of it."""
    by_trial, finished = {}, {}
    for r in rows:
        by_trial.pop(row_key(r), None)
        by_trial[row_key(r)] = r
        if r["status"] == "ok":
            finished[row_key(r)] = finished.get(row_key(r), 0) + 1
    twice = sorted(k for k, n in finished.items() if n > 1)
    if twice and warn is not None:
        scenario, strategy, delta, trial = twice[0]
        warn(f"{len(twice)} trial{'s' if len(twice) != 1 else ''} finished more than once in trials.jsonl "
             f"(e.g. {scenario} {strategy} Δn {delta} trial {trial}); the latest row of each is counted")
    return list(by_trial.values())


def csv_line(row: dict) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="").writerow(
        [";".join(v) if isinstance(v, list) else ("" if v is None else v) for v in (row.get(c) for c in COLUMNS)])
    return buf.getvalue()


def start_files(out: Path, rows: list[dict]) -> None:
    """Cut a torn last line off trials.jsonl and make trials.csv hold exactly `rows`
    (a kill mid-write, or between the two appends, leaves them out of step)."""
    jsonl = out / "trials.jsonl"
    text = _read(jsonl) if jsonl.exists() else ""
    if text and not text.endswith("\n"):
        write_atomic(jsonl, text[:text.rfind("\n") + 1])
    write_atomic(out / "trials.csv", ",".join(COLUMNS) + "\n" + "".join(csv_line(r) + "\n" for r in rows))


def record(out: Path, row: dict) -> None:
    append_line(out / "trials.jsonl", json.dumps(row, sort_keys=True))
    append_line(out / "trials.csv", csv_line(row))
