"""Lark's syntax errors in words: the one translator of both readers of user text.

The scenario language (`lang.parse`) and the PDDL reader (`pddl.read`) both parse
with lark's LALR(1) parser, so what a syntax error holds is the same for both:
where the parser stopped, what it met there (a character the lexer refused, a
token the parser refused, or the end of the text), and what it would have
accepted.  `slip` reads that once; each reader passes its own language as data
(`Language`: how its terminals read, and its hints in order, the first that has
something to say being the one shown) and words the message itself.  The
wording helpers (`accepted`, `describe_terminals`, `or_list`) are diagnostics'.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Iterable

import lark

from .diagnostics import accepted, describe_terminals, or_list


@dataclass(frozen=True)
class Slip:
    """One syntax error: where the parser stopped and what it met."""

    error: lark.exceptions.UnexpectedInput
    at_end: bool  # the text (or the item) ended too early
    offset: int | None  # in the text parsed; None at the end when lark has no position
    word: str  # what was met: a token's text or a refused character ("" at the end)
    token: Any  # the refused lark Token, None for a character or the end
    allowed: frozenset[str]  # the terminals the parser really accepts there
    expected: str | None  # `allowed` in words


@dataclass(frozen=True)
class Language:
    """What one reader says of its own syntax: data for the translator."""

    words: dict[str, str]  # terminals without a fixed spelling, as they read ("a name")
    terminals: Callable[[], dict]  # the parser's TerminalDefs by name (built lazily)
    hints: tuple[Callable[[Slip, Any], str | None], ...] = ()  # (slip, the reader's context), tried in order
    item_keywords: tuple[str, ...] = ()  # keywords that each start an item: read as one phrase when all fit

    def expected(self, allowed) -> str | None:
        """The terminals `allowed` as a message reads them: `a name, `)` or `and``."""
        if not allowed:
            return None
        words, keywords = describe_terminals(allowed, self.words, self.terminals())
        if self.item_keywords and set(self.item_keywords) <= {k.strip("`") for k in keywords}:
            keywords = {k for k in keywords if k.strip("`") not in self.item_keywords}
            words.add("a new item (`" + "`, `".join(self.item_keywords[:6]) + "`, ...)")
        return or_list(sorted(words) + sorted(keywords))

    def hint(self, slip: Slip, context: Any = None) -> str | None:
        """The first of the language's hints that says something of `slip` (`context`: what else
        the reader knows of the text there, such as the parentheses still open)."""
        return next((h for h in (hint(slip, context) for hint in self.hints) if h is not None), None)


def slip(e: lark.exceptions.UnexpectedInput, text: str, language: Language) -> Slip:
    """What lark's error `e` on `text` says, in `language`'s words."""
    token = getattr(e, "token", None)
    fallback: Iterable[str]
    if isinstance(e, lark.exceptions.UnexpectedCharacters):
        pos = e.pos_in_stream
        word, fallback = (text[pos] if pos is not None and pos < len(text) else ""), e.allowed
    else:
        word, fallback = ("" if token is None or token.type == "$END" else str(token)), getattr(e, "expected", None) or ()
    at_end = not isinstance(e, lark.exceptions.UnexpectedCharacters) and (token is None or token.type == "$END")
    allowed = frozenset(accepted(e, fallback))  # exact; lark's own sets are LALR over-approximations
    return Slip(e, at_end, e.pos_in_stream, word, None if at_end else token, allowed, language.expected(allowed))
