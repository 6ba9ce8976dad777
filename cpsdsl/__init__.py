"""cpsdsl: creative problem solving by behaviour babbling, as a scenario language and tool.

The Python API (docs/api.md): `load`/`loads` a scenario, `compile` it to PDDL,
`open_world`, `run` the agent, `read_run` a run directory back, `diff` two
domains.  Each function wraps the stage the CLI uses, so a script and
`cpsdsl run` give the same files.  Everything heavy is imported on first use:
`import cpsdsl` loads neither the checker, nor numpy, nor PyBullet.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Iterable

if TYPE_CHECKING:
    from .diagnostics import Diagnostic, InputError, LangError
    from .cps.options import Options
    from .model import Model
    from .pddl import ir
    from .pddl.diff import Report
    from .rundir import Event, PDDLFile, RunDir, read_run
    from .sim.record import Recording
    from .world import World

__version__ = "0.1.0"

__all__ = ["Diagnostic", "Event", "EventCallback", "InputError", "LangError", "Model", "Options", "PDDLFile",
           "Recording", "Report", "RunDir", "campaign", "compile", "diff", "load", "loads", "open_world", "read_run",
           "run"]

# The agent calls it as `on_event(name, **fields)`, synchronously; the events: docs/api.md.
EventCallback = Callable[..., None]

# name -> (module, attribute), imported on first use (PEP 562)
_LAZY = {
    "Diagnostic": ("diagnostics", "Diagnostic"),
    "InputError": ("diagnostics", "InputError"),
    "LangError": ("diagnostics", "LangError"),
    "Options": ("cps.options", "Options"),
    "Model": ("model", "Model"),
    "Report": ("pddl.diff", "Report"),
    "Event": ("rundir", "Event"),
    "PDDLFile": ("rundir", "PDDLFile"),
    "RunDir": ("rundir", "RunDir"),
    "read_run": ("rundir", "read_run"),
    "Recording": ("sim.record", "Recording"),
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        from importlib import import_module

        module, attr = _LAZY[name]
        return getattr(import_module(f".{module}", __name__), attr)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    """The public API and the package's own attributes, not what it imported for itself (`Path`, `Any`)."""
    return sorted({*__all__, "__version__", *(n for n in globals() if n.startswith("__"))})


def load(file: str | Path, path: Iterable[str | Path] = ()) -> Model:
    """The checked model of a scenario file; `path`: more folders where `use NAME` looks
    (after the file's folder and a `domains/` next to or above it, before CPSDSL_PATH and
    cpsdsl's own domain library).
    LangError (every diagnostic, located) for errors in the text, InputError for a missing file."""
    from .lang import load as load_file

    return load_file(_typed("load: file", file, (str, Path)), _paths(path))


def loads(text: str, name: str = "<string>", path: Iterable[str | Path] = ()) -> Model:
    """The checked model of a scenario given as text.  `name` stands for its file: diagnostics
    say `name:line:col`, and `use` looks next to it (relative to the working directory) and in a
    `domains/` next to or above it, then in `path`, CPSDSL_PATH and cpsdsl's domain library."""
    from .lang import load as load_file

    return load_file(_typed("loads: name", name, (str, Path)), _paths(path), text=_typed("loads: text", text, str))


def compile(model: Model, novelty: str | None = None) -> tuple[str, str]:
    """The domain and problem PDDL texts of `model` in the world of `novelty` (None: the original
    world), byte for byte what `cpsdsl compile` writes."""
    from .pddl.compile import compile_model

    return compile_model(model, _novelty(_model(model, "compile"), novelty))


def open_world(model: Model, novelty: str | None = None, backend: str = "pybullet", *,
               rules: str | Path | None = None, gui: bool = False) -> World:
    """A world of `model` with `novelty` applied (None: the original world), from the backend
    `backend` ("pybullet", "mujoco" or "symbolic"); `rules`: the symbolic backend's outcome rules (YAML,
    e.g. scenarios/kitchen.rules.yaml), `gui`: PyBullet's window.  Close it when done."""
    from .world import open_world as open_backend

    novelty = _novelty(_model(model, "open_world"), novelty)
    return open_backend(backend, model.world(novelty), **_world_options(backend, rules, gui))


def run(model: Model, novelty: str | None = None, *, options: Options | None = None, out: str | Path | None = None,
        on_event: EventCallback | None = None, backend: str = "pybullet", rules: str | Path | None = None,
        gui: bool = False, knowledge: str | Path | None = None, emit: str = "informative",
        jitter_seed: int | None = None, record: Recording | None = None) -> dict[str, Any]:
    """Run the CPS loop in the world of `novelty` (None: the original world) and return the summary.

    `out` is the run directory to write (docs/run-directory.md), None to write nothing;
    `record`: a `cpsdsl.Recording` (fps, width, height, video) films every episode and babbled
    variant into out/media/ as `cpsdsl run --record` does (pybullet; a GIF fallback warns);
    `on_event(name, **fields)` hears the loop as it runs (the events: docs/api.md);
    `knowledge`: a finished run directory to start from (`cpsdsl run --knowledge`);
    `emit`: "informative" or "all" learned actions in domain.learned.pddl (`--emit`);
    `jitter_seed` draws the scenario's declared jitter into the world (bench trials)."""
    from .cps.options import Options
    from .cps.run import run_scenario

    _model(model, "run")
    options = Options() if options is None else options
    if not isinstance(options, Options):  # an Options checks each field as it is set
        raise TypeError(f"run: options must be a cpsdsl.Options, not {type(options).__name__}")
    _check_choice("emit", emit, ("informative", "all"))
    if record is not None:
        import warnings

        from .diagnostics import InputError

        if out is None:
            raise InputError("record: a recording is written into the run directory; give `out`")
        record, note = record.encoder(backend)
        if note:
            warnings.warn(note, stacklevel=2)
    return run_scenario(model, _novelty(model, novelty), options, None if out is None else Path(out),
                        view=on_event, knowledge=None if knowledge is None else Path(knowledge),
                        jitter_seed=jitter_seed, emit=emit, backend=backend,
                        world_options=_world_options(backend, rules, gui), record=record)


def campaign(steps: Iterable[tuple[Model, str | None]], out: str | Path, *, options: Options | None = None,
             backend: str = "pybullet", rules: str | Path | None = None,
             knowledge: str | Path | None = None) -> list[dict[str, Any]]:
    """Worlds one after another, each from the knowledge the previous left (`cpsdsl campaign`):
    `steps` are (model, novelty) pairs of one domain (None: the original world); `out` gets one run
    directory per step and campaign.json; returns its rows.  `knowledge`: where the first starts."""
    from .cps.options import Options
    from .cps.run import run_campaign
    from .diagnostics import InputError

    steps = [(m, _novelty(m, n)) for m, n in steps]
    if len({m.domain for m, _ in steps}) > 1:
        raise InputError(f"a campaign's worlds share one domain: {', '.join(sorted({m.domain for m, _ in steps}))}")
    options = Options() if options is None else options
    if not isinstance(options, Options):  # an Options checks each field as it is set
        raise TypeError(f"campaign: options must be a cpsdsl.Options, not {type(options).__name__}")
    return run_campaign(steps, options, Path(out), backend=backend, world_options=_world_options(backend, rules, False),
                        knowledge=None if knowledge is None else Path(knowledge))


def diff(a: str | Path | PDDLFile | ir.DomainIR | ir.ProblemIR,
         b: str | Path | PDDLFile | ir.DomainIR | ir.ProblemIR | None = None) -> Report:
    """The semantic diff of two domains or two problems (docs/diff.md): two files or run
    directories (one stands for its domain.learned.pddl; a run directory alone compares its
    domain.pddl with its domain.learned.pddl), or two parsed ones (`read_run(...).domain`, IR).
    `report.equal`; `cpsdsl.pddl.diff.human_lines`/`as_json` print it.  InputError on trouble."""
    from .diagnostics import InputError
    from .pddl import diff as pddl_diff, ir
    from .pddl.read import PDDLError
    from .rundir import PDDLFile

    paths = (str, Path)
    if isinstance(a, paths) and (b is None or isinstance(b, paths)):
        try:
            return pddl_diff.compare(str(a), None if b is None else str(b))
        except pddl_diff.Trouble as e:
            raise InputError(str(e)) from None
        except PDDLError as e:
            raise InputError(e.render()) from None
    parsed = []
    for x, label in ((a, "a"), (b, "b")):
        if isinstance(x, PDDLFile):
            x, label = x.ir, str(x.path)
        if not isinstance(x, (ir.DomainIR, ir.ProblemIR)):
            raise InputError("diff compares two paths (PDDL files or run directories) or two parsed "
                             f"domains or problems, not {type(a).__name__} and {type(b).__name__}")
        parsed.append((x, label))
    (x, label_a), (y, label_b) = parsed
    if type(x) is not type(y):
        raise InputError(f"{label_a} and {label_b}: compare two domains or two problems, not one of each")
    compare = pddl_diff.compare_domains if isinstance(x, ir.DomainIR) else pddl_diff.compare_problems
    return compare(x, y, label_a, label_b)


def _typed(what: str, value, types):
    """`value` if it is one of `types`, else a TypeError naming the argument (not one from deep inside)."""
    if not isinstance(value, types):
        names = " or ".join(t.__name__ for t in (types if isinstance(types, tuple) else (types,)))
        raise TypeError(f"{what}: expected {names}, not {type(value).__name__}")
    return value


def _paths(path) -> tuple[str, ...]:
    """`path` (folders where `use` looks) as strings; a lone string is one folder's name, not its letters."""
    if isinstance(path, (str, Path)):
        path = (path,)
    return tuple(str(_typed("path", p, (str, Path))) for p in _typed("path", path, Iterable))


def _model(model: Model, caller: str) -> Model:
    """`model` if it is a Model, else a TypeError that says where one comes from."""
    from .model import Model

    if not isinstance(model, Model):
        raise TypeError(f"{caller}: expected a Model (from cpsdsl.load or cpsdsl.loads), not {type(model).__name__}")
    return model


def _novelty(model: Model, novelty: str | None) -> str | None:
    """`novelty` if the scenario declares it (None is the original world), else InputError."""
    from .diagnostics import InputError

    if novelty is not None and not isinstance(novelty, str):
        raise TypeError(f"novelty: expected a novelty's name or None, not {type(novelty).__name__}")
    try:
        return None if novelty is None else model.check_novelty(novelty)
    except ValueError as e:
        raise InputError(str(e)) from None


def _world_options(backend: str, rules: str | Path | None, gui: bool) -> dict[str, Any]:
    """The backend's constructor options, refusing those it does not take."""
    from .diagnostics import InputError
    from .world import BACKENDS, world_options

    _check_choice("backend", backend, BACKENDS)
    try:
        return world_options(backend, rules, gui)
    except ValueError as e:
        raise InputError(str(e)) from None


def _check_choice(what: str, value: object, known: Iterable[str]) -> None:
    """InputError for a value the CLI's choices would refuse (the rule `Options` uses)."""
    from .cps.options import choice
    from .diagnostics import InputError

    try:
        choice(what, value, known)
    except ValueError as e:
        raise InputError(str(e)) from None
