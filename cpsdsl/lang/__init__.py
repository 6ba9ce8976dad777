"""The scenario language: parse (text -> AST), check (AST -> Model), diagnostics."""

from .check import load
from .diagnostics import Diagnostic, InputError, LangError

__all__ = ["load", "Diagnostic", "InputError", "LangError"]
