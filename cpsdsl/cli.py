"""The `cpsdsl` command: subcommands that wire the stages together.

No logic lives here beyond argument handling and exit codes:
0 success / equal, 1 errors in the input / not solved / different,
2 usage or I/O trouble.  Errors are printed, never raised as tracebacks
(set CPSDSL_DEBUG=1 to see one for an internal error).
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import os
import sys
from pathlib import Path

from .diagnostics import InputError, LangError, Terminated, inert, terminate
from .diagnostics import interrupted_exit as _interrupted
from .sim.record import MAX_PIXELS, SIDE_RULE, good_side

EXIT_OK, EXIT_FAIL, EXIT_USAGE, EXIT_INTERNAL = 0, 1, 2, 3


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # argparse's own usage errors exit 2, as ours do
        self.print_usage(sys.stderr)
        print(f"cpsdsl: error: {message}", file=sys.stderr)
        raise SystemExit(EXIT_USAGE)


def _load(args, warn: bool = False):
    """The checked scenario; with `warn`, its warnings (a layout the scenario may mean) on
    stderr first, as `cpsdsl check` prints them, so a run does not hide them."""
    from .lang.check import analyse

    model, report = analyse(args.file, tuple(args.path or ()))
    if model is None:
        raise report
    if warn and report.diagnostics:
        print(report.render(), file=sys.stderr)
    return model


def _world_choice(args, model) -> str | None:
    """--original -> None; --novelty NAME -> NAME; default: the scenario's first novelty."""
    if getattr(args, "original", False):
        return None
    name = getattr(args, "novelty", None)
    if name is None:
        return model.default_novelty()
    try:
        return model.check_novelty(name)
    except ValueError as e:
        raise InputError(str(e)) from None


def cmd_new(args) -> int:
    from .new import new_scenario

    scenario, rules = new_scenario(args.name, args.domain, args.out)
    print(f"wrote {scenario} and {rules}; next, see docs/tutorial.md:\n"
          f"  cpsdsl check {scenario}\n"
          f"  cpsdsl run {scenario} --backend symbolic --rules {rules}  (seconds: outcomes declared by the rules)\n"
          f"  cpsdsl run {scenario}  (PyBullet: contact physics decides)")
    return EXIT_OK


def cmd_check(args) -> int:
    """Each file in turn, as linters do: every file's diagnostics, exit 1 if any had errors
    (or, with --strict, warnings)."""
    from .lang.check import analyse

    status = EXIT_OK
    for file in args.files:
        try:
            model, report = analyse(file, tuple(args.path or ()))
        except InputError as e:
            print(inert(f"cpsdsl: error: {e}"), file=sys.stderr)
            status = EXIT_USAGE
            continue
        if args.strict:  # warnings are errors
            report = LangError([dataclasses.replace(d, severity="error") for d in report.diagnostics], report.sources)
        if report.diagnostics:
            print(report.render(), file=sys.stderr)
        if model is None or report.errors:
            status = max(status, EXIT_FAIL)
            continue
        n = len(model.novelties)
        print(inert(f"{file}: ok") + f" ({len(model.actions)} actions, {len(model.predicates)} predicates, "
              f"{len(model.entities)} entities, {n} novelt{'y' if n == 1 else 'ies'})")
    return status


def cmd_compile(args) -> int:
    from .io import DOMAIN, PROBLEM, write_atomic
    from .pddl.compile import compile_model

    if args.dump == "ast":
        return _dump_ast(args)
    model = _load(args)
    if args.dump == "model":
        import yaml

        print(yaml.safe_dump(_plain(model), sort_keys=False, width=120), end="")
        return EXIT_OK
    planner = _planner(args.planner, costs=False) if args.plan else None
    if args.validate and not args.plan:
        raise InputError("--validate checks the plan of --plan; add --plan")
    if args.validate:
        _val()
    domain, problem = compile_model(model, _world_choice(args, model))
    if args.dialect != "costs":
        domain, problem = _in_dialect(domain, problem, args.dialect)
    if args.dump == "pddl" or (args.out is None and planner is None):
        print(domain)
        print(problem, end="")
    if args.out is not None:
        out = Path(args.out)
        write_atomic(out / DOMAIN, domain)
        write_atomic(out / PROBLEM, problem)
        if args.dump != "pddl":  # on stderr when stdout is for the plan
            print(f"wrote {out / 'domain.pddl'} and {out / 'problem.pddl'}", file=sys.stderr if planner else sys.stdout)
    return _print_plan(planner, domain, problem, args) if planner else EXIT_OK


def _in_dialect(domain: str, problem: str, dialect: str) -> tuple[str, str]:
    """Compiled domain and problem texts in `dialect` (`pddl.dialect`)."""
    from .pddl.dialect import DialectError, in_dialect
    from .pddl.read import read_text
    from .pddl.render import render_domain, render_problem

    d, p = read_text(domain), read_text(problem)
    try:
        return render_domain(in_dialect(d, dialect)), render_problem(in_dialect(p, dialect, d))
    except DialectError as e:
        raise InputError(str(e)) from None


def _print_plan(planner, domain: str, problem: str, args) -> int:
    """`compile --plan`: the plan on stdout in the standard form; 1 when there is none."""
    from .pddl.planner import PlannerError
    from .pddl.read import read_text

    try:
        found = planner.solve(read_text(domain), read_text(problem), validate=args.validate)
    except PlannerError as e:
        hint = " (--dialect strips has no negative preconditions)" if e.kind == "unsupported" and \
            args.dialect == "costs" else ""
        if e.kind in ("missing", "unknown", "unsupported"):
            raise InputError(f"{e}{hint}") from None
        print(f"cpsdsl: no plan: {e}", file=sys.stderr)
        return EXIT_FAIL
    print(found.text(), end="")
    return EXIT_OK


def _planner(name: str, costs: bool, knowledge_form: str = "context"):
    """The planner `name`, refused before any work (exit 2) if it is not installed, unknown,
    cannot run, or (`costs`: for the agent) ignores action costs; a warning if it may not
    return cost-optimal plans (what that costs depends on the knowledge form)."""
    from .pddl.planner import PlannerError, resolve

    try:
        p = resolve(name, costs=costs)
        p.probe()
    except PlannerError as e:
        raise InputError(str(e)) from None
    warning = p.warning(lessons=knowledge_form == "context")
    if costs and warning:
        print(f"cpsdsl: warning: {warning}", file=sys.stderr)
    return p


def _val() -> None:
    """--validate needs VAL (exit 2 naming the extra if it is not installed)."""
    from .pddl.planner import PlannerError, val_command

    try:
        val_command()
    except PlannerError as e:
        raise InputError(f"--validate: {e}") from None


def _dump_ast(args) -> int:
    from .lang.check import load_modules

    loaded = load_modules(Path(args.file), tuple(args.path or ()))
    if loaded.diags:
        raise LangError(loaded.diags, loaded.sources)
    for mod in loaded.modules:
        print(f"# {mod.file}")
        for item in mod.items:
            print(_plain_repr(item))
    return EXIT_OK


def _plain(x):
    """A model as YAML-safe data; members of the model's unions (groundings, terms,
    novelty changes) carry their kind, or the dump could not be read back."""
    from . import model as m

    tagged = set(m.Grounding.__args__) | set(m.Term.__args__) | set(m.Change.__args__)
    if dataclasses.is_dataclass(x):
        fields = {f.name: _plain(getattr(x, f.name)) for f in dataclasses.fields(x) if f.compare}  # not the text
        return {"kind": type(x).__name__, **fields} if type(x) in tagged else fields
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    return x


def _plain_repr(item) -> str:
    """One AST item, without the source spans that make reprs unreadable."""
    if dataclasses.is_dataclass(item):
        if type(item).__name__ == "Name":
            return item.value
        if type(item).__name__ == "Number":
            return f"{item.value:g}"
        fields = [f"{f.name}={_plain_repr(getattr(item, f.name))}" for f in dataclasses.fields(item) if f.name != "span"]
        return f"{type(item).__name__}({', '.join(fields)})"
    if isinstance(item, tuple):
        return "(" + ", ".join(_plain_repr(i) for i in item) + ")"
    return repr(item)


def cmd_run(args) -> int:
    import json
    import time

    from .cps.agent import Options
    from .cps.run import run_scenario
    from .io import LEARNED_DOMAIN, MEDIA_INDEX
    from .view import LiveView

    model = _load(args, warn=True)
    novelty = _world_choice(args, model)
    out = Path(args.out) if args.out else Path("runs") / f"{model.name}-{time.strftime('%Y%m%d-%H%M%S')}"
    if args.knowledge and not Path(args.knowledge, LEARNED_DOMAIN).is_file():
        raise InputError(f"{args.knowledge}: not a run directory (no domain.learned.pddl)")
    _planner(args.planner, costs=True, knowledge_form=args.knowledge_form)
    if args.validate:
        _val()
    recording = _recording(args) if args.record else _no_recording(args)
    opts = Options(seed=args.seed, strategy=args.strategy, delta=args.delta, grid=args.grid, accept=args.accept,
                   sigma=args.sigma, max_episodes=args.max_episodes, max_sim_s=args.max_sim_s,
                   max_variants=args.max_variants, max_wall_s=args.max_wall_s, run_through=args.run_through,
                   incubate=not args.no_incubation, planner=args.planner, validate=args.validate,
                   knowledge_form=args.knowledge_form, jobs=args.jobs)
    view = None if args.json else LiveView()
    try:
        summary = run_scenario(model, novelty, opts, out, view=view,
                               knowledge=Path(args.knowledge) if args.knowledge else None, emit=args.emit,
                               backend=args.backend, world_options=_world_options(args), record=recording)
    except KeyboardInterrupt as e:
        if view is not None:
            view.stop()
        print(inert(f"cpsdsl: interrupted; what was learned so far is in {out}"), file=sys.stderr)
        return _interrupted(e)
    page = None
    if args.report:
        from .pages import write_run_page

        page = write_run_page(out)
    if args.json:
        print(json.dumps({**summary, "run_dir": str(out), **({"report": str(page)} if page else {})},
                         indent=2, sort_keys=True))
    else:
        view.done(summary)  # the result on stdout, the progress on stderr
        print(inert(f"run directory: {out}" + (f"; page: {page}" if page else "")))
        if recording is not None:
            print(inert(f"recordings: {out / MEDIA_INDEX}"))
    return EXIT_OK if summary["solved"] else EXIT_FAIL


def cmd_campaign(args) -> int:
    import json

    from . import campaign
    from .cps.agent import Options

    steps = []
    for spec in args.files:
        file, _, world = spec.partition("@")
        args.file = file
        model = _load(args, warn=True)
        if world and world != "original" and world not in {n.name for n in model.novelties}:
            raise InputError(f"{spec}: `{model.name}` has no novelty `{world}` "
                             f"(its worlds: original, {', '.join(n.name for n in model.novelties) or 'none'})")
        steps.append((model, None if world == "original" else world or model.default_novelty()))
    _planner(args.planner, costs=True, knowledge_form=args.knowledge_form)
    opts = Options(seed=args.seed, strategy=args.strategy, planner=args.planner, knowledge_form=args.knowledge_form)
    try:
        rows = campaign(steps, args.out, options=opts, backend=args.backend, rules=args.rules, knowledge=args.knowledge)
    except KeyboardInterrupt as e:
        return _interrupted(e)
    for r in rows:
        print(json.dumps(r, sort_keys=True))
    return EXIT_OK if all(r["solved"] for r in rows) else EXIT_FAIL


def _no_recording(args) -> None:
    """`run` without --record: --fps, --size and --video would be ignored, so they are refused."""
    given = [f"--{name}" for name in ("fps", "size", "video") if getattr(args, name) is not None]
    if given:
        raise InputError(f"{', '.join(given)}: how --record records; add --record")


def _recording(args):
    """The `sim.record.Recording` of --fps, --size and --video; exit 2 for a world that cannot
    be filmed or without imageio, a warning when MP4 falls back to GIF (no ffmpeg)."""
    from .world import backend_class

    from .sim.record import DEFAULT_FPS, DEFAULT_SIZE, Recording

    backend = getattr(args, "backend", "pybullet")
    width, height = args.size or DEFAULT_SIZE
    try:
        recording, note = Recording(args.fps or DEFAULT_FPS, width, height, args.video or "mp4").encoder(backend)
    except InputError as e:
        raise InputError(f"--record: {e}" + (f"; drop --backend {backend}" if backend != "pybullet" else "")) from None
    backend_class(backend)  # the simulator, quietly
    if note:
        print(f"cpsdsl: warning: {note}", file=sys.stderr)
    return recording


def cmd_replay(args) -> int:
    """Simulate one episode or variant of a run again, check it against the trace, and film it."""
    from .cps.replay import Replay, ReplayMismatch, plan_clip
    from .view import output_console

    recording = _recording(args)
    run_dir = Path(args.run_dir)
    console = output_console(stderr=True)
    try:
        replay = Replay(run_dir, Path(args.scenario) if args.scenario else None, tuple(args.path or ()))
        clip = plan_clip(replay.run, args.episode, args.variant)
        what = f"episode {clip.episode}" if clip.kind == "episode" else f"variant {clip.variant} ({clip.action})"
        frames = 1 + int(clip.sim_s() * recording.fps)
        console.print(f"replaying {what}: {len(clip.setup)} step(s) to its start, {len(clip.steps)} filmed, "
                      f"about {frames} frames")
        with _frames_progress(console, frames) as on_frame:
            entry = replay.film(clip, recording, on_frame,
                                progress=lambda line: console.print(line, markup=False, highlight=False))
    except ReplayMismatch as e:
        print(f"cpsdsl: {e}", file=sys.stderr)
        return EXIT_FAIL
    console.print(f"{what} replayed as the trace has it; wrote {run_dir / entry['file']} ({entry['frames']} frames, "
                  f"{entry['sim_s']:g} sim s) and {run_dir / entry['poster']}", markup=False, highlight=False)
    return EXIT_OK


@contextlib.contextmanager
def _frames_progress(console, total: int):
    """A progress bar of the frames filmed, on a terminal (a frame takes ~50 ms); None in a pipe."""
    if not console.is_terminal:
        yield None
        return
    from rich.progress import BarColumn, Progress, TextColumn

    with Progress(TextColumn("  frames"), BarColumn(), TextColumn("{task.completed}/{task.total}"), console=console,
                  transient=True) as progress:
        task = progress.add_task("frames", total=total)
        yield lambda n: progress.update(task, completed=n)


def _world_options(args) -> dict:
    """The world backend's constructor options from `--gui` / `--rules`."""
    from .world import world_options

    try:
        return world_options(args.backend, args.rules, getattr(args, "gui", False))
    except ValueError as e:  # --rules needs the symbolic backend, --gui the pybullet one
        raise InputError(f"{e}: add --backend {'symbolic' if args.rules else 'pybullet'}") from None


def cmd_sweep(args) -> int:
    from rich.table import Table

    from rich.markup import escape

    from .cps.executor import margin_text
    from .cps.sweep import sweep
    from .view import output_console
    from .world import open_world

    model = _load(args)
    novelty = _world_choice(args, model)
    action = model.actions and next((a for a in model.actions if a.name == args.action), None)
    if action is None:
        raise InputError(f"{args.file}: no action `{args.action}`")
    if args.param not in {p.name for p in action.controller.params}:
        known = ", ".join(p.name for p in action.controller.params) or "none"
        raise InputError(f"{args.file}: action `{args.action}` has no parameter `{args.param}` (it has: {known})")
    world = open_world(args.backend, model.world(novelty), **_world_options(args))
    try:
        result = sweep(model, novelty, args.action, args.param, args.points, world, args.occurrence)
    except ValueError as e:
        raise InputError(f"{args.file}: {e}") from None
    finally:
        world.close()
    table = Table(title=f"{result.step}: {result.param} swept from the state before it "
                        f"(world: {novelty or 'original'}; plan fails at: {result.failed_step or 'nothing'})")
    for col in ("value", "effects", "side effects", "controller", "sim s"):
        table.add_column(col)
    for r in result.rows:
        side = ", ".join([f"+{a}" for a in r.side_adds] + [f"-{d}" for d in r.side_deletes]) or "-"
        shown = [margin_text(m) for m in r.margins] or list(r.missing)
        met = "[green]met[/green]" if r.effects_met else "[red]missing " + escape(", ".join(shown)) + "[/red]"
        table.add_row(str(r.value), met, side, r.controller or "ok", f"{r.sim_s:.2f}")
    output_console().print(table)
    return EXIT_OK


def cmd_render(args) -> int:
    from .world import backend_class

    backend_class("pybullet")  # the simulator, quietly
    from .sim.render import render

    model = _load(args)
    try:
        path = render(model.world(_world_choice(args, model)), args.out, args.width, args.height)
    except ValueError as e:
        raise InputError(str(e)) from None
    print(f"wrote {path}")
    return EXIT_OK


def cmd_diff(args) -> int:
    from .pddl.diff import diff_command

    return diff_command(args.a, args.b, args.format, args.stat, None)


def cmd_fmt_pddl(args) -> int:
    from .pddl.diff import Trouble, fmt_command, load
    from .pddl.read import PDDLError

    if args.dialect == "costs" and args.domain is None:
        return fmt_command(args.file)
    if args.dialect == "costs":
        raise InputError("--domain: only a problem in --dialect strips needs its domain")
    from .pddl import ir
    from .pddl.dialect import DialectError, in_dialect
    from .pddl.render import render_domain, render_problem

    try:
        x = load(Path(args.file))
        domain = load(Path(args.domain)) if args.domain else None
        if domain is not None and not isinstance(domain, ir.DomainIR):
            raise InputError(f"--domain {args.domain}: not a domain")
        if isinstance(x, ir.DomainIR) and domain is not None:
            raise InputError(f"{args.file} is a domain; --domain is for a problem")
        if isinstance(x, ir.ProblemIR) and domain is None:
            raise InputError(f"{args.file} is a problem: --dialect strips needs its domain too (--domain FILE)")
        text = render_domain(in_dialect(x, args.dialect)) if isinstance(x, ir.DomainIR) else \
            render_problem(in_dialect(x, args.dialect, domain))
    except PDDLError as e:
        print(e.render(), file=sys.stderr)
        return EXIT_USAGE
    except (Trouble, DialectError) as e:
        raise InputError(str(e)) from None
    sys.stdout.write(text)
    return EXIT_OK


def cmd_fmt(args) -> int:
    from .lang.fmt import fmt_command

    return fmt_command(args.files, check=args.check, diff=args.diff)


def cmd_lsp(args) -> int:
    try:
        from .lsp import serve
    except ImportError as e:
        raise InputError(f"the language server needs pygls ({e}); pip install 'cpsdsl[lsp]'") from None
    serve()
    return EXIT_OK


def cmd_bench(args) -> int:
    from .bench.batch import bench, trial_workers
    from .cps.options import bench_size

    if args.rules and args.world_backend != "symbolic":
        raise InputError("--rules declares outcomes for the symbolic backend; add --world-backend symbolic")
    if args.planner is not None:
        _planner(args.planner, costs=True)
    options = tuple((k, getattr(args, k)) for k in BENCH_OPTIONS if getattr(args, k) is not None)
    jobs = args.jobs or 1
    workers = trial_workers(args.workers, jobs, os.cpu_count() or 1) if args.backend == "local" else args.workers
    files = _scenario_files(args.files)
    try:
        bench_size(args.trials, len(files), len(args.delta), len(args.strategy))
    except ValueError as e:
        raise InputError(f"--trials {args.trials}: {e}") from None
    return bench(files, args.trials, args.delta, workers, args.seed, args.out,
                 resume=args.resume, strategies=args.strategy, timeout_s=args.timeout_s,
                 search_path=tuple(args.path or ()), backend=args.backend, address=args.address,
                 cpus_per_trial=max(args.cpus_per_trial, jobs), world=args.world_backend, rules=args.rules,
                 options=options)


# agent options a batch may set for every trial
BENCH_OPTIONS = ("grid", "accept", "sigma", "max_episodes", "max_sim_s", "max_variants", "max_wall_s", "planner", "jobs")


def _scenario_files(patterns: list[str]) -> list[str]:
    """Files, or quoted glob patterns (`'scenarios/*.cps'`) expanded in sorted order."""
    import glob

    files = []
    for pattern in patterns:
        matches = sorted(glob.glob(pattern)) if glob.has_magic(pattern) else [pattern]
        if not matches:
            raise InputError(f"{pattern}: no scenario matches")
        files += [f for f in matches if f not in files]
    return files


def _strategy_list(text: str) -> tuple[str, ...]:
    """`paper,informed` -> ('paper', 'informed'), each a registered strategy."""
    from .cps.options import STRATEGIES

    names = tuple(dict.fromkeys(t.strip() for t in text.split(",")))
    unknown = [n for n in names if n not in STRATEGIES]
    if unknown:
        raise argparse.ArgumentTypeError(f"unknown strategy {', '.join(unknown)} (known: {', '.join(sorted(STRATEGIES))})")
    return names


def _float(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid number: {text!r}") from None



def cmd_report(args) -> int:
    """A bench directory (trials.jsonl): its table, summary, figures and page; a run directory
    (trace.jsonl): its page."""
    from .io import TRACE

    where = Path(args.dir)
    if not where.is_dir():
        what = "not a directory" if where.exists() else "no such directory"
        raise InputError(f"{args.dir}: {what} (a run directory, or a bench's --out DIR)")
    out = Path(args.out) if args.out else None
    if out is not None and out.is_dir():
        raise InputError(f"--out {args.out}: a directory; give the page's file name (e.g. {out / 'report.html'})")
    if out is not None:  # before a bench's summary and figures are written
        from .pages import page_out

        page_out(out)
    if (where / "trials.jsonl").exists():  # not a file: the bench's reader says so
        from .bench.report import report

        report(where, formats=args.figures, html=out)
    elif (where / TRACE).exists():
        from .pages import write_run_page

        print(f"wrote {write_run_page(where, out)}")
    else:
        raise InputError(f"{args.dir}: neither a run directory (no {TRACE}) nor a bench directory (no trials.jsonl); "
                         f"give a `cpsdsl run --out` or `cpsdsl bench --out` folder")
    return EXIT_OK


def _figure_formats(text: str) -> tuple[str, ...]:
    from .bench.report import FIGURE_FORMATS

    names = tuple(dict.fromkeys(t.strip().lower().lstrip(".") for t in text.split(",")))
    unknown = [n for n in names if n not in FIGURE_FORMATS]
    if unknown:
        raise argparse.ArgumentTypeError(f"unknown format {', '.join(unknown)} (known: {', '.join(FIGURE_FORMATS)})")
    return names


def _delta_list(text: str) -> tuple[int, ...]:
    """`3,5,7` -> (3, 5, 7)."""
    return tuple(dict.fromkeys(_delta(t) for t in text.split(",")))


def _int(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid int value: {text!r}") from None


def _rule(name: str, parse):
    """An argument type: the text parsed, then held to the rule `name` of cps.options, the one
    `Options` holds its fields to (so the CLI and the API refuse the same values)."""
    def convert(text: str):
        from .cps import options

        try:
            return getattr(options, name)(parse(text))
        except ValueError as e:
            raise argparse.ArgumentTypeError(str(e)) from None
    return convert


_natural = _rule("natural", _int)
_positive_int = _rule("positive_int", _int)
_positive_float = _rule("positive_float", _float)
_delta = _rule("delta", _int)
_jobs = _rule("jobs", _int)
_sweep_points = _rule("sweep_points", _int)


def _pixels(text: str) -> int:
    value = _positive_int(text)
    if value > MAX_PIXELS:
        raise argparse.ArgumentTypeError(f"must be at most {MAX_PIXELS}")
    return value


def _bounded_int(upper: int):
    def parse(text: str) -> int:
        value = _positive_int(text)
        if value > upper:
            raise argparse.ArgumentTypeError(f"must be at most {upper}")
        return value
    return parse


def _video_size(text: str) -> tuple[int, int]:
    """`320x240` -> (320, 240), each side as `sim.record.good_side` says."""
    parts = text.lower().split("x")
    if len(parts) != 2 or not all(p.strip().isdigit() for p in parts):
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT, e.g. 320x240, not {text!r}")
    size = tuple(int(p) for p in parts)
    if not all(map(good_side, size)):
        raise argparse.ArgumentTypeError(f"each side must be {SIDE_RULE}")
    return size


def build_parser() -> argparse.ArgumentParser:
    from . import __version__
    from .cps.options import ACCEPT_RULES, GRIDS, KNOWLEDGE_FORMS, MAX_DELTA, MAX_SWEEP_POINTS, MAX_TRIALS, STRATEGIES, Options
    from .pddl.dialect import DIALECTS
    from .pddl.planner import DEFAULT_PLANNER
    from .world import BACKENDS, DEFAULT_BACKEND

    default = Options()

    def planner_args(sp, what):
        sp.add_argument("--planner", metavar="NAME", default=DEFAULT_PLANNER,
                        help=f"{what}: fd:ALIAS or fd:SEARCH (Fast Downward), up:ENGINE (Unified Planning, "
                             f"pip install 'cpsdsl[planners]'); default {DEFAULT_PLANNER}")
        sp.add_argument("--validate", action="store_true",
                        help="check every plan with VAL before it is used (pip install 'cpsdsl[planners]')")

    p = _Parser(prog="cpsdsl", description="Creative problem solving by behaviour babbling (Gizzi et al.), as a tool.")
    p.add_argument("--version", action="version", version=f"cpsdsl {__version__}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    def backend_args(sp):
        sp.add_argument("--backend", choices=sorted(BACKENDS), default=DEFAULT_BACKEND,
                        help=f"the world's simulator (default {DEFAULT_BACKEND}; symbolic: kinematics and declared "
                             f"rules, milliseconds per run)")
        sp.add_argument("--rules", metavar="YAML", help="symbolic backend: the skills' declared outcome rules")

    def record_args(sp, when):
        from .sim.record import DEFAULT_FPS, DEFAULT_SIZE, MAX_FPS, VIDEO_FORMATS

        sp.add_argument("--fps", type=_bounded_int(MAX_FPS), metavar="N",
                        help=f"{when}frames per simulated second, at most {MAX_FPS} (default {DEFAULT_FPS})")
        sp.add_argument("--size", type=_video_size, metavar="WxH",
                        help=f"{when}the pictures' size in pixels, even numbers (default {DEFAULT_SIZE[0]}x{DEFAULT_SIZE[1]})")
        sp.add_argument("--video", choices=VIDEO_FORMATS,
                        help=f"{when}the clips' format (default mp4; gif when no ffmpeg is found)")

    def scenario_args(sp, worlds=True):
        sp.add_argument("file", help="a scenario (.cps) or domain module (.cpsd)")
        sp.add_argument("--path", action="append", metavar="DIR", help="another folder to look for `use`d modules in")
        if worlds:
            g = sp.add_mutually_exclusive_group()
            g.add_argument("--original", action="store_true", help="the world without its novelty")
            g.add_argument("--novelty", metavar="NAME", help="the world with this novelty (default: the first)")

    from .new import DOMAINS

    sp = sub.add_parser("new", help="write a scenario skeleton (NAME.cps and its symbolic rules) that checks and runs")
    sp.add_argument("name", help="the scenario's name (letters, digits, _): NAME.cps and NAME.rules.yaml")
    sp.add_argument("--domain", choices=DOMAINS, default="kitchen", help="the domain module it uses (default kitchen)")
    sp.add_argument("--out", metavar="DIR", default=".", help="the folder to write into (default: here)")
    sp.set_defaults(func=cmd_new)

    sp = sub.add_parser("check", help="validate scenarios and domain modules")
    sp.add_argument("files", nargs="+", metavar="file", help="scenarios (.cps) and domain modules (.cpsd)")
    sp.add_argument("--path", action="append", metavar="DIR", help="another folder to look for `use`d modules in")
    sp.add_argument("--strict", action="store_true", help="warnings are errors: exit 1 if there are any")
    sp.set_defaults(func=cmd_check)

    sp = sub.add_parser("compile", help="compile a scenario to PDDL (domain.pddl, problem.pddl)")
    scenario_args(sp)
    sp.add_argument("--out", metavar="DIR", help="write domain.pddl and problem.pddl here (default: print them)")
    sp.add_argument("--dump", choices=("ast", "model", "pddl"), help="show one stage of the compilation")
    sp.add_argument("--dialect", choices=DIALECTS, default="costs",
                    help="costs: PDDL as cpsdsl writes it (default); strips: no action costs, no negative "
                         "preconditions, for pyperplan, PDDLGym and other STRIPS tools (see docs/planners.md)")
    sp.add_argument("--plan", action="store_true", help="plan the compiled problem and print the plan")
    planner_args(sp, "--plan's planner")
    sp.set_defaults(func=cmd_compile)

    sp = sub.add_parser("run", help="plan, execute, incubate and learn until the goal holds")
    scenario_args(sp)
    sp.add_argument("--seed", type=_natural, default=default.seed, help=f"seed of every random choice (default {default.seed})")
    sp.add_argument("--out", metavar="DIR", help="run directory (default runs/<scenario>-<timestamp>)")
    sp.add_argument("--json", action="store_true", help="print only the summary, as JSON")
    sp.add_argument("--strategy", default=default.strategy, choices=sorted(STRATEGIES),
                    help=f"incubation strategy (default {default.strategy})")
    sp.add_argument("--delta", type=_delta, default=default.delta,
                    help=f"Δn, the interval partition value, at most {MAX_DELTA} (default {default.delta})")
    sp.add_argument("--grid", choices=GRIDS, default=default.grid,
                    help="paper: Δn+1 points from lower to upper bound; code: the authors' Δn points")
    sp.add_argument("--accept", choices=ACCEPT_RULES, default=default.accept,
                    help="defocused acceptance rule (see README)")
    sp.add_argument("--sigma", type=_positive_float, default=default.sigma,
                    help=f"σ of the IPS half-normal, in plan steps (default {default.sigma:g})")
    sp.add_argument("--max-episodes", type=_positive_int, default=default.max_episodes,
                    help=f"budget of episodes (default {default.max_episodes})")
    sp.add_argument("--max-sim-s", type=_positive_float, default=default.max_sim_s,
                    help=f"budget of simulated seconds (default {default.max_sim_s:g})")
    sp.add_argument("--max-variants", type=_positive_int, metavar="N", help="budget of babbled variants (default: none)")
    sp.add_argument("--max-wall-s", type=_positive_float, metavar="S",
                    help="budget of wall-clock seconds (default: none; a run it ends is not reproducible)")
    sp.add_argument("--run-through", action="store_true",
                    help="execute the whole plan and take the last failed action as a_f (the authors' code)")
    sp.add_argument("--no-incubation", action="store_true", help="stop after the first failed episode")
    sp.add_argument("--jobs", type=_jobs, default=default.jobs, metavar="N",
                    help=f"worker processes that run an incubation's rollouts; the run is the same for every N "
                         f"(default {default.jobs}: all in this process; not with --record or --gui)")
    sp.add_argument("--knowledge", metavar="RUN_DIR", help="start from a finished run's learned domain and controllers")
    sp.add_argument("--gui", action="store_true", help="open a PyBullet window (needs a display)")
    backend_args(sp)
    sp.add_argument("--emit", choices=("informative", "all"), default="informative",
                    help="learned actions in domain.learned.pddl: those that add something (default), or every "
                         "accepted variant (controllers.yaml always has them all)")
    sp.add_argument("--knowledge-form", choices=KNOWLEDGE_FORMS, default=default.knowledge_form,
                    help="what domain.learned.pddl carries: learned preconditions and predicates that any planner "
                         "reads, costs breaking ties (context, default), or the paper's costs alone (costs)")
    sp.add_argument("--report", action="store_true", help="write the run's HTML page, RUN_DIR/report.html, "
                                                          "when it ends (as `cpsdsl report RUN_DIR` does)")
    planner_args(sp, "the agent's planner; it must read action costs")
    sp.add_argument("--record", action="store_true",
                    help="film every episode and babbled variant into DIR/media/ (pybullet or mujoco; pip install 'cpsdsl[record]')")
    record_args(sp, "with --record: ")
    sp.set_defaults(func=cmd_run)

    sp = sub.add_parser("campaign", help="worlds one after another, each from the knowledge the previous left")
    sp.add_argument("files", nargs="+", metavar="FILE[@WORLD]",
                    help="scenarios of one domain, each in its first novelty's world, or @original / @NOVELTY")
    sp.add_argument("--path", action="append", metavar="DIR", help="another folder to look for `use`d modules in")
    sp.add_argument("--out", metavar="DIR", required=True, help="the campaign directory: one run directory per world")
    sp.add_argument("--seed", type=_natural, default=default.seed, help=f"seed of every run (default {default.seed})")
    sp.add_argument("--strategy", default=default.strategy, choices=sorted(STRATEGIES),
                    help=f"incubation strategy (default {default.strategy})")
    sp.add_argument("--knowledge", metavar="RUN_DIR", help="the knowledge the first world starts from")
    sp.add_argument("--knowledge-form", choices=KNOWLEDGE_FORMS, default=default.knowledge_form,
                    help="what each learned domain carries (as for `run`)")
    backend_args(sp)
    planner_args(sp, "the agent's planner; it must read action costs")
    sp.set_defaults(func=cmd_campaign)

    sp = sub.add_parser("replay", help="simulate one episode or variant of a run again, as its trace has it, and film it")
    sp.add_argument("run_dir", metavar="RUN_DIR", help="a finished run directory (of the pybullet or mujoco backend)")
    g = sp.add_mutually_exclusive_group(required=True)
    g.add_argument("--episode", type=_positive_int, metavar="N", help="episode N (from 1, as in the trace)")
    g.add_argument("--variant", metavar="K|NAME",
                   help="the run's K-th babbled variant (from 1), or the one learned as action NAME")
    sp.add_argument("--scenario", metavar="FILE", help="the run's scenario (default: the file summary.json names)")
    sp.add_argument("--path", action="append", metavar="DIR", help="another folder to look for `use`d modules in")
    record_args(sp, "")
    sp.set_defaults(func=cmd_replay)

    sp = sub.add_parser("sweep", help="run one plan action across a parameter's range from the state before it")
    scenario_args(sp)
    sp.add_argument("--action", required=True, help="an action of the plan, e.g. push")
    sp.add_argument("--param", required=True, help="one of its controller parameters, e.g. rate")
    sp.add_argument("--points", type=_sweep_points, default=7,
                    help=f"evenly spaced values, both bounds included, at most {MAX_SWEEP_POINTS:,} (default 7)")
    sp.add_argument("--occurrence", type=_natural, default=0, help="which occurrence of the action in the plan (default 0)")
    backend_args(sp)
    sp.set_defaults(func=cmd_sweep)

    sp = sub.add_parser("render", help="a picture of the scene from a fixed camera (PNG, JPEG, WebP, PDF, SVG)")
    scenario_args(sp)
    sp.add_argument("--out", required=True, metavar="FILE", help="the picture; its suffix picks the format "
                                                              "(.png, .jpg, .webp, .pdf, .svg); folders are created")
    sp.add_argument("--width", type=_pixels, default=800, help=f"pixels, at most {MAX_PIXELS} (default 800)")
    sp.add_argument("--height", type=_pixels, default=600, help=f"pixels, at most {MAX_PIXELS} (default 600)")
    sp.set_defaults(func=cmd_render)

    sp = sub.add_parser("diff", help="semantic diff of two PDDL domains or problems (or run directories)")
    sp.add_argument("a", help="a PDDL domain or problem file, or a run directory (alone: its domain.pddl against "
                              "its domain.learned.pddl, what the run learned)")
    sp.add_argument("b", nargs="?", help="the file or run directory to compare `a` with (a run directory: its "
                                         "domain.learned.pddl)")
    sp.add_argument("--format", choices=("human", "unified", "json"), default="human",
                    help="human: by category, variants named after their parents (default); unified: a unified "
                         "diff of the canonical texts; json: the report as data")
    sp.add_argument("--stat", action="store_true", help="one line per category")
    sp.set_defaults(func=cmd_diff)

    sp = sub.add_parser("fmt-pddl", help="print a PDDL file in cpsdsl's canonical form")
    sp.add_argument("file")
    sp.add_argument("--dialect", choices=DIALECTS, default="costs",
                    help="strips: without action costs and negative preconditions (see docs/planners.md)")
    sp.add_argument("--domain", metavar="FILE", help="--dialect strips of a problem: the problem's domain")
    sp.set_defaults(func=cmd_fmt_pddl)

    sp = sub.add_parser("fmt", help="rewrite scenarios and domain modules in the canonical layout")
    sp.add_argument("files", nargs="+", metavar="FILE", help="scenarios (.cps) and domain modules (.cpsd)")
    sp.add_argument("--check", action="store_true", help="write nothing; exit 1 if a file would change")
    sp.add_argument("--diff", action="store_true", help="write nothing; print what would change as a unified diff")
    sp.set_defaults(func=cmd_fmt)

    sp = sub.add_parser("lsp", help="the language server, on stdin/stdout (pip install 'cpsdsl[lsp]')")
    sp.add_argument("--stdio", action="store_true", help="accepted for editor clients that pass it; stdio is the only transport")
    sp.set_defaults(func=cmd_lsp)

    sp = sub.add_parser("bench", help="many seeded trials in parallel, resumable: Table IV and Figures 2-3")
    sp.add_argument("files", nargs="+", metavar="FILE",
                    help="scenarios (.cps) or quoted glob patterns; each runs in its first novelty")
    sp.add_argument("--path", action="append", metavar="DIR", help="another folder to look for `use`d modules in")
    sp.add_argument("--trials", type=_positive_int, default=10,
                    help=f"trials per scenario and Δn (default 10; at most {MAX_TRIALS:,} in all)")
    sp.add_argument("--delta", type=_delta_list, default=(default.delta,), metavar="N[,N...]",
                    help=f"Δn values, each at most {MAX_DELTA} (default {default.delta})")
    sp.add_argument("--workers", type=_positive_int, help="parallel worker processes (default: all cores)")
    sp.add_argument("--seed", type=_natural, default=0, help="batch seed S; trial seeds derive from it (default 0)")
    sp.add_argument("--out", metavar="DIR", required=True, help="trials.jsonl, trials.csv, runs/, summary, plots")
    sp.add_argument("--resume", action="store_true", help="continue DIR: skip the trials it already holds")
    sp.add_argument("--strategy", type=_strategy_list, default=(default.strategy,), metavar="NAME[,NAME...]",
                    help=f"incubation strategies, each on the same trial seeds (known: {', '.join(sorted(STRATEGIES))})")
    sp.add_argument("--timeout-s", type=_positive_float, default=3600.0,
                    help="wall seconds after which a trial is killed and recorded as a timeout (default 3600)")
    sp.add_argument("--backend", choices=("local", "ray"), default="local",
                    help="local worker processes (default), or a Ray cluster (pip install 'cpsdsl[ray]')")
    sp.add_argument("--address", metavar="ADDR",
                    help="Ray: an existing cluster (host:port, or `auto`); default: a local one started for the bench")
    sp.add_argument("--cpus-per-trial", type=_positive_float, default=1.0, metavar="N", help="Ray: CPUs each trial asks for (default 1)")
    sp.add_argument("--world-backend", choices=sorted(BACKENDS), default=DEFAULT_BACKEND,
                    help=f"the trials' world (default {DEFAULT_BACKEND}); --rules for symbolic")
    sp.add_argument("--rules", metavar="YAML", help="symbolic world: the skills' declared outcome rules")
    g = sp.add_argument_group("agent options for every trial (default: as `cpsdsl run`; recorded in DIR/bench.json)")
    g.add_argument("--grid", choices=GRIDS)
    g.add_argument("--accept", choices=ACCEPT_RULES)
    g.add_argument("--sigma", type=_positive_float)
    g.add_argument("--max-episodes", type=_positive_int)
    g.add_argument("--max-sim-s", type=_positive_float)
    g.add_argument("--max-variants", type=_positive_int)
    g.add_argument("--max-wall-s", type=_positive_float)
    g.add_argument("--planner", metavar="NAME", help=f"as `cpsdsl run --planner` (default {DEFAULT_PLANNER})")
    g.add_argument("--jobs", type=_jobs, help="as `cpsdsl run --jobs`; the trials at once are then the cores // N "
                                              "(trials x jobs <= cores), and a Ray trial asks for N CPUs")
    sp.set_defaults(func=cmd_bench)

    sp = sub.add_parser("report", help="an HTML page of a run directory; a bench's table, summary.json, "
                                       "plots and page, from its rows")
    sp.add_argument("dir", metavar="DIR", help="a run directory (trace.jsonl) or a bench's --out DIR (trials.jsonl)")
    sp.add_argument("--out", metavar="FILE", help="the HTML page (default DIR/report.html)")
    sp.add_argument("--figures", type=_figure_formats, default=("png",), metavar="png,pdf,svg",
                    help="a bench's figures: their formats (default png)")
    sp.set_defaults(func=cmd_report)
    for command in sub.choices.values():  # a mistyped option is answered with the command's own usage (`main`)
        command.set_defaults(command_parser=command)
    return p


def main(argv: list[str] | None = None) -> int:
    import signal

    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    if extra:  # the command's own usage, not the top level's: its options are what was mistyped
        args.command_parser.error(f"unrecognized arguments: {' '.join(extra)}")
    signal.signal(signal.SIGTERM, terminate)
    try:
        return args.func(args)
    except LangError as e:
        print(e.render(), file=sys.stderr)
        return EXIT_FAIL
    except InputError as e:
        print(inert(f"cpsdsl: error: {e}"), file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt as e:
        print("cpsdsl: interrupted" if not isinstance(e, Terminated) else "cpsdsl: terminated", file=sys.stderr)
        return _interrupted(e)
    except BrokenPipeError:
        return EXIT_OK
    except OSError as e:  # I/O trouble the stages did not name: an --out that is a file, a full disk, ...
        where = f"{e.filename}: " if e.filename else ""
        print(inert(f"cpsdsl: error: {where}{e.strerror or e}"), file=sys.stderr)
        return EXIT_USAGE
    except Exception as e:  # the last line of defence: a message, not a traceback
        if os.environ.get("CPSDSL_DEBUG"):
            raise
        print(inert(f"cpsdsl: internal error: {type(e).__name__}: {e} (set CPSDSL_DEBUG=1 for details)"), file=sys.stderr)
        return EXIT_INTERNAL
