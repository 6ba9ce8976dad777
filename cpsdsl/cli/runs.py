"""The commands that run a world: `run`, `campaign`, `replay`, `sweep`, `render`."""

from __future__ import annotations

import contextlib
import sys
from pathlib import Path

from ..diagnostics import InputError, inert
from ..diagnostics import interrupted_exit as _interrupted
from ..sim.record import MAX_PIXELS
from .common import (EXIT_FAIL, EXIT_OK, backend_args, check_planner, check_val, delta_arg, jobs_arg, load_model,
                     natural_arg, no_recording, pixels_arg, planner_args, positive_float_arg, positive_int_arg,
                     record_args, recording_of, scenario_args, sweep_points_arg, world_choice, world_options_of)


def cmd_run(args) -> int:
    import json
    import time

    from ..api import run
    from ..cps.options import Options
    from ..rundir.layout import LEARNED_DOMAIN, MEDIA_INDEX
    from ..view import LiveView

    model = load_model(args, warn=True)
    novelty = world_choice(args, model)
    out = Path(args.out) if args.out else Path("runs") / f"{model.name}-{time.strftime('%Y%m%d-%H%M%S')}"
    if args.knowledge and not Path(args.knowledge, LEARNED_DOMAIN).is_file():
        raise InputError(f"{args.knowledge}: not a run directory (no domain.learned.pddl)")
    check_planner(args.planner, costs=True, knowledge_form=args.knowledge_form)
    if args.validate:
        check_val()
    if not args.record:
        no_recording(args)
    recording = recording_of(args) if args.record else None
    opts = Options(seed=args.seed, strategy=args.strategy, delta=args.delta, grid=args.grid, accept=args.accept,
                   sigma=args.sigma, max_episodes=args.max_episodes, max_sim_s=args.max_sim_s,
                   max_variants=args.max_variants, max_wall_s=args.max_wall_s, run_through=args.run_through,
                   incubate=not args.no_incubation, planner=args.planner, validate=args.validate,
                   knowledge_form=args.knowledge_form, jobs=args.jobs)
    world_options_of(args)  # --rules and --gui checked with the CLI's hint, before anything runs
    view = None if args.json else LiveView()
    try:
        summary = run(model, novelty, options=opts, out=out, on_event=view, knowledge=args.knowledge, emit=args.emit,
                      backend=args.backend, rules=args.rules, gui=args.gui, record=recording)
    except KeyboardInterrupt as e:
        if view is not None:
            view.stop()
        print(inert(f"cpsdsl: interrupted; what was learned so far is in {out}"), file=sys.stderr)
        return _interrupted(e)
    page = None
    if args.report:
        from ..pages import write_run_page

        page = write_run_page(out)
    if args.json:
        print(json.dumps({**summary, "run_dir": str(out), **({"report": str(page)} if page else {})},
                         indent=2, sort_keys=True))
    elif view is not None:
        view.done(summary)  # the result on stdout, the progress on stderr
        print(inert(f"run directory: {out}" + (f"; page: {page}" if page else "")))
        if recording is not None:
            print(inert(f"recordings: {out / MEDIA_INDEX}"))
    return EXIT_OK if summary["solved"] else EXIT_FAIL


def cmd_campaign(args) -> int:
    import json

    from ..api import campaign
    from ..cps.options import Options

    steps = []
    for spec in args.files:
        file, _, world = spec.partition("@")
        args.file = file
        model = load_model(args, warn=True)
        if world and world != "original" and world not in {n.name for n in model.novelties}:
            raise InputError(f"{spec}: `{model.name}` has no novelty `{world}` "
                             f"(its worlds: original, {', '.join(n.name for n in model.novelties) or 'none'})")
        steps.append((model, None if world == "original" else world or model.default_novelty()))
    check_planner(args.planner, costs=True, knowledge_form=args.knowledge_form)
    opts = Options(seed=args.seed, strategy=args.strategy, planner=args.planner, knowledge_form=args.knowledge_form)
    try:
        rows = campaign(steps, args.out, options=opts, backend=args.backend, rules=args.rules, knowledge=args.knowledge)
    except KeyboardInterrupt as e:
        return _interrupted(e)
    for r in rows:
        print(json.dumps(r, sort_keys=True))
    return EXIT_OK if all(r["solved"] for r in rows) else EXIT_FAIL


def cmd_replay(args) -> int:
    """Simulate one episode or variant of a run again, check it against the trace, and film it."""
    from ..cps.replay import Replay, ReplayMismatch, plan_clip
    from ..view import output_console

    recording = recording_of(args)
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


def cmd_sweep(args) -> int:
    from rich.table import Table

    from rich.markup import escape

    from ..cps.executor import margin_text
    from ..cps.sweep import sweep
    from ..view import output_console
    from ..world import open_world

    model = load_model(args)
    novelty = world_choice(args, model)
    action = model.actions and next((a for a in model.actions if a.name == args.action), None)
    if action is None:
        raise InputError(f"{args.file}: no action `{args.action}`")
    if args.param not in {p.name for p in action.controller.params}:
        known = ", ".join(p.name for p in action.controller.params) or "none"
        raise InputError(f"{args.file}: action `{args.action}` has no parameter `{args.param}` (it has: {known})")
    world = open_world(args.backend, model.world(novelty), **world_options_of(args))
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
    from ..world import backend_class

    backend_class("pybullet")  # the simulator, quietly
    from ..sim.render import render

    model = load_model(args)
    try:
        path = render(model.world(world_choice(args, model)), args.out, args.width, args.height)
    except ValueError as e:
        raise InputError(str(e)) from None
    print(f"wrote {path}")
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


def register(sub) -> None:
    """Add this group's commands to the `cpsdsl` parser's subcommands."""
    from ..cps.options import ACCEPT_RULES, GRIDS, KNOWLEDGE_FORMS, MAX_DELTA, MAX_SWEEP_POINTS, STRATEGIES, Options

    default = Options()

    sp = sub.add_parser("run", help="plan, execute, incubate and learn until the goal holds")
    scenario_args(sp)
    sp.add_argument("--seed", type=natural_arg, default=default.seed, help=f"seed of every random choice (default {default.seed})")
    sp.add_argument("--out", metavar="DIR", help="run directory (default runs/<scenario>-<timestamp>)")
    sp.add_argument("--json", action="store_true", help="print only the summary, as JSON")
    sp.add_argument("--strategy", default=default.strategy, choices=sorted(STRATEGIES),
                    help=f"incubation strategy (default {default.strategy})")
    sp.add_argument("--delta", type=delta_arg, default=default.delta,
                    help=f"Δn, the interval partition value, at most {MAX_DELTA} (default {default.delta})")
    sp.add_argument("--grid", choices=GRIDS, default=default.grid,
                    help="paper: Δn+1 points from lower to upper bound; code: the authors' Δn points")
    sp.add_argument("--accept", choices=ACCEPT_RULES, default=default.accept,
                    help="defocused acceptance rule (see README)")
    sp.add_argument("--sigma", type=positive_float_arg, default=default.sigma,
                    help=f"σ of the IPS half-normal, in plan steps (default {default.sigma:g})")
    sp.add_argument("--max-episodes", type=positive_int_arg, default=default.max_episodes,
                    help=f"budget of episodes (default {default.max_episodes})")
    sp.add_argument("--max-sim-s", type=positive_float_arg, default=default.max_sim_s,
                    help=f"budget of simulated seconds (default {default.max_sim_s:g})")
    sp.add_argument("--max-variants", type=positive_int_arg, metavar="N", help="budget of babbled variants (default: none)")
    sp.add_argument("--max-wall-s", type=positive_float_arg, metavar="S",
                    help="budget of wall-clock seconds (default: none; a run it ends is not reproducible)")
    sp.add_argument("--run-through", action="store_true",
                    help="execute the whole plan and take the last failed action as a_f (the authors' code)")
    sp.add_argument("--no-incubation", action="store_true", help="stop after the first failed episode")
    sp.add_argument("--jobs", type=jobs_arg, default=default.jobs, metavar="N",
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
                    help="film every episode and babbled variant into DIR/media/ (pybullet or mujoco; "
                         "pip install 'cpsdsl[record]')")
    record_args(sp, "with --record: ")
    sp.set_defaults(func=cmd_run)

    sp = sub.add_parser("campaign", help="worlds one after another, each from the knowledge the previous left")
    sp.add_argument("files", nargs="+", metavar="FILE[@WORLD]",
                    help="scenarios of one domain, each in its first novelty's world, or @original / @NOVELTY")
    sp.add_argument("--path", action="append", metavar="DIR", help="another folder to look for `use`d modules in")
    sp.add_argument("--out", metavar="DIR", required=True, help="the campaign directory: one run directory per world")
    sp.add_argument("--seed", type=natural_arg, default=default.seed, help=f"seed of every run (default {default.seed})")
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
    g.add_argument("--episode", type=positive_int_arg, metavar="N", help="episode N (from 1, as in the trace)")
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
    sp.add_argument("--points", type=sweep_points_arg, default=7,
                    help=f"evenly spaced values, both bounds included, at most {MAX_SWEEP_POINTS:,} (default 7)")
    sp.add_argument("--occurrence", type=natural_arg, default=0, help="which occurrence of the action in the plan (default 0)")
    backend_args(sp)
    sp.set_defaults(func=cmd_sweep)

    sp = sub.add_parser("render", help="a picture of the scene from a fixed camera (PNG, JPEG, WebP, PDF, SVG)")
    scenario_args(sp)
    sp.add_argument("--out", required=True, metavar="FILE", help="the picture; its suffix picks the format "
                                                              "(.png, .jpg, .webp, .pdf, .svg); folders are created")
    sp.add_argument("--width", type=pixels_arg, default=800, help=f"pixels, at most {MAX_PIXELS} (default 800)")
    sp.add_argument("--height", type=pixels_arg, default=600, help=f"pixels, at most {MAX_PIXELS} (default 600)")
    sp.set_defaults(func=cmd_render)
