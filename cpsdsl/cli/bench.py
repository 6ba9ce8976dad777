"""The commands on many runs: `bench` (seeded trials, resumable) and `report` (a run's or a bench's page)."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from ..diagnostics import InputError
from .common import delta_arg, jobs_arg, natural_arg, check_planner, positive_float_arg, positive_int_arg, EXIT_OK


def cmd_bench(args) -> int:
    from ..bench.batch import bench, trial_workers
    from ..cps.options import bench_size

    if args.rules and args.world_backend != "symbolic":
        raise InputError("--rules declares outcomes for the symbolic backend; add --world-backend symbolic")
    if args.planner is not None:
        check_planner(args.planner, costs=True)
    options = tuple((k, getattr(args, k)) for k in BENCH_OPTIONS if getattr(args, k) is not None)
    jobs = args.jobs or 1
    workers = trial_workers(args.workers, jobs, os.cpu_count() or 1) if args.backend == "local" else args.workers
    files = scenario_files(args.files)
    try:
        bench_size(args.trials, len(files), len(args.delta), len(args.strategy))
    except ValueError as e:
        raise InputError(f"--trials {args.trials}: {e}") from None
    return bench(files, args.trials, args.delta, workers, args.seed, args.out,
                 resume=args.resume, strategies=args.strategy, timeout_s=args.timeout_s,
                 search_path=tuple(args.path or ()), backend=args.backend, address=args.address,
                 cpus_per_trial=max(args.cpus_per_trial, jobs), world=args.world_backend, rules=args.rules,
                 options=options)


BENCH_OPTIONS = ("grid", "accept", "sigma", "max_episodes", "max_sim_s", "max_variants", "max_wall_s", "planner", "jobs")


def scenario_files(patterns: list[str]) -> list[str]:
    """Files, or quoted glob patterns (`'scenarios/*.cps'`) expanded in sorted order."""
    import glob

    files = []
    for pattern in patterns:
        matches = sorted(glob.glob(pattern)) if glob.has_magic(pattern) else [pattern]
        if not matches:
            raise InputError(f"{pattern}: no scenario matches")
        files += [f for f in matches if f not in files]
    return files


def strategy_list_arg(text: str) -> tuple[str, ...]:
    """`paper,informed` -> ('paper', 'informed'), each a registered strategy."""
    from ..cps.options import STRATEGIES

    names = tuple(dict.fromkeys(t.strip() for t in text.split(",")))
    unknown = [n for n in names if n not in STRATEGIES]
    if unknown:
        raise argparse.ArgumentTypeError(f"unknown strategy {', '.join(unknown)} (known: {', '.join(sorted(STRATEGIES))})")
    return names


def cmd_report(args) -> int:
    """A bench directory (trials.jsonl): its table, summary, figures and page; a run directory
    (trace.jsonl): its page."""
    from ..rundir.layout import TRACE

    where = Path(args.dir)
    if not where.is_dir():
        what = "not a directory" if where.exists() else "no such directory"
        raise InputError(f"{args.dir}: {what} (a run directory, or a bench's --out DIR)")
    out = Path(args.out) if args.out else None
    if out is not None and out.is_dir():
        raise InputError(f"--out {args.out}: a directory; give the page's file name (e.g. {out / 'report.html'})")
    if out is not None:  # before a bench's summary and figures are written
        from ..pages import page_out

        page_out(out)
    if (where / "trials.jsonl").exists():  # not a file: the bench's reader says so
        from ..bench.report import report

        report(where, formats=args.figures, html=out)
    elif (where / TRACE).exists():
        from ..pages import write_run_page

        print(f"wrote {write_run_page(where, out)}")
    else:
        raise InputError(f"{args.dir}: neither a run directory (no {TRACE}) nor a bench directory (no trials.jsonl); "
                         f"give a `cpsdsl run --out` or `cpsdsl bench --out` folder")
    return EXIT_OK


def figure_formats_arg(text: str) -> tuple[str, ...]:
    from ..bench.report import FIGURE_FORMATS

    names = tuple(dict.fromkeys(t.strip().lower().lstrip(".") for t in text.split(",")))
    unknown = [n for n in names if n not in FIGURE_FORMATS]
    if unknown:
        raise argparse.ArgumentTypeError(f"unknown format {', '.join(unknown)} (known: {', '.join(FIGURE_FORMATS)})")
    return names


def delta_list_arg(text: str) -> tuple[int, ...]:
    """`3,5,7` -> (3, 5, 7)."""
    return tuple(dict.fromkeys(delta_arg(t) for t in text.split(",")))


def register(sub) -> None:
    """Add this group's commands to the `cpsdsl` parser's subcommands."""
    from ..cps.options import ACCEPT_RULES, GRIDS, MAX_DELTA, MAX_TRIALS, STRATEGIES, Options
    from ..pddl.planner import DEFAULT_PLANNER
    from ..world import BACKENDS, DEFAULT_BACKEND

    default = Options()

    sp = sub.add_parser("bench", help="many seeded trials in parallel, resumable: Table IV and Figures 2-3")
    sp.add_argument("files", nargs="+", metavar="FILE",
                    help="scenarios (.cps) or quoted glob patterns; each runs in its first novelty")
    sp.add_argument("--path", action="append", metavar="DIR", help="another folder to look for `use`d modules in")
    sp.add_argument("--trials", type=positive_int_arg, default=10,
                    help=f"trials per scenario and Δn (default 10; at most {MAX_TRIALS:,} in all)")
    sp.add_argument("--delta", type=delta_list_arg, default=(default.delta,), metavar="N[,N...]",
                    help=f"Δn values, each at most {MAX_DELTA} (default {default.delta})")
    sp.add_argument("--workers", type=positive_int_arg, help="parallel worker processes (default: all cores)")
    sp.add_argument("--seed", type=natural_arg, default=0, help="batch seed S; trial seeds derive from it (default 0)")
    sp.add_argument("--out", metavar="DIR", required=True, help="trials.jsonl, trials.csv, runs/, summary, plots")
    sp.add_argument("--resume", action="store_true", help="continue DIR: skip the trials it already holds")
    sp.add_argument("--strategy", type=strategy_list_arg, default=(default.strategy,), metavar="NAME[,NAME...]",
                    help=f"incubation strategies, each on the same trial seeds (known: {', '.join(sorted(STRATEGIES))})")
    sp.add_argument("--timeout-s", type=positive_float_arg, default=3600.0,
                    help="wall seconds after which a trial is killed and recorded as a timeout (default 3600)")
    sp.add_argument("--backend", choices=("local", "ray"), default="local",
                    help="local worker processes (default), or a Ray cluster (pip install 'cpsdsl[ray]')")
    sp.add_argument("--address", metavar="ADDR",
                    help="Ray: an existing cluster (host:port, or `auto`); default: a local one started for the bench")
    sp.add_argument("--cpus-per-trial", type=positive_float_arg, default=1.0, metavar="N", help="Ray: CPUs each trial asks for (default 1)")
    sp.add_argument("--world-backend", choices=sorted(BACKENDS), default=DEFAULT_BACKEND,
                    help=f"the trials' world (default {DEFAULT_BACKEND}); --rules for symbolic")
    sp.add_argument("--rules", metavar="YAML", help="symbolic world: the skills' declared outcome rules")
    g = sp.add_argument_group("agent options for every trial (default: as `cpsdsl run`; recorded in DIR/bench.json)")
    g.add_argument("--grid", choices=GRIDS)
    g.add_argument("--accept", choices=ACCEPT_RULES)
    g.add_argument("--sigma", type=positive_float_arg)
    g.add_argument("--max-episodes", type=positive_int_arg)
    g.add_argument("--max-sim-s", type=positive_float_arg)
    g.add_argument("--max-variants", type=positive_int_arg)
    g.add_argument("--max-wall-s", type=positive_float_arg)
    g.add_argument("--planner", metavar="NAME", help=f"as `cpsdsl run --planner` (default {DEFAULT_PLANNER})")
    g.add_argument("--jobs", type=jobs_arg, help="as `cpsdsl run --jobs`; the trials at once are then the cores // N "
                                              "(trials x jobs <= cores), and a Ray trial asks for N CPUs")
    sp.set_defaults(func=cmd_bench)

    sp = sub.add_parser("report", help="an HTML page of a run directory; a bench's table, summary.json, "
                                       "plots and page, from its rows")
    sp.add_argument("dir", metavar="DIR", help="a run directory (trace.jsonl) or a bench's --out DIR (trials.jsonl)")
    sp.add_argument("--out", metavar="FILE", help="the HTML page (default DIR/report.html)")
    sp.add_argument("--figures", type=figure_formats_arg, default=("png",), metavar="png,pdf,svg",
                    help="a bench's figures: their formats (default png)")
    sp.set_defaults(func=cmd_report)
