"""cpsdsl: creative problem solving by behaviour babbling, as a scenario language and tool.

The Python API (docs/api.md): `load`/`loads` a scenario, `compile` it to PDDL,
`open_world`, `run` the agent, `read_run` a run directory back, `diff` two
domains.  Each function wraps the stage the CLI uses, so a script and
`cpsdsl run` give the same files.  Everything is imported on first use (PEP 562):
`import cpsdsl` loads neither the checker, nor numpy, nor PyBullet.  The
functions live in `cpsdsl.api`, whose imports make their type hints resolve.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # what the names below are, for type checkers; at run time `__getattr__` imports them
    from .api import EventCallback, campaign, compile, diff, load, loads, open_world, run
    from .cps.options import Options
    from .diagnostics import Diagnostic, InputError, LangError
    from .model import Model
    from .pddl.report import Report
    from .events import Event
    from .rundir.read import PDDLFile, RunDir, read_run
    from .sim.record import Recording

__version__ = "0.1.0"

__all__ = ["Diagnostic", "Event", "EventCallback", "InputError", "LangError", "Model", "Options", "PDDLFile",
           "Recording", "Report", "RunDir", "campaign", "compile", "diff", "load", "loads", "open_world", "read_run",
           "run"]

# name -> the module that defines it, imported on first use
_LAZY = {
    **dict.fromkeys(["EventCallback", "campaign", "compile", "diff", "load", "loads", "open_world", "run"], "api"),
    **dict.fromkeys(["Diagnostic", "InputError", "LangError"], "diagnostics"),
    "Options": "cps.options",
    "Model": "model",
    "Report": "pddl.report",
    "Event": "events",
    **dict.fromkeys(["PDDLFile", "RunDir", "read_run"], "rundir.read"),
    "Recording": "sim.record",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        from importlib import import_module

        return getattr(import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    """The public API and the package's own attributes, not what it imported for itself (`Any`)."""
    return sorted({*__all__, "__version__", *(n for n in globals() if n.startswith("__"))})
