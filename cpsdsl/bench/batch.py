"""`cpsdsl bench`: plan the trials, skip those DIR already holds, run the rest, report.

The driver of a batch: it alone writes DIR (trials.jsonl, trials.csv, under
bench.lock), whichever executor runs the trials -- local worker processes
(`trials.run_batch`) or a Ray cluster (`ray_backend.run_batch_ray`) -- and it
shows progress and stops cleanly on Ctrl-C or SIGTERM.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import signal
import sys
from pathlib import Path

import numpy as np

from ..diagnostics import InputError, Terminated, interrupted_exit, terminate
from ..io import write_atomic
from . import report
from .rows import SETTINGS, STATUSES, latest_rows, load_rows, read_settings, record, row_key, start_files, warn
from .trials import Config, Trial, plan_trials, run_batch, run_name

EXIT_OK, EXIT_TROUBLE = 0, 1

BACKENDS = ("local", "ray")


def trial_workers(workers: int | None, jobs: int, cores: int) -> int:
    """How many trials run at once when each runs its rollouts in `jobs` processes: the cores
    shared, trials x jobs <= cores (`cores // jobs` by default, at least one); more is refused,
    since two processes on one core take as long as one after the other and hold twice the memory."""
    if workers is None:
        return max(1, cores // jobs)
    if jobs > 1 and workers * jobs > cores:
        raise InputError(f"--workers {workers} x --jobs {jobs} is {workers * jobs} processes on {cores} cores "
                         f"(hint: --workers {max(1, cores // jobs)}, or --jobs {max(1, cores // workers)})")
    return workers


def bench(files: list[str], trials: int, deltas: tuple[int, ...], workers: int | None, seed: int, out: str,
          resume: bool = False, strategies: tuple[str, ...] = ("paper",), timeout_s: float = 3600.0,
          search_path: tuple[str, ...] = (), backend: str = "local", address: str | None = None,
          cpus_per_trial: float = 1.0, world: str = "pybullet", rules: str | None = None,
          options: tuple[tuple[str, object], ...] = ()) -> int:
    """`cpsdsl bench`: plan the trials, skip those DIR already holds, run the rest, report.

    On --resume a trial whose last row is a crash (a worker or node that died) runs again;
    its new row is appended and supersedes the old one.  Rows are written by this process
    alone, as results arrive, whichever backend runs the trials.  `world`, `rules` and
    `options` (agent options every trial shares) are recorded in DIR/bench.json, with the
    digests of the scenarios and the rules; a --resume with other ones is refused."""
    from ..cps.run import scenario_digest
    from ..lang import load
    from ..jitter import apply_jitter

    out_dir = Path(out)
    scenarios = []
    inputs = {"scenarios": {}, "rules": None}  # what was run, by meaning: DIR/bench.json's `inputs`
    for f in files:
        model = load(f, search_path)
        novelty = model.default_novelty()
        try:
            apply_jitter(model.world(novelty), np.random.default_rng(0))  # a bad clause fails here, not per trial
        except ValueError as e:
            raise InputError(f"{f}: {e}") from None
        if model.name in (s[1] for s in scenarios):
            raise InputError(f"{f}: another file is also scenario `{model.name}` (trials are keyed by its name)")
        scenarios.append((str(f), model.name, novelty))
        inputs["scenarios"][model.name] = scenario_digest(model)
    if rules is not None:
        from ..symbolic.rules import load_rules

        loaded = load_rules(Path(rules))  # a bad file fails here, not per trial
        inputs["rules"] = hashlib.sha256(repr(loaded).encode("utf-8")).hexdigest()
        rules = str(Path(rules).resolve())
    planned = plan_trials(scenarios, trials, deltas, seed, strategies)
    cfg = Config(str(out_dir), tuple(search_path), world, rules, tuple(options))
    out_dir.mkdir(parents=True, exist_ok=True)
    with _lock(out_dir):
        return _run_bench(out_dir, planned, resume, cfg, timeout_s, workers, backend, address, cpus_per_trial, inputs)


@contextlib.contextmanager
def _lock(out_dir: Path):
    """DIR/bench.lock holds the pid of the one bench writing DIR (two would append the
    same trials twice); a lock left by a process that no longer runs is taken over."""
    path = out_dir / "bench.lock"
    for _ in range(2):
        try:
            fd = os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            try:
                pid = int(path.read_text().strip() or 0)
            except (OSError, ValueError):
                pid = 0
            if pid and _alive(pid):
                raise InputError(f"{out_dir}: another bench (pid {pid}) is writing this directory") from None
            path.unlink(missing_ok=True)  # stale
            continue
        with os.fdopen(fd, "w") as f:
            f.write(f"{os.getpid()}\n")
        break
    else:
        raise InputError(f"{out_dir}: cannot take {path}")
    try:
        yield
    finally:
        path.unlink(missing_ok=True)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


_BEFORE_SETTINGS = {"world": "pybullet", "rules": None, "options": {}}  # a DIR from before bench.json existed


def _run_bench(out_dir: Path, planned: list[Trial], resume: bool, cfg: Config, timeout_s, workers, backend, address,
               cpus_per_trial, inputs: dict) -> int:
    """The locked part of `bench`: what DIR holds, the trials still to run, running them, the report."""
    rows = load_rows(out_dir, warn=warn)
    if rows and not resume:
        raise InputError(f"{out_dir} already holds {len(rows)} trials: add --resume to continue it, "
                         f"or choose another --out")
    settings = out_dir / SETTINGS
    if rows:
        held = read_settings(out_dir) or _BEFORE_SETTINGS
        held_inputs = held.get("inputs")  # None: from before they were recorded
        held = {k: v for k, v in held.items() if k != "inputs"}
        if held != cfg.settings():
            raise InputError(f"{out_dir} was run with {json.dumps(held, sort_keys=True)}, not "
                             f"{json.dumps(cfg.settings(), sort_keys=True)}: resume it with the same "
                             f"--world-backend, --rules and agent options, or choose another --out")
        if held_inputs is not None:
            inputs = _same_inputs(out_dir, held_inputs, inputs, cfg.rules)
    write_atomic(settings, json.dumps(cfg.settings() | {"inputs": inputs}, indent=2, sort_keys=True) + "\n")
    done = {row_key(r): r for r in rows}
    for t in planned:
        r = done.get(t.key)
        if r is not None and r["seed"] != t.seed:
            raise InputError(f"{out_dir} was run with another --seed (trial {t.name} has seed {r['seed']})")
    todo = [t for t in planned if t.key not in done or done[t.key]["status"] == "crashed"]
    rerun = {t.key for t in todo}
    start_files(out_dir, [r for r in latest_rows(rows, warn) if row_key(r) not in rerun])  # the CSV: one row per trial
    counts = dict.fromkeys(STATUSES, 0) | {"solved": 0}
    interrupted = None
    with _progress(len(todo), len(planned) - len(todo)) as (bar, task, console):
        def on_row(row):
            record(out_dir, row)
            counts[row["status"]] += 1
            counts["solved"] += row["solved"]
            console.print(_row_line(row), highlight=False, soft_wrap=True)
            bar.update(task, advance=1, status=f"solved {counts['solved']} · timeout {counts['timeout']} · "
                                               f"crashed {counts['crashed']}")

        sigterm = []  # Ray's wait turns the handler's Terminated into a bare KeyboardInterrupt: remember the signal

        def on_sigterm(signum, frame):  # `kill`, `timeout`: stop as on Ctrl-C, exit 143
            sigterm.append(signum)
            terminate(signum, frame)

        previous = signal.signal(signal.SIGTERM, on_sigterm)
        try:
            if backend == "ray":
                from .ray_backend import run_batch_ray

                run_batch_ray(todo, cfg, timeout_s, on_row, address=address, cpus_per_trial=cpus_per_trial,
                              log=lambda text: console.print(text, highlight=False))
            else:
                run_batch(todo, cfg, workers or os.cpu_count() or 1, timeout_s, on_row)
        except KeyboardInterrupt as e:
            interrupted = Terminated() if sigterm else e
        finally:
            signal.signal(signal.SIGTERM, previous)
    if interrupted is not None:
        print(f"cpsdsl: {'terminated' if isinstance(interrupted, Terminated) else 'interrupted'}; the finished "
              f"trials are in {out_dir / 'trials.jsonl'}, continue with --resume", file=sys.stderr)
        return interrupted_exit(interrupted)
    report.report(out_dir)
    return EXIT_TROUBLE if counts["timeout"] or counts["crashed"] else EXIT_OK


def _same_inputs(out_dir: Path, held, inputs: dict, rules: str | None) -> dict:
    """The inputs DIR's rows were run with and this bench's, merged; InputError if a scenario or
    the rules file changed at the same name (their meaning, `cps.run.scenario_digest`, not their
    text): the rows of two worlds would be averaged into one cell of Table IV.  Refused rather
    than started as a new group, since rows are keyed by the scenario's name alone."""
    scenarios = held.get("scenarios") if isinstance(held, dict) else None
    if not isinstance(scenarios, dict):
        raise InputError(f"{out_dir / SETTINGS}: `inputs` is not what a bench writes; choose another --out")
    for name, digest in inputs["scenarios"].items():
        if scenarios.get(name, digest) != digest:
            raise InputError(f"{out_dir}: scenario `{name}` has changed since this directory's trials were run: "
                             f"its rows would mix two worlds; run it into another --out")
    if held.get("rules") not in (None, inputs["rules"]):
        raise InputError(f"{out_dir}: the rules file {rules} has changed since this directory's trials were run: "
                         f"its rows would mix two worlds; run it into another --out")
    return {"scenarios": scenarios | inputs["scenarios"], "rules": inputs["rules"]}


def _row_line(row: dict) -> str:
    name = run_name(*row_key(row))
    if row["status"] != "ok":
        return f"{name}: {row['status']} ({row['error']})"
    verdict = "solved" if row["solved"] else f"not solved ({row['end']})"
    return (f"{name}: {verdict}, NOE {row['noe']}, TAC {row['tac_sim_s']:.1f} sim s, "
            f"{', '.join(row['success_actions']) or '-'} ({row['wall_s']:.1f} s)")


@contextlib.contextmanager
def _progress(total: int, already: int):
    """A rich progress bar on stderr with elapsed time and ETA; yields (bar, task, console)."""
    from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn,
                               TimeRemainingColumn)

    from ..view import output_console

    console = output_console(stderr=True)
    with Progress(TextColumn("[bold]bench"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                  TextColumn("ETA"), TimeRemainingColumn(), TextColumn("{task.fields[status]}"),
                  console=console) as bar:
        if already:
            console.print(f"{already} trials already done; {total} to run")
        yield bar, bar.add_task("bench", total=total, status=""), console
