"""The scenario language: parse (text -> AST), check (AST -> Model).

`load` is imported on first use: the diagnostics are re-exported from the leaf
`cpsdsl.diagnostics`, and importing this package for them (or importing the PDDL
reader) must not build the checker and the scenario grammar.
"""

from ..diagnostics import Diagnostic, InputError, LangError

__all__ = ["load", "Diagnostic", "InputError", "LangError"]


def __getattr__(name: str):
    if name == "load":
        from .check import load

        return load
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
