"""Diagnostics: `file:line:col: error: message`, the source line, a caret, a hint.

Every stage of `lang` reports problems as `Diagnostic` values collected in a
list, so one pass reports as many errors as it can find.  `LangError` carries
them out of `load` to the CLI, which prints them and exits 1.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass

MAX_SHOWN_LINE = 200  # a 20,000-character line is cut around the caret


@dataclass(frozen=True)
class Diagnostic:
    file: str
    line: int
    col: int
    message: str
    expected: str | None = None
    hint: str | None = None
    severity: str = "error"

    def render(self, source: str | None) -> str:
        out = [f"{self.file}:{self.line}:{self.col}: {self.severity}: {self.message}"]
        if source is not None and self.line >= 1:
            lines = source.split("\n")  # as the parser counts lines (splitlines also cuts at \f, \x1c, ...)
            if self.line <= len(lines):
                text, caret = _excerpt(lines[self.line - 1].rstrip("\r"), self.col)
                out.append("    " + text)
                out.append("    " + " " * caret + "^")
        if self.expected:
            out.append(f"  expected {self.expected}")
        if self.hint:
            out.append(f"  hint: {self.hint}")
        return "\n".join(out)


def _excerpt(line: str, col: int) -> tuple[str, int]:
    """The line, tabs expanded and cut to a window around the caret."""
    line = "".join(ch if ch.isprintable() else " " for ch in line)  # tabs, NULs: one column each, shown as spaces
    caret = max(col - 1, 0)
    if len(line) <= MAX_SHOWN_LINE:
        return line, caret
    start = max(0, caret - MAX_SHOWN_LINE // 2)
    piece = line[start : start + MAX_SHOWN_LINE]
    prefix = "..." if start else ""
    return prefix + piece + "...", caret - start + len(prefix)


class LangError(Exception):
    """Errors in the input; `sources` maps file names to their text for carets."""

    def __init__(self, diagnostics: list[Diagnostic], sources: dict[str, str]):
        super().__init__(f"{len(diagnostics)} error(s)")
        self.diagnostics = sorted(diagnostics, key=lambda d: (d.file, d.line, d.col, d.message))
        self.sources = sources

    def render(self) -> str:
        parts = [d.render(self.sources.get(d.file)) for d in self.diagnostics]
        n = len(self.diagnostics)
        parts.append(f"{n} error{'s' if n != 1 else ''}")
        return "\n".join(parts)


class InputError(Exception):
    """Usage or I/O trouble (missing file, a directory, not UTF-8): exit code 2."""


def did_you_mean(name: str, candidates) -> str | None:
    """A hint naming the closest known name, if one is close enough."""
    if len(name) > 64:
        return None
    close = difflib.get_close_matches(name, sorted(set(candidates)), n=1, cutoff=0.6)
    return f"did you mean `{close[0]}`?" if close else None
