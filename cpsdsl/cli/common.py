"""What the commands share: exit codes, the parser class, loading a scenario, the planner and
recording checks, argument types held to `cps.options`' rules, and the option groups several
commands take."""

from __future__ import annotations

import argparse
import sys

from ..diagnostics import InputError
from ..sim.record import MAX_PIXELS, SIDE_RULE, good_side


EXIT_OK, EXIT_FAIL, EXIT_USAGE, EXIT_INTERNAL = 0, 1, 2, 3


class Parser(argparse.ArgumentParser):
    def error(self, message):  # argparse's own usage errors exit 2, as ours do
        self.print_usage(sys.stderr)
        print(f"cpsdsl: error: {message}", file=sys.stderr)
        raise SystemExit(EXIT_USAGE)


def load_model(args, warn: bool = False):
    """The checked scenario; with `warn`, its warnings (a layout the scenario may mean) on
    stderr first, as `cpsdsl check` prints them, so a run does not hide them."""
    from ..lang.check import analyse

    model, report = analyse(args.file, tuple(args.path or ()))
    if model is None:
        raise report
    if warn and report.diagnostics:
        print(report.render(), file=sys.stderr)
    return model


def world_choice(args, model) -> str | None:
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


def check_planner(name: str, costs: bool, knowledge_form: str = "context"):
    """The planner `name`, refused before any work (exit 2) if it is not installed, unknown,
    cannot run, or (`costs`: for the agent) ignores action costs; a warning if it may not
    return cost-optimal plans (what that costs depends on the knowledge form)."""
    from ..pddl.planner import PlannerError, resolve

    try:
        p = resolve(name, costs=costs)
        p.probe()
    except PlannerError as e:
        raise InputError(str(e)) from None
    warning = p.warning(lessons=knowledge_form == "context")
    if costs and warning:
        print(f"cpsdsl: warning: {warning}", file=sys.stderr)
    return p


def check_val() -> None:
    """--validate needs Unified Planning's validator (exit 2 naming the extra if it is not installed)."""
    from ..pddl.planner import PlannerError, require_validator

    try:
        require_validator()
    except PlannerError as e:
        raise InputError(f"--validate: {e}") from None


def no_recording(args) -> None:
    """`run` without --record: --fps, --size and --video would be ignored, so they are refused."""
    given = [f"--{name}" for name in ("fps", "size", "video") if getattr(args, name) is not None]
    if given:
        raise InputError(f"{', '.join(given)}: how --record records; add --record")


def recording_of(args):
    """The `sim.record.Recording` of --fps, --size and --video; exit 2 for a world that cannot
    be filmed or without imageio, a warning when MP4 falls back to GIF (no ffmpeg)."""
    from ..world import backend_class

    from ..sim.record import DEFAULT_FPS, DEFAULT_SIZE, Recording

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


def world_options_of(args) -> dict:
    """The world backend's constructor options from `--gui` / `--rules`."""
    from ..world import world_options

    try:
        return world_options(args.backend, args.rules, getattr(args, "gui", False))
    except ValueError as e:  # --rules needs the symbolic backend, --gui the pybullet one
        raise InputError(f"{e}: add --backend {'symbolic' if args.rules else 'pybullet'}") from None


def float_arg(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid number: {text!r}") from None


def int_arg(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid int value: {text!r}") from None


def held_to(name: str, parse):
    """An argument type: the text parsed, then held to the rule `name` of cps.options, the one
    `Options` holds its fields to (so the CLI and the API refuse the same values)."""
    def convert(text: str):
        from ..cps import options

        try:
            return getattr(options, name)(parse(text))
        except ValueError as e:
            raise argparse.ArgumentTypeError(str(e)) from None
    return convert


natural_arg = held_to("natural", int_arg)


positive_int_arg = held_to("positive_int", int_arg)


positive_float_arg = held_to("positive_float", float_arg)


delta_arg = held_to("delta", int_arg)


jobs_arg = held_to("jobs", int_arg)


sweep_points_arg = held_to("sweep_points", int_arg)


def pixels_arg(text: str) -> int:
    value = positive_int_arg(text)
    if value > MAX_PIXELS:
        raise argparse.ArgumentTypeError(f"must be at most {MAX_PIXELS}")
    return value


def bounded_int_arg(upper: int):
    def parse(text: str) -> int:
        value = positive_int_arg(text)
        if value > upper:
            raise argparse.ArgumentTypeError(f"must be at most {upper}")
        return value
    return parse


def video_size_arg(text: str) -> tuple[int, int]:
    """`320x240` -> (320, 240), each side as `sim.record.good_side` says."""
    parts = text.lower().split("x")
    if len(parts) != 2 or not all(p.strip().isdigit() for p in parts):
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT, e.g. 320x240, not {text!r}")
    size = (int(parts[0]), int(parts[1]))
    if not all(map(good_side, size)):
        raise argparse.ArgumentTypeError(f"each side must be {SIDE_RULE}")
    return size


# ---- option groups several commands take ---------------------------------------------------------

def scenario_args(sp, worlds: bool = True) -> None:
    """A scenario file, the folders `use` looks in, and (with `worlds`) which of its worlds."""
    sp.add_argument("file", help="a scenario (.cps) or domain module (.cpsd)")
    sp.add_argument("--path", action="append", metavar="DIR", help="another folder to look for `use`d modules in")
    if worlds:
        g = sp.add_mutually_exclusive_group()
        g.add_argument("--original", action="store_true", help="the world without its novelty")
        g.add_argument("--novelty", metavar="NAME", help="the world with this novelty (default: the first)")


def planner_args(sp, what: str) -> None:
    from ..pddl.planner import DEFAULT_PLANNER

    sp.add_argument("--planner", metavar="NAME", default=DEFAULT_PLANNER,
                    help=f"{what}: fd:ALIAS or fd:SEARCH (Fast Downward), up:ENGINE (Unified Planning, "
                         f"pip install 'cpsdsl[planners]'); default {DEFAULT_PLANNER}")
    sp.add_argument("--validate", action="store_true",
                    help="check every plan with Unified Planning's validator before it is used "
                         "(pip install 'cpsdsl[planners]')")


def backend_args(sp) -> None:
    from ..world import BACKENDS, DEFAULT_BACKEND

    sp.add_argument("--backend", choices=sorted(BACKENDS), default=DEFAULT_BACKEND,
                    help=f"the world's simulator (default {DEFAULT_BACKEND}; symbolic: kinematics and declared "
                         f"rules, milliseconds per run)")
    sp.add_argument("--rules", metavar="YAML", help="symbolic backend: the skills' declared outcome rules")


def record_args(sp, when: str) -> None:
    from ..sim.record import DEFAULT_FPS, DEFAULT_SIZE, MAX_FPS, VIDEO_FORMATS

    sp.add_argument("--fps", type=bounded_int_arg(MAX_FPS), metavar="N",
                    help=f"{when}frames per simulated second, at most {MAX_FPS} (default {DEFAULT_FPS})")
    sp.add_argument("--size", type=video_size_arg, metavar="WxH",
                    help=f"{when}the pictures' size in pixels, even numbers (default {DEFAULT_SIZE[0]}x{DEFAULT_SIZE[1]})")
    sp.add_argument("--video", choices=VIDEO_FORMATS,
                    help=f"{when}the clips' format (default mp4; gif when no ffmpeg is found)")
