"""Diagnostics: `file:line:col: error: message`, the source line, a caret, a hint.

A leaf module (it imports nothing of cpsdsl) because every reader of user
text reports through it: the scenario language (`lang`) and the PDDL reader
(`pddl.read`) alike, and the CLI, the bench and the runner catch its errors.
Keeping it out of `lang` means reading PDDL never loads the scenario checker.

Every stage of `lang` reports problems as `Diagnostic` values collected in a
list, so one pass reports as many errors as it can find.  `LangError` carries
them out of `load` to the CLI, which prints them and exits 1.

Both readers parse with lark's LALR(1) parser, so the wording of a lark syntax
error ("expected a name, `)` or `and`") and the nesting limit are shared here,
so a message reads the same whichever reader wrote it.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass

MAX_SHOWN_LINE = 200  # a 20,000-character line is cut around the caret
# Deepest nesting either reader accepts (parentheses; in scenarios also stacked
# prefix operators), refused before a tree is built so no recursion can
# overflow.  Real groundings use < 10 levels, hand-written IPC domains < 15.
MAX_NESTING = 64
# Errors shown with their source lines; the rest are counted ("... and 950 more").
# A file with an error on every line is almost always the wrong file or one
# early mistake: the first screenful is what a person reads.
MAX_SHOWN_ERRORS = 50


@dataclass(frozen=True)
class Diagnostic:
    file: str
    line: int
    col: int
    message: str
    expected: str | None = None
    hint: str | None = None
    severity: str = "error"

    def render(self, source: str | list[str] | None) -> str:
        """The message, the source line with a caret, expected and hint.

        `source` is the file's text or, when many diagnostics of one file
        are rendered, its lines already split (splitting once per
        diagnostic made 16,000 errors take 10 s)."""
        out = [inert(f"{self.file}:{self.line}:{self.col}: {self.severity}: {self.message}")]
        if source is not None and self.line >= 1:
            lines = source_lines(source) if isinstance(source, str) else source
            if self.line <= len(lines):
                text, caret = _excerpt(lines[self.line - 1].rstrip("\r"), self.col)
                out.append("    " + text)
                out.append("    " + " " * caret + "^")
        if self.expected:
            out.append(inert(f"  expected {self.expected}"))
        if self.hint:
            out.append(inert(f"  hint: {self.hint}"))
        return "\n".join(out)


def inert(text: str) -> str:
    """`text` as a terminal may show it: every character `str.isprintable` refuses (ESC and the
    sequences it starts, CR, BEL, bidi controls, line separators, ...) but newline and tab as an
    escape (`\\x1b`, `\\u202e`), so a file name, comment or description cannot retitle, clear or
    overwrite the screen.  Pages have their own rule (`pages`)."""
    if text.isprintable():
        return text
    return "".join(ch if ch.isprintable() or ch in "\n\t" else _escape(ch) for ch in text)


def _escape(ch: str) -> str:
    n = ord(ch)
    return f"\\x{n:02x}" if n < 0x100 else f"\\u{n:04x}" if n < 0x10000 else f"\\U{n:08x}"


def source_lines(text: str) -> list[str]:
    """Lines as the parsers count them (str.splitlines also cuts at \\f, \\x1c, ...)."""
    return text.split("\n")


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
    """Errors in the input (and any warnings beside them); `sources` maps file names to their text for carets.
    `cpsdsl check` renders one for warnings alone too."""

    def __init__(self, diagnostics: list[Diagnostic], sources: dict[str, str]):
        super().__init__(f"{len(diagnostics)} error(s)")
        self.diagnostics = sorted(diagnostics, key=lambda d: (d.file, d.line, d.col, d.message))
        self.sources = sources

    @property
    def errors(self) -> list[Diagnostic]:
        return [d for d in self.diagnostics if d.severity == "error"]

    def render(self, limit: int | None = MAX_SHOWN_ERRORS) -> str:
        """The first `limit` diagnostics in full (None: all), then a count of the rest."""
        shown = self.diagnostics if limit is None else self.diagnostics[:limit]
        lines: dict[str, list[str] | None] = {}
        for d in shown:
            if d.file not in lines:
                text = self.sources.get(d.file)
                lines[d.file] = None if text is None else source_lines(text)
        parts = [d.render(lines[d.file]) for d in shown]
        rest = self.diagnostics[len(shown):]
        if rest:
            parts.append(f"... and {_count(rest, 'more ')} not shown")
        parts.append(_count(self.diagnostics))
        return "\n".join(parts)


def _count(diagnostics: list[Diagnostic], more: str = "") -> str:
    """`3 errors`, `1 warning`, `2 errors, 1 warning` (`more`: `3 more errors`)."""
    errors = sum(d.severity == "error" for d in diagnostics)
    warnings = len(diagnostics) - errors
    counts = [(n, word) for n, word in ((errors, "error"), (warnings, "warning")) if n] or [(0, "error")]
    return ", ".join(f"{n} {more}{word}{'s' if n != 1 else ''}" for n, word in counts)


class InputError(Exception):
    """Usage or I/O trouble (missing file, a directory, not UTF-8): exit code 2."""


EXIT_INTERRUPTED, EXIT_TERMINATED = 130, 143  # 128 + SIGINT, 128 + SIGTERM, as shells report them


class Terminated(KeyboardInterrupt):
    """SIGTERM (`timeout`, `kill`, a batch system's pre-emption) ends a command as Ctrl-C
    does, so everything a run or a bench has done is saved; only the exit code differs.
    Here, not in the CLI, because the bench installs the handler for its batch too."""


def terminate(signum, frame):
    """The SIGTERM handler of a command."""
    raise Terminated()


def interrupted_exit(e: KeyboardInterrupt) -> int:
    """The exit code of a command that `e` stopped: 143 for SIGTERM, 130 for Ctrl-C."""
    return EXIT_TERMINATED if isinstance(e, Terminated) else EXIT_INTERRUPTED


def did_you_mean(name: str, candidates) -> str | None:
    """A hint naming the closest known name, if one is close enough."""
    if len(name) > 64:
        return None
    close = difflib.get_close_matches(name, sorted(set(candidates)), n=1, cutoff=0.6)
    return f"did you mean `{close[0]}`?" if close else None


# --------------------------------------------------------------------------
# Lark syntax errors in words


def accepted(e, fallback=()) -> set[str]:
    """The terminals the parser would really accept at the lark error `e`.

    The LALR tables merge look-ahead sets of states shared by several rules,
    so lark's `expected` / `allowed` can name terminals that no continuation
    accepts here; the interactive parser tries each one through its
    reductions instead.  `fallback` (lark's own set) is used if it cannot.
    """
    ip = getattr(e, "interactive_parser", None)
    if ip is not None:
        try:
            accepts = ip.accepts()
        except Exception:  # never let the nicety of a message hide the error itself
            accepts = None
        if accepts:
            return set(accepts)
    return set(fallback or ())


def spelling(terminal) -> str | None:
    """The fixed text of a lark terminal (`:action`, `(`), None for a pattern like NAME (or no terminal)."""
    from lark.lexer import PatternStr

    if terminal is None or not isinstance(terminal.pattern, PatternStr):
        return None
    return terminal.pattern.value


def describe_terminals(names, words: dict[str, str], terminals: dict) -> tuple[set[str], set[str]]:
    """How expected terminals read in a message, as (phrases, keywords).

    A terminal in `words` reads as its word ("a name"); one with a fixed
    spelling as that spelling in backticks, among the keywords if it is a
    word (`and`), else among the phrases (`:=`); any other terminal by its
    name in lower case.  `terminals` maps names to lark's TerminalDefs.
    """
    phrases: set[str] = set()
    keywords: set[str] = set()
    for n in names:
        if n in words:
            phrases.add(words[n])
            continue
        text = spelling(terminals.get(n))
        if text is None:
            phrases.add(n.lower())
        else:
            (keywords if text.isalpha() else phrases).add(f"`{text}`")
    return phrases, keywords


def or_list(items: list[str]) -> str:
    """`a`, `a or b`, `a, b or c`."""
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " or " + items[-1]
