"""The Python API (docs/api.md), as `cpsdsl` exports it: what each function wraps, and its types.

The functions live here rather than in `cpsdsl/__init__.py` so that their type hints resolve
(`typing.get_type_hints(cpsdsl.run)`): a hint is looked up in the globals of the function's
module, and this module imports every class its signatures name.  Those are the light
modules (the model, the world interface, the options, the run-directory reader, the diff's
report); the checker, PDDL's parser, numpy and PyBullet still load only when a function
needs them.  `import cpsdsl` itself imports this module on first use of one of its names.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable, Iterable

from .cps.options import Options, choice
from .diagnostics import InputError
from .events import Event
from .model import Model
from .pddl import ir
from .pddl.report import Report
from .rundir.read import PDDLFile
from .sim.record import Recording
from .world import BACKENDS, World, world_options
from .world import open_world as open_backend

# The agent calls it as `on_event(event)`, synchronously, with each event of cpsdsl.events (docs/api.md).
EventCallback = Callable[[Event], None]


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
    novelty = _novelty(_model(model, "open_world"), novelty)
    return open_backend(backend, model.world(novelty), **_world_options(backend, rules, gui))


def run(model: Model, novelty: str | None = None, *, options: Options | None = None, out: str | Path | None = None,
        on_event: EventCallback | None = None, backend: str = "pybullet", rules: str | Path | None = None,
        gui: bool = False, knowledge: str | Path | None = None, emit: str = "informative",
        jitter_seed: int | None = None, record: Recording | None = None) -> dict[str, Any]:
    """Run the CPS loop in the world of `novelty` (None: the original world) and return the summary.

    `out` is the run directory to write (docs/run-directory.md), None to write nothing;
    `record`: a `cpsdsl.Recording` (fps, width, height, video) films every episode and babbled
    variant into out/media/ as `cpsdsl run --record` does (pybullet or mujoco; a GIF fallback warns);
    `on_event(event)` hears the loop as it runs, an object of cpsdsl.events per event (docs/api.md);
    `knowledge`: a finished run directory to start from (`cpsdsl run --knowledge`);
    `emit`: "informative" or "all" learned actions in domain.learned.pddl (`--emit`);
    `jitter_seed` draws the scenario's declared jitter into the world (bench trials)."""
    from .cps.run import run_scenario

    _model(model, "run")
    options = Options() if options is None else options
    if not isinstance(options, Options):  # an Options checks each field as it is set
        raise TypeError(f"run: options must be a cpsdsl.Options, not {type(options).__name__}")
    _check_choice("emit", emit, ("informative", "all"))
    if record is not None:
        import warnings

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
    from .cps.run import run_campaign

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
    from .pddl import diff as pddl_diff
    from .pddl.read import PDDLError
    from .rundir.layout import domains_to_compare
    from .rundir.read import learned_meanings

    paths = (str, Path)
    if isinstance(a, paths) and (b is None or isinstance(b, paths)):
        try:
            path_a, path_b = domains_to_compare(str(a), None if b is None else str(b))
            return pddl_diff.compare(path_a, path_b, (learned_meanings(path_a.parent), learned_meanings(path_b.parent)))
        except pddl_diff.Trouble as e:
            raise InputError(str(e)) from None
        except PDDLError as e:
            raise InputError(e.render()) from None
    parsed: list[tuple[ir.DomainIR | ir.ProblemIR, str]] = []
    meanings: list[dict[str, str]] = []  # a run's file says what its learned predicates mean
    for given, label in ((a, "a"), (b, "b")):
        meanings.append(learned_meanings(Path(given.path).parent) if isinstance(given, PDDLFile) else {})
        if isinstance(given, PDDLFile):
            label = str(given.path)
            given = given.ir
        if not isinstance(given, (ir.DomainIR, ir.ProblemIR)):
            raise InputError("diff compares two paths (PDDL files or run directories) or two parsed "
                             f"domains or problems, not {type(a).__name__} and {type(b).__name__}")
        parsed.append((given, label))
    (x, label_a), (y, label_b) = parsed
    if isinstance(x, ir.DomainIR) and isinstance(y, ir.DomainIR):
        return pddl_diff.with_meanings(pddl_diff.compare_domains(x, y, label_a, label_b), x, y, *meanings)
    if isinstance(x, ir.ProblemIR) and isinstance(y, ir.ProblemIR):
        return pddl_diff.compare_problems(x, y, label_a, label_b)
    raise InputError(f"{label_a} and {label_b}: compare two domains or two problems, not one of each")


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
    if not isinstance(model, Model):
        raise TypeError(f"{caller}: expected a Model (from cpsdsl.load or cpsdsl.loads), not {type(model).__name__}")
    return model


def _novelty(model: Model, novelty: str | None) -> str | None:
    """`novelty` if the scenario declares it (None is the original world), else InputError."""
    if novelty is not None and not isinstance(novelty, str):
        raise TypeError(f"novelty: expected a novelty's name or None, not {type(novelty).__name__}")
    try:
        return None if novelty is None else model.check_novelty(novelty)
    except ValueError as e:
        raise InputError(str(e)) from None


def _world_options(backend: str, rules: str | Path | None, gui: bool) -> dict[str, Any]:
    """The backend's constructor options, refusing those it does not take."""
    _check_choice("backend", backend, BACKENDS)
    try:
        return world_options(backend, rules, gui)
    except ValueError as e:
        raise InputError(str(e)) from None


def _check_choice(what: str, value: object, known: Iterable[str]) -> None:
    """InputError for a value the CLI's choices would refuse (the rule `Options` uses)."""
    try:
        choice(what, value, known)
    except ValueError as e:
        raise InputError(str(e)) from None
