"""Source text -> AST, with located, worded syntax errors.

The grammar (`grammar/cps.lark`, shipped as `cpsdsl.grammar`) is LALR(1), so
parsing is linear time and cannot hang.  To report several syntax errors in
one pass, the text is cut into top-level items (a keyword at the start of a
line, outside braces) and each piece is parsed on its own, its lexer's line counter
starting at the item's first line.  Deep nesting is refused before it can exhaust Python's
recursion, with a diagnostic rather than a traceback.
"""

from __future__ import annotations

import math
import re
from functools import lru_cache
from importlib import resources

import lark
from lark import Transformer, v_args

from .. import syntax
from ..diagnostics import MAX_NESTING, Diagnostic
from ..lalr import lalr
from ..model import Span
from . import ast

MAX_NAME = 128  # characters

TOP_KEYWORDS = (
    "domain", "scenario", "use", "type", "predicate", "action", "robot", "table",
    "location", "region", "entity", "init", "goal", "novelty", "jitter",
)
_ITEM_START = re.compile(r"^(" + "|".join(TOP_KEYWORDS) + r")\b")

# How expected terminals read in an error message.
_WORDS = {
    "NAME": "a name",
    "SIGNED_NUMBER": "a number",
    "STRING": 'a quoted description ("...")',
    "COMPOP": "a comparison (`<`, `<=`, `>`, `>=`)",
    "UNIT_WORD": "a unit",
    "VALUE_UNIT": "a unit",
    "$END": "the end of the file",
}


@lru_cache(maxsize=1)
def parser() -> lark.Lark:
    text = resources.files("cpsdsl.grammar").joinpath("cps.lark").read_text(encoding="utf-8")
    return lalr(text, lexer="contextual", propagate_positions=True, maybe_placeholders=True)


def parse_text(text: str, file: str) -> tuple[ast.Module, list[Diagnostic]]:
    """Parse one file's text; returns the items that parsed and the diagnostics."""
    diags: list[Diagnostic] = []
    items: list = []
    pieces = split_items(text)
    for i, (start_line, chunk) in enumerate(pieces):
        try:
            parsed = _item(chunk, start_line, file)
        except _Failed as f:
            diags.append(_syntax_diagnostic(f.error, f.text, file, pieces[i + 1] if i + 1 < len(pieces) else None))
            continue
        if isinstance(parsed, Diagnostic):
            diags.append(parsed)
        else:
            items.extend(parsed)
    return ast.Module(file, tuple(items)), diags


@lru_cache(maxsize=4096)
def _item(chunk: str, start_line: int, file: str) -> tuple | Diagnostic:
    """One top-level item's AST nodes, or the diagnostic that refuses it; `_Failed` on a syntax error.

    Memoised (the nodes are frozen): a file is loaded again and again with most of its items
    unchanged (every scenario that uses `kitchen` parses kitchen.cpsd; an editor's buffer, a
    checker run on each keystroke), and an item's nodes depend only on its text, first line and
    file.  A syntax error is not remembered (lru_cache keeps no exception): its diagnostic looks
    at the item after it."""
    too_deep = _nesting_error(chunk, start_line, file)
    if too_deep:
        return too_deep
    tree, _ = _parse_at(chunk, start_line)
    try:
        return tuple(ToAst(file).transform(tree).children)
    except RecursionError:
        return Diagnostic(file, start_line, 1, "this item is nested too deeply",
                          hint=f"cpsdsl accepts at most {MAX_NESTING} levels of nesting")
    except lark.exceptions.VisitError as e:
        if isinstance(e.orig_exc, _Refused):
            return e.orig_exc.diagnostic
        raise


class _Failed(Exception):
    def __init__(self, error: lark.exceptions.UnexpectedInput, text: str):
        self.error, self.text = error, text


def _parse_at(chunk: str, start_line: int):
    """Parse one item's text as if it began on line `start_line`.

    The lexer's line counter starts there, so spans are the file's own without
    padding the text with newlines (which made a file of n items cost O(n^2)).
    Returns the tree and the text the positions refer to; `_Failed` on a syntax error.
    """
    text = chunk
    try:
        ip = parser().parse_interactive(chunk)
        ip.lexer_thread.state.line_ctr.line = start_line
        run = ip.resume_parse
    except AttributeError:  # a lark without these internals: pad instead
        text = "\n" * (start_line - 1) + chunk
        run = lambda: parser().parse(text)  # noqa: E731
    try:
        return run(), text
    except lark.exceptions.UnexpectedInput as e:
        raise _Failed(e, text) from None


def split_items(text: str) -> list[tuple[int, str]]:
    """Cut the text into top-level items: (first line number, text) pieces."""
    pieces: list[tuple[int, list[str]]] = []
    depth = 0
    for n, line in enumerate(text.splitlines(keepends=True), start=1):
        if depth <= 0 and _ITEM_START.match(line) or not pieces:
            pieces.append((n, []))
        pieces[-1][1].append(line)
        depth += _brace_balance(line)
    return [(n, "".join(lines)) for n, lines in pieces]


def _brace_balance(line: str) -> int:
    code = _strip_comment(line)
    return code.count("{") - code.count("}")


def _strip_comment(line: str) -> str:
    """The line without its `#` comment (a `#` inside a quoted string is kept)."""
    in_str = False
    for i, ch in enumerate(line):
        if ch == '"':
            in_str = not in_str
        elif ch == "#" and not in_str:
            return line[:i]
    return line


_STRING = re.compile(r'"[^"\n]*"')
_NEST_TOKEN = re.compile(r"\(|\)|\b(?:not|latched|exists|forall)\b|[a-z_][a-z0-9_]*")


def _nesting_error(chunk: str, start_line: int, file: str) -> Diagnostic | None:
    """Refuse more than MAX_NESTING open parentheses plus stacked prefix operators."""
    parens = chain = 0
    for n, line in enumerate(chunk.splitlines(), start=start_line):
        code = _STRING.sub(lambda s: " " * len(s.group()), _strip_comment(line))  # a description is not nesting
        for m in _NEST_TOKEN.finditer(code):
            tok = m.group()
            if tok == "(":
                parens += 1
            elif tok == ")":
                parens = max(parens - 1, 0)
                chain = 0
            elif tok in ("not", "latched", "exists", "forall"):
                chain += 1
            else:
                continue
            if parens + chain > MAX_NESTING:
                return Diagnostic(file, n, m.start() + 1, "this item is nested too deeply",
                                  hint=f"cpsdsl accepts at most {MAX_NESTING} levels of parentheses and operators")
    return None


def _syntax_diagnostic(e: lark.exceptions.UnexpectedInput, text: str, file: str, next_piece=None) -> Diagnostic:
    """The diagnostic of one item's syntax error; `next_piece` is the item after it, if any."""
    slip = syntax.slip(e, text, _language())
    line, col = getattr(e, "line", 1) or 1, getattr(e, "column", 1) or 1
    if isinstance(e, lark.exceptions.UnexpectedCharacters):
        ch = slip.word
        what = f"character `{ch}`" if ch.isprintable() else f"character {ch!r}"
        return Diagnostic(file, line, col, f"unexpected {what}", expected=slip.expected, hint=_language().hint(slip))
    token = slip.token
    if slip.at_end:
        # point just after the last token of the item (the $END token borrows its position)
        end = getattr(e, "token", None)
        if end is not None:
            line, col = end.end_line or end.line or line, end.end_column or end.column or col
        if next_piece is None:
            return Diagnostic(file, line, col, "unexpected end of file", expected=slip.expected,
                              hint="the last item is incomplete")
        n, piece = next_piece
        keyword = piece.split(None, 1)[0] if piece.split() else ""
        return Diagnostic(file, line, col, "this item is incomplete", expected=slip.expected,
                          hint=f"line {n} starts a new item (`{keyword}`)")
    value = slip.word
    shown = value if len(value) <= 40 else value[:40] + "..."
    return Diagnostic(file, token.line, token.column, f"unexpected `{shown}`", expected=slip.expected,
                      hint=_language().hint(slip))


# The scenario language's hints, in the order they are tried (`syntax.Language.hints`).

def _grounding_operator(s: syntax.Slip, _) -> str | None:
    if s.token is not None and (s.token.type == "EQUAL" and "__ANON_0" in s.allowed or s.word == "=" and _literal(":=") in s.allowed):
        return "a predicate's grounding is introduced with `:=`"
    return None


def _or_in_conjunction(s: syntax.Slip, _) -> str | None:
    if s.token is not None and s.word == "or" and _literal("and") in s.allowed:
        return "a goal, `pre` or `eff` is a conjunction: join its literals with `and` (`or` is for groundings)"
    return None


def _upper_case(s: syntax.Slip, _) -> str | None:
    return "names are written in lower case (PDDL is case-insensitive)" if s.word[:1].isupper() else None


def _binary(s: syntax.Slip, _) -> str | None:
    if s.token is None and not s.at_end and (s.word == "\x00" or not s.word.isprintable()):
        return "this does not look like a cpsdsl text file"
    return None


def _new_item(s: syntax.Slip, _) -> str | None:
    if s.token is not None and s.token.type == "NAME" and s.word in TOP_KEYWORDS:
        return f"`{s.word}` starts a new item here; is the item before it complete?"
    return None


def _keyword_as_name(s: syntax.Slip, _) -> str | None:
    if s.token is not None and "NAME" in s.allowed and s.token.type != "NAME" and s.word.isalpha():
        return f"`{s.word}` is a keyword and cannot be used as a name here"
    return None


@lru_cache(maxsize=1)
def _language() -> syntax.Language:
    return syntax.Language(_WORDS, lambda: {t.name: t for t in parser().terminals},
                           (_grounding_operator, _or_in_conjunction, _upper_case, _binary, _new_item, _keyword_as_name),
                           TOP_KEYWORDS)


def _literal(s: str) -> str:
    for t in parser().terminals:
        if getattr(t.pattern, "value", None) == s:
            return t.name
    return s


class _Refused(Exception):
    """A token the grammar accepts but the language does not (an over-long name, an infinite number)."""

    def __init__(self, diagnostic: Diagnostic):
        self.diagnostic = diagnostic


def _span(file: str, meta) -> Span:
    return Span(file, getattr(meta, "line", 1), getattr(meta, "column", 1))


class ToAst(Transformer):
    """Parse tree -> `ast` dataclasses.

    Names carry their token's span; nodes introduced by a keyword the grammar
    filters out (`not`, `latched`, `exists`, entity properties) take lark's meta.
    """

    def __init__(self, file: str):
        super().__init__()
        self.file = file

    def NAME(self, tok):
        if len(tok) > MAX_NAME:
            raise _Refused(Diagnostic(self.file, tok.line, tok.column, f"name is {len(tok)} characters long",
                                          hint=f"names may have at most {MAX_NAME} characters"))
        return ast.Name(str(tok), Span(self.file, tok.line, tok.column))

    def UNIT_WORD(self, tok):
        return ast.Name(str(tok)[:MAX_NAME], Span(self.file, tok.line, tok.column))

    VALUE_UNIT = UNIT_WORD

    def number(self, c):
        value = float(c[0])
        if not math.isfinite(value):
            shown = str(c[0]) if len(c[0]) <= 40 else str(c[0])[:40] + "..."
            raise _Refused(Diagnostic(self.file, c[0].line, c[0].column, f"number `{shown}` is too large",
                                      hint="numbers must be finite (at most about 1.8e308)"))
        return ast.Number(value, Span(self.file, c[0].line, c[0].column))

    # ---- headers and types
    def domain_decl(self, c):
        return ast.Header("domain", c[0])

    def scenario_decl(self, c):
        return ast.Header("scenario", c[0])

    def use(self, c):
        return ast.Use(c[0])

    def type_decl(self, c):
        return ast.TypeDecl(c[0], c[1] if len(c) > 1 else None)

    # ---- predicates and groundings
    def param(self, c):
        return ast.ParamA(c[0], c[1])

    def params(self, c):
        return tuple(c)

    def predicate(self, c):
        return ast.PredicateDecl(c[0], c[1] or (), c[2])

    def gargs(self, c):
        return tuple(c)

    def gcall(self, c):
        return ast.GCallA(c[0], c[1] or ())

    def gcompare(self, c):
        return ast.GCompareA(ast.GCallA(c[0], c[1] or ()), str(c[2]), c[3])

    def gand(self, c):
        return c[0] if len(c) == 1 else ast.GAndA(tuple(c))

    def gor(self, c):
        return c[0] if len(c) == 1 else ast.GOrA(tuple(c))

    @v_args(meta=True)
    def gtrue(self, meta, c):
        return ast.GConstA(True, _span(self.file, meta))

    @v_args(meta=True)
    def gfalse(self, meta, c):
        return ast.GConstA(False, _span(self.file, meta))

    @v_args(meta=True)
    def gnot(self, meta, c):
        return ast.GNotA(c[0], _span(self.file, meta))

    @v_args(meta=True)
    def glatched(self, meta, c):
        return ast.GLatchedA(c[0], _span(self.file, meta))

    @v_args(meta=True)
    def gexists(self, meta, c):
        return ast.GQuantA("exists", ast.ParamA(c[0], c[1]), c[2], _span(self.file, meta))

    @v_args(meta=True)
    def gforall(self, meta, c):
        return ast.GQuantA("forall", ast.ParamA(c[0], c[1]), c[2], _span(self.file, meta))

    # ---- actions and controllers
    def role(self, c):
        return (c[0], c[1])

    def roles(self, c):
        return tuple(c)

    def unit(self, c):
        if len(c) == 1:
            return c[0]
        return ast.Name(f"{c[0].value}/{c[1].value}", c[0].span)

    def continuous(self, c):
        return ast.PSpecA(c[0], "continuous", c[1], lower=c[3], upper=c[4], unit=c[2])

    def discrete(self, c):
        return ast.PSpecA(c[0], "discrete", c[1], choices=tuple(c[2:]))

    def controller(self, c):
        specs = tuple(x for x in c[2:] if x is not None)
        return ast.ControllerA(c[0], c[1] or (), specs)

    def names(self, c):
        return tuple(c)

    def atom(self, c):
        return ast.LiteralA(c[0], c[1] or (), True)

    def negated(self, c):
        return ast.LiteralA(c[0].predicate, c[0].args, False)

    def literals(self, c):
        return tuple(c)

    def pre(self, c):
        return c[0]

    def eff(self, c):
        return c[0]

    def action(self, c):
        return ast.ActionDecl(c[0], c[1] or (), c[2], c[3] or (), c[4] or ())

    # ---- the world
    def coord(self, c):
        return tuple(c)

    def robot(self, c):
        return ast.RobotA(c[0], c[1])

    def table(self, c):
        return ast.TableA(tuple(c))

    @v_args(meta=True)
    def t_at(self, meta, c):
        return ("at", c[0], _span(self.file, meta))

    @v_args(meta=True)
    def t_size(self, meta, c):
        return ("size", c[0], _span(self.file, meta))

    @v_args(meta=True)
    def t_height(self, meta, c):
        return ("height", (c[0],), _span(self.file, meta))

    @v_args(meta=True)
    def t_friction(self, meta, c):
        return ("friction", (c[0],), _span(self.file, meta))

    def location(self, c):
        return ast.LocationA(c[0], c[1], c[0].span)

    def region(self, c):
        return ast.RegionA(c[0], c[1], c[2], c[0].span, c[3])

    def sarg(self, c):
        return (c[0], c[1])

    def sargs(self, c):
        return tuple(c)

    def shape(self, c):
        return ast.ShapeA(c[0], c[1] or ())

    def file_shape(self, c):
        file = ast.Name(str(c[1])[1:-1], Span(self.file, c[1].line, c[1].column + 1))
        return ast.ShapeA(c[0], c[2] or (), file)

    def entity(self, c):
        return ast.EntityDecl(c[0], c[1], c[2], tuple(c[3:]))

    def _prop(self, key, meta, c):
        return ast.EntityProp(key, c[0] if c else None, _span(self.file, meta))

    @v_args(meta=True)
    def e_mass(self, meta, c):
        return self._prop("mass", meta, c)

    @v_args(meta=True)
    def e_friction(self, meta, c):
        return self._prop("friction", meta, c)

    @v_args(meta=True)
    def e_restitution(self, meta, c):
        return self._prop("restitution", meta, c)

    @v_args(meta=True)
    def e_color_name(self, meta, c):
        return self._prop("color_name", meta, c)

    @v_args(meta=True)
    def e_color_rgb(self, meta, c):
        return self._prop("color_rgb", meta, c)

    @v_args(meta=True)
    def e_static(self, meta, c):
        return self._prop("static", meta, c)

    @v_args(meta=True)
    def e_yaw(self, meta, c):
        return ast.EntityProp("yaw", c[0], _span(self.file, meta), c[1])

    @v_args(meta=True)
    def e_at_location(self, meta, c):
        return self._prop("at_location", meta, c)

    @v_args(meta=True)
    def e_at_xy(self, meta, c):
        return self._prop("at_xy", meta, c)

    @v_args(meta=True)
    def e_on(self, meta, c):
        return self._prop("on", meta, c)

    @v_args(meta=True)
    def e_joint(self, meta, c):
        return ast.EntityProp("joint", ast.JointA(c[0], tuple(c[1:])), _span(self.file, meta))

    def _joint_prop(self, key, meta, values, unit=None):
        return ast.JointProp(key, tuple(values), unit, _span(self.file, meta))

    @v_args(meta=True)
    def j_revolute(self, meta, c):
        return self._joint_prop("revolute", meta, ())

    @v_args(meta=True)
    def j_prismatic(self, meta, c):
        return self._joint_prop("prismatic", meta, ())

    @v_args(meta=True)
    def j_axis(self, meta, c):
        return self._joint_prop("axis", meta, c)

    @v_args(meta=True)
    def j_limits(self, meta, c):
        return self._joint_prop("limits", meta, c[:2], c[2])

    @v_args(meta=True)
    def j_friction(self, meta, c):
        return self._joint_prop("friction", meta, c[:1], c[1])

    @v_args(meta=True)
    def j_damping(self, meta, c):
        return self._joint_prop("damping", meta, c[:1], c[1])

    @v_args(meta=True)
    def j_spring(self, meta, c):
        return self._joint_prop("spring", meta, c[:1], c[1])

    @v_args(meta=True)
    def j_detent(self, meta, c):
        return self._joint_prop("detent", meta, c[:1], c[1])

    # ---- the problem
    def init(self, c):
        return ast.InitDecl(tuple(c))

    def goal(self, c):
        return ast.GoalDecl(c[0])

    # ---- novelties and jitter
    @v_args(meta=True)
    def table_word(self, meta, c):
        return ast.Name("table", _span(self.file, meta))

    @v_args(meta=True)
    def robot_word(self, meta, c):
        return ast.Name("robot", _span(self.file, meta))

    def set_prop(self, c):
        return ast.SetPropA(c[0], c[1], c[2], False, c[3])

    def set_coord(self, c):
        return ast.SetPropA(c[0], c[1], c[2], False)

    def set_name(self, c):
        return ast.SetPropA(c[0], c[1], c[2], False)

    def scale_prop(self, c):
        return ast.SetPropA(c[0], c[1], c[2], True)

    def set_joint_prop(self, c):
        return ast.SetPropA(c[0], c[2], c[3], False, joint=c[1])

    def scale_joint_prop(self, c):
        return ast.SetPropA(c[0], c[2], c[3], True, joint=c[1])

    def add_entity(self, c):
        return ast.AddEntityA(c[0])

    def remove_entity(self, c):
        return ast.RemoveEntityA(c[0])

    def redefine(self, c):
        return ast.RedefineA(c[0], c[1] or (), c[2])

    def pin_controller(self, c):
        return ast.ControllerChangeA(c[0], c[1], c[2], False, c[3])

    def scale_controller(self, c):
        return ast.ControllerChangeA(c[0], c[1], c[2], True)

    def novelty(self, c):
        return ast.NoveltyDecl(c[0], str(c[1])[1:-1], tuple(c[2:]))

    def jitter(self, c):
        return ast.JitterDecl(c[0], c[1], c[2], c[3] is not None)
