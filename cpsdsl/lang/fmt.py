"""The canonical layout of .cps and .cpsd text: `cpsdsl fmt` and the language server's formatting.

The text is parsed exactly as `parse.parse_text` parses it (the same items, cut
at the same lines), but into a concrete tree that keeps every token, and the
file is printed again from that tree, so layout never depends on how the text
happened to be spaced.  Comments are the only text the grammar ignores besides
whitespace; they are read from the stretches between two tokens and put back
next to the token they followed (a trailing comment) or preceded (a comment on
its own line).  A file with syntax errors is not formatted: its diagnostics
are returned instead.  The style is described in docs/language.md
("Formatting"); in short:

- every top-level item starts a line, and is one line, except `action`
  (its controller, spec block, `pre` and `eff` on lines of their own) and
  `novelty` (one change per line); no line is ever wrapped;
- one space between words, none inside parentheses or before a comma;
- consecutive `predicate` lines align their `:=`, consecutive `entity`
  lines their parts, and the specs of one controller their `=` and `in`;
  two spaces separate `:=` and an entity's properties;
- at most one blank line, kept only where the text had one, before an item,
  an entry of a `{ }` block or a comment; trailing comments of consecutive
  lines start in one column, two spaces after the longest line.

Printing twice gives the same text, and the printed text parses to the same
items (checked on every call: a difference is an internal error, never a
rewritten file).
"""

from __future__ import annotations

import dataclasses
import re
from dataclasses import dataclass, field
from functools import lru_cache
from importlib import resources
import lark
from lark import Token, Tree

from ..diagnostics import Diagnostic
from ..lalr import lalr
from ..model import Span
from .parse import parse_text, split_items

INDENT = "  "
_COMMENT = re.compile(r"#[^\n]*")  # the grammar's COMMENT terminal

# Per rule: tokens with no space before / after them (besides the defaults).
_NO_SPACE_BEFORE = {",", ")", "]", "}", "("}
_NO_SPACE_AFTER = {"(", "[", "{"}
_TIGHT = {
    "param": ({":"}, set()),
    "gexists": ({":"}, set()),
    "gforall": ({":"}, set()),
    "set_prop": ({"."}, {"."}),
    "scale_prop": ({"."}, {"."}),
    "set_joint_prop": ({"."}, {"."}),
    "scale_joint_prop": ({"."}, {"."}),
    "set_coord": ({"."}, {"."}),
    "set_name": ({"."}, {"."}),
    "pin_controller": ({"."}, {"."}),
    "scale_controller": ({"."}, {"."}),
    "jitter": ({"."}, {"."}),
    "sarg": ({"="}, {"="}),
    "unit": ({"/"}, {"/"}),
}
# Per rule: braces that keep a space inside them (a joint's `{ ... }` on an entity's line).
_SPACED = {"e_joint": {"{", "}"}}
# Separators after the cells of aligned lines.
_PREDICATE_SEP = "  "  # before `:=`
_ENTITY_HEAD_SEPS = (" ", " ", "  ")  # after `entity NAME`, `: TYPE` and the shape
_PROPERTY_SEP = "  "  # between an entity's properties


@lru_cache(maxsize=1)
def _tree_parser() -> lark.Lark:
    """The language's grammar, building trees that keep every token (keywords and punctuation too)."""
    text = resources.files("cpsdsl.grammar").joinpath("cps.lark").read_text(encoding="utf-8")
    return lalr(text, lexer="contextual", keep_all_tokens=True, maybe_placeholders=True)


def format_text(text: str, file: str = "<text>") -> tuple[str | None, list[Diagnostic]]:
    """The canonical text of one file, or (None, its syntax diagnostics)."""
    module, diags = parse_text(text, file)
    if diags:
        return None, diags
    out = _Printer(text).run()
    again, again_diags = parse_text(out, file)
    if again_diags or _plain(again.items) != _plain(module.items):
        raise RuntimeError(f"{file}: the formatted text does not parse to the same items; this is a bug in cpsdsl fmt")
    return out, []


def _plain(x):
    """AST values without their source positions, to compare two parses of one file."""
    if isinstance(x, Span):
        return None
    if dataclasses.is_dataclass(x):
        return (type(x).__name__,) + tuple(_plain(getattr(x, f.name)) for f in dataclasses.fields(x))
    if isinstance(x, tuple):
        return tuple(_plain(v) for v in x)
    return x


# --------------------------------------------------------------------------
# Lines, before alignment


@dataclass
class _Line:
    """One output line of code: cells (aligned with the lines of its group) and the tokens it prints."""

    indent: int
    cells: list[str]
    seps: list[str]
    toks: list[Token]
    keys: list[str] = field(default_factory=list)  # what each cell holds, for alignment
    group: str | None = None  # "predicate", "entity" or "spec": consecutive lines of one group align
    statement: bool = True  # a blank line may precede it (items, entries of a block)
    opener: bool = False  # ends with `{`: no blank line after it
    closer: bool = False  # `}`: no blank line before it; its comments are indented as the block's entries
    trailing: str | None = None

    def code(self, widths: list[int] | None = None) -> str:
        parts = []
        for i, cell in enumerate(self.cells):
            if i < len(self.cells) - 1:
                parts.append(cell.ljust(widths[i] if widths else 0) + self.seps[i])
            else:
                parts.append(cell)
        return INDENT * self.indent + "".join(parts)


@dataclass
class _Comment:
    indent: int
    text: str


@dataclass
class _Blank:
    pass


@dataclass
class _Attached:
    """The comments around one token: own-line ones before it, a trailing one after it."""

    before: list[tuple[str, bool]] = field(default_factory=list)  # (text, blank line before it)
    trailing: str | None = None
    blank_before: bool = False  # a blank line before the token itself (it starts a line)


class _Printer:
    def __init__(self, text: str):
        self.text = text
        self.trees: list[Tree] = []
        offset = 0
        for _, piece in split_items(text):
            tree = _tree_parser().parse(piece)
            for tok in tree.scan_values(lambda v: isinstance(v, Token)):
                tok.start_pos, tok.end_pos = _pos(tok) + offset, _end(tok) + offset
            self.trees.append(tree)
            offset += len(piece)
        self.tokens = [t for tree in self.trees for t in tree.scan_values(lambda v: isinstance(v, Token))]
        self.attached: dict[int, _Attached] = {}
        self.tail: list[tuple[str, bool]] = []  # comments after the last token
        self._attach_comments()

    # ---- comments and blank lines, from the stretches between tokens ------------
    def _attach_comments(self) -> None:
        prev = None
        for tok in self.tokens + [None]:
            start = len(self.text) if tok is None else _pos(tok)
            gap = self.text[_end(prev) if prev is not None else 0:start]
            own: list[tuple[str, bool]] = []
            last = 0
            for m in _COMMENT.finditer(gap):
                before = gap[last:m.start()]
                comment = m.group().rstrip()
                if prev is not None and not own and "\n" not in before:
                    self._at(prev).trailing = comment
                else:
                    own.append((comment, before.count("\n") >= 2))
                last = m.end()
            rest = gap[last:]
            if tok is None:
                self.tail = own
            else:
                a = self._at(tok)
                a.before = own
                a.blank_before = rest.count("\n") >= 2
            prev = tok

    def _at(self, tok: Token) -> _Attached:
        return self.attached.setdefault(_pos(tok), _Attached())

    # ---- the output -------------------------------------------------------------
    def run(self) -> str:
        entries: list = []
        for tree in self.trees:
            for item in tree.children:
                for line in _item_lines(item):
                    self._emit(entries, line)
        for comment, blank in self.tail:
            self._blank(entries, blank)
            entries.append(_Comment(0, comment))
        return _render(entries)

    def _emit(self, entries: list, line: _Line) -> None:
        """The line with the comments of its tokens: own-line ones (and trailing ones of
        tokens that no longer end a line) before it, the last token's trailing one after it."""
        comment_indent = line.indent + (1 if line.closer else 0)
        for i, tok in enumerate(line.toks):
            a = self.attached[_pos(tok)]
            for comment, blank in a.before:
                self._blank(entries, blank)
                entries.append(_Comment(comment_indent, comment))
            if i == 0:
                self._blank(entries, a.blank_before and line.statement)
            if a.trailing and i < len(line.toks) - 1:
                entries.append(_Comment(comment_indent, a.trailing))
        line.trailing = self.attached[_pos(line.toks[-1])].trailing
        entries.append(line)

    @staticmethod
    def _blank(entries: list, wanted: bool) -> None:
        if wanted and entries and not isinstance(entries[-1], _Blank) and not getattr(entries[-1], "opener", False):
            entries.append(_Blank())


def _pos(tok: Token) -> int:
    """Where `tok` starts in the text: lark's lexer sets it on every token it makes (its type
    allows None, for tokens made by hand)."""
    assert tok.start_pos is not None
    return tok.start_pos


def _end(tok: Token) -> int:
    assert tok.end_pos is not None
    return tok.end_pos


def _render(entries: list) -> str:
    while entries and isinstance(entries[-1], _Blank):
        entries.pop()
    widths = _column_widths(entries)
    codes = {id(e): e.code(widths.get(id(e))) for e in entries if isinstance(e, _Line)}
    out: list[str] = []
    i = 0
    while i < len(entries):
        e = entries[i]
        if isinstance(e, _Line) and e.trailing:
            run = [e]
            while i + len(run) < len(entries) and isinstance(entries[i + len(run)], _Line) and entries[i + len(run)].trailing:
                run.append(entries[i + len(run)])
            column = max(len(codes[id(r)]) for r in run) + 2
            out += [codes[id(r)].ljust(column) + (r.trailing or "") for r in run]  # each has one
            i += len(run)
            continue
        if isinstance(e, _Line):
            out.append(codes[id(e)])
        elif isinstance(e, _Comment):
            out.append(INDENT * e.indent + e.text)
        else:
            out.append("")
        i += 1
    return "\n".join(out) + "\n" if out else ""


def _column_widths(entries: list) -> dict[int, list[int]]:
    """Cell widths of each aligned line.

    A block is a run of lines of one group at one indentation (comments between
    them do not end it; a blank line or any other line does).  Within a block,
    column k lines up over each run of lines whose first k+1 cells hold the same
    kinds of thing (`mass` under `mass`, a placement under a placement): so the
    properties of a static entity line up with those of other static ones, not
    under another entity's mass.  A line's last cell is never padded."""
    widths: dict[int, list[int]] = {}
    block: list[_Line] = []

    def close():
        for line in block:
            widths[id(line)] = [0] * len(line.cells)
        for k in range(max((len(line.cells) for line in block), default=0)):
            run: list[_Line] = []
            for line in block + [None]:
                if line is not None and len(line.keys) > k and (not run or run[0].keys[:k + 1] == line.keys[:k + 1]):
                    run.append(line)
                    continue
                width = max((len(r.cells[k]) for r in run if k < len(r.cells) - 1), default=0)
                for r in run:
                    widths[id(r)][k] = width
                run = [line] if line is not None and len(line.keys) > k else []
        block.clear()

    for e in entries:
        if isinstance(e, _Comment):
            continue
        if isinstance(e, _Line) and e.group and block and (e.group, e.indent) == (block[0].group, block[0].indent):
            block.append(e)
            continue
        close()
        if isinstance(e, _Line) and e.group:
            block.append(e)
    close()
    return widths


# --------------------------------------------------------------------------
# The grammar's constructs, printed


def _kids(node: Tree) -> list:
    return [k for k in node.children if k is not None]


def _leaves(node) -> list[Token]:
    if isinstance(node, Token):
        return [node]
    return list(node.scan_values(lambda v: isinstance(v, Token)))


def _text(node) -> str:
    """A construct on one line."""
    if isinstance(node, Token):
        return str(node)
    rule = str(node.data)
    if rule in ("entity", "predicate", "continuous", "discrete"):
        cells, seps, _ = _cells(node)
        return "".join(c + s for c, s in zip(cells, seps + [""]))
    return _join(_kids(node), rule)


def _join(kids: list, rule: str = "") -> str:
    before, after = _TIGHT.get(rule, (set(), set()))
    spaced = _SPACED.get(rule, set())
    out = ""
    prev = None
    for k in kids:
        s = _text(k)
        tok = str(k) if isinstance(k, Token) else None
        if prev is not None:
            tight = (tok in _NO_SPACE_BEFORE or tok in before
                     or prev in _NO_SPACE_AFTER or prev in after) and tok not in spaced and prev not in spaced
            out += "" if tight else " "
        out += s
        prev = tok if tok is not None else ""
    return out


def _cells(node: Tree) -> tuple[list[str], list[str], list[str]]:
    """The aligned parts of a predicate, entity or controller spec: cells, the separators
    after them, and what each holds (a property's keyword, `at` for any placement)."""
    rule, kids = str(node.data), _kids(node)
    if rule == "predicate":
        return [_join(kids[:-2]), ":= " + _text(kids[-1])], [_PREDICATE_SEP], ["head", ":="]
    if rule == "entity":
        props = kids[5:]
        cells = [f"entity {kids[1]}", f": {kids[3]}", _text(kids[4]), *(_text(p) for p in props)]
        seps = list(_ENTITY_HEAD_SEPS[:len(cells) - 1]) + [_PROPERTY_SEP] * max(len(props) - 1, 0)
        keys = ["name", "type", "shape"] + [{"on": "at"}.get(str(_leaves(p)[0]), str(_leaves(p)[0])) for p in props]
        return cells, seps, keys
    # a spec: NAME = DEFAULT [UNIT] in [LO, HI]  |  NAME = DEFAULT of {A, ...}
    cut = next(i for i, k in enumerate(kids) if isinstance(k, Token) and str(k) in ("in", "of"))
    return [str(kids[0]), _join(kids[1:cut]), _join(kids[cut:])], [" ", " "], ["name", "=", str(kids[cut])]


def _line(indent: int, node, **kw) -> _Line:
    if isinstance(node, Tree) and str(node.data) in ("entity", "predicate", "continuous", "discrete"):
        cells, seps, keys = _cells(node)
        group = "spec" if str(node.data) in ("continuous", "discrete") else str(node.data)
        return _Line(indent, cells, seps, _leaves(node), keys, group=group, **kw)
    return _Line(indent, [_text(node)], [], _leaves(node), **kw)


def _item_lines(item: Tree) -> list[_Line]:
    rule = str(item.data)
    if rule == "action":
        return _action_lines(item)
    if rule == "novelty":
        kids = _kids(item)
        open_at = next(i for i, k in enumerate(kids) if isinstance(k, Token) and str(k) == "{")
        return _block(0, kids[:open_at], kids[open_at], kids[open_at + 1:-1], kids[-1])
    return [_line(0, item)]


def _action_lines(item: Tree) -> list[_Line]:
    kids = _kids(item)
    at = next(i for i, k in enumerate(kids) if isinstance(k, Tree) and str(k.data) == "controller")
    lines = [_Line(0, [_join(kids[:at])], [], [t for k in kids[:at] for t in _leaves(k)])]
    ctl = _kids(kids[at])
    open_at = next((i for i, k in enumerate(ctl) if isinstance(k, Token) and str(k) == "{"), None)
    if open_at is None:
        lines.append(_Line(1, [_join(ctl)], [], _leaves(kids[at]), statement=False))
    else:
        lines += _block(1, ctl[:open_at], ctl[open_at], ctl[open_at + 1:-1], ctl[-1], statement=False)
    for clause in kids[at + 1:]:  # pre, eff
        lines.append(_line(1, clause, statement=False))
    return lines


def _block(indent: int, head: list, open_tok: Token, entries: list, close_tok: Token, statement: bool = True) -> list[_Line]:
    """`HEAD {` ENTRY... `}`, one entry a line; an empty block stays on the head's line."""
    head_toks = [t for k in head for t in _leaves(k)]
    if not entries:
        return [_Line(indent, [_join(head) + " {}"], [], head_toks + [open_tok, close_tok], statement=statement)]
    lines = [_Line(indent, [_join(head) + " {"], [], head_toks + [open_tok], statement=statement, opener=True)]
    lines += [_line(indent + 1, e) for e in entries]
    lines.append(_Line(indent, ["}"], [], [close_tok], statement=False, closer=True))
    return lines
