"""AST -> Model: resolve names and `use` imports, check everything, collect diagnostics.

One pass over all modules reports as many problems as it can find (unknown
and duplicate names, arities, types, bounds, units, novelty targets, import
cycles); a `Model` is built only when there are none.  Nothing in user text
is ever evaluated as Python: groundings become `model` data, interpreted by
`cpsdsl.ground`.

The check runs as `PHASES`, in order, over one shared `Checker` (the names
each phase resolves are what later phases look up):

  loader      files, `use`, and what each file is (headers; only a scenario has a world)
  types       the type tree; predicate names
  world       locations and regions; entities
  groundings  what each predicate means
  actions     actions and their controllers
  world       robot, table, init and goal
  novelties   novelties and jitter
  groundings  what one observation costs to evaluate, in every world
  layout      where the bodies stand, against the table and the arm, in every world
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from ... import model as m
from ...diagnostics import Diagnostic, LangError
from .. import ast
from . import actions, groundings, layout, novelties, types, world
from .context import Checker
from .loader import MODULE_SUFFIX, Loaded, check_modules, library, load_modules, read_source, search_dirs

PHASES = (
    check_modules,
    types.check_types,
    types.declare_predicates,
    world.check_places,  # the world before groundings: they may name entities, locations and regions
    world.check_entities,
    groundings.check_groundings,
    actions.check_actions,
    world.check_problem,
    novelties.check_novelties,
    groundings.check_evaluation_cost,  # these last: they need the whole model, every novelty's world included
    layout.check_layout,
)

__all__ = ["PHASES", "Checker", "Loaded", "MODULE_SUFFIX", "analyse", "check", "check_loaded", "library", "load", "load_modules", "read_source", "search_dirs"]


def check(modules: list[ast.Module], main_file: str, broken: frozenset[str] | set[str] = frozenset(),
          asset_dirs: list[Path] | None = None) -> tuple[m.Model | None, list[Diagnostic]]:
    """Run the phases over parsed modules (dependencies first, the main file last).

    Returns the Model (None if an error was reported) and the diagnostics, errors
    and warnings; `broken` names files with syntax errors, where a missing item may
    be one that did not parse; `asset_dirs`, where asset files are looked for (by
    default as for a scenario at `main_file` that uses nothing)."""
    ck = Checker(modules, main_file, broken, asset_dirs)
    for phase in PHASES:
        phase(ck)
    return (None if ck.diags else ck.model()), ck.diags + ck.warnings


def check_loaded(loaded: Loaded, main_file: str) -> tuple[m.Model | None, list[Diagnostic]]:
    """The phases over loaded modules: the Model (None on errors) and every diagnostic, the
    loader's first.  Without a module it uses, every type, predicate and action of that module
    would be reported unknown: the missing module is the one error, and the check stops there."""
    if loaded.missing:
        return None, list(loaded.diags)
    model, diags = check(loaded.modules, main_file, loaded.broken, loaded.asset_dirs)
    return model, loaded.diags + diags


def load(path: str | Path, extra_path: tuple[str, ...] = (), text: str | None = None) -> m.Model:
    """The checked Model of a scenario (or a domain module); LangError on errors (warnings
    are `cpsdsl check`'s: see `analyse`).

    With `text`, that is the file's content and `path` names it (see `load_modules`)."""
    model, report = analyse(path, extra_path, text)
    if model is None:
        raise report
    return model


def analyse(path: str | Path, extra_path: tuple[str, ...] = (), text: str | None = None) -> tuple[m.Model | None, LangError]:
    """The Model (None on errors) and every diagnostic of a file, warnings included, as a
    LangError to render (raised by `load` when it holds errors)."""
    path = Path(path)
    loaded = load_modules(path, extra_path, text)
    model, diags = check_loaded(loaded, str(path))
    report = LangError(diags, loaded.sources)
    if report.errors or model is None:
        return None, report
    return replace(model, text=loaded.sources[str(path)]), report  # the text: a run directory keeps it
