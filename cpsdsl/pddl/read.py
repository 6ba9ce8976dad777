"""PDDL text written by anyone -> `DomainIR` / `ProblemIR`, with located errors.

Why our own lark grammar (`pddl.lark`) and not the `pddl` package: `pddl` is
strict about requirements and formatting, keeps no source positions, and
reports problems as bare exceptions, while `cpsdsl diff` and `fmt-pddl` must
read what people actually write and point at `file:line:col` with a message
in words and a hint.  The grammar is LALR(1), so parsing is linear and cannot
hang; nesting deeper than `MAX_NESTING` is refused before any tree is built,
so no recursion can overflow.  Names are lower-cased (PDDL is case-
insensitive), comments are dropped except the comment block directly above
`(define` and above each `(:action` (provenance), which is kept on the IR.

Beyond syntax the reader checks what a typo usually breaks: undeclared types,
predicates, constants and functions, names declared twice, type cycles,
unknown requirements, wrong arities, and variables used outside the
parameters or quantifiers that bind them; and it refuses what no planner can
take: negative action costs and numbers no float holds exactly.  Messages
show unprintable characters escaped (`\\x00`), never raw.
"""

from __future__ import annotations

import bisect
import re
from dataclasses import dataclass
from decimal import Decimal
from functools import lru_cache
from pathlib import Path

import lark
from lark import Token, Transformer, v_args

from ..io import NotReadable, read_input
from ..lalr import lalr
from .. import syntax
from ..diagnostics import MAX_NESTING, Diagnostic, did_you_mean, spelling
from . import ir, validate

GRAMMAR = Path(__file__).with_name("pddl.lark")
ROOT = "object"

# How terminals without a fixed spelling read in "expected ..." lists.
_WORDS = {
    "NAME": "a name",
    "VARIABLE": "a variable such as ?x",
    "NUMBER": "a number",
    "REQUIREMENT": "a requirement such as :typing",
    "OPTIMIZATION": "`minimize` or `maximize`",
    "MOP": "`+`, `*` or `/`",
    "$END": "the end of the file",
}

# The keywords a misspelt predicate may have meant.
_KEYWORDS = ["and", "or", "not", "imply", "exists", "forall", "when", "increase"]
# A term that is neither a parameter nor a constant (`validate`'s kinds).
_UNBOUND_NAME = ("unbound-name", "unbound-name-like-parameter")

# Constructs outside the subset, and why they are refused.
_UNSUPPORTED = {
    ":derived": "derived predicates",
    ":durative-action": "durative actions (temporal planning)",
    ":constraints": "trajectory constraints",
    **dict.fromkeys(("decrease", "assign", "scale-up", "scale-down"), "numeric effects other than `increase`"),
    **dict.fromkeys(("<", ">", "<=", ">="), "numeric conditions"),
}
SUBSET = "cpsdsl reads STRIPS with typing, negative and disjunctive preconditions, equality, quantifiers, conditional effects, constants and action costs"

# Every requirement of PDDL 3.1, with PDDL+'s `:time` and FOND's `:non-deterministic`: a
# domain may declare any of them (what it then uses is checked construct by construct).
REQUIREMENTS = (
    ":strips", ":typing", ":negative-preconditions", ":disjunctive-preconditions", ":equality",
    ":existential-preconditions", ":universal-preconditions", ":quantified-preconditions",
    ":conditional-effects", ":fluents", ":numeric-fluents", ":object-fluents", ":adl",
    ":durative-actions", ":duration-inequalities", ":continuous-effects", ":derived-predicates",
    ":timed-initial-literals", ":preferences", ":constraints", ":action-costs", ":time",
    ":non-deterministic",
)

# The largest magnitude of a number read: every integer up to 2^53 is exactly a float, so
# it prints back as the same digits; beyond, digits would change silently (and a 330-digit
# number would become `inf`, which is not PDDL).
MAX_NUMBER = 2**53


class PDDLError(Exception):
    """Malformed PDDL: one located `Diagnostic` (file, line, col, message, hint)."""

    def __init__(self, diagnostic: Diagnostic, source: str | None):
        super().__init__(diagnostic.message)
        self.diagnostic = diagnostic
        self.source = source

    def render(self) -> str:
        return self.diagnostic.render(self.source)


@lru_cache(maxsize=1)
def parser() -> lark.Lark:
    return lalr(GRAMMAR.read_text(encoding="utf-8"), lexer="contextual", propagate_positions=True)


# The largest PDDL text read (docs/diff.md, "Limits").  Reading costs about
# 4.5 s and 100 MB per MB of text (lark's tree); a learned domain is a few KB
# and 10,000 actions are 1.5 MB, while a 50 MB file took minutes and 3.7 GB.
MAX_PDDL_BYTES = 8 * 2**20


def read_file(path: str | Path) -> ir.DomainIR | ir.ProblemIR:
    """Read a PDDL file; PDDLError if it is malformed, not UTF-8 or too large, OSError if unreadable."""
    path = Path(path)
    try:
        data = read_input(path, MAX_PDDL_BYTES)
    except NotReadable as e:
        if e.size is None:
            raise
        _check_size(e.size, str(path))
    try:
        text = data.decode("utf-8-sig")  # a byte-order mark, as some editors write, is dropped
    except UnicodeDecodeError as e:
        line = data.count(b"\n", 0, e.start) + 1
        col = e.start - (data.rfind(b"\n", 0, e.start) + 1) + 1
        raise PDDLError(Diagnostic(str(path), line, col, "the file is not UTF-8 text", hint="PDDL files are plain text"), None) from None
    return read_text(text, str(path))


def _check_size(size: int, file: str) -> None:
    if size > MAX_PDDL_BYTES:
        raise PDDLError(Diagnostic(file, 1, 1, f"the file is {size / 2**20:.1f} MiB, more than the "
                                               f"{MAX_PDDL_BYTES / 2**20:g} MiB cpsdsl reads",
                                   hint="a domain cpsdsl learns is a few KB; is this the right file?"), None)


def read_text(text: str, file: str = "<string>") -> ir.DomainIR | ir.ProblemIR:
    """Parse one domain or problem definition."""
    _check_size(len(text), file)
    src = _Source(text, file)
    src.check_nesting()
    try:
        tree = parser().parse(text.translate(_ASCII_LOWER))
    except lark.exceptions.UnexpectedInput as e:
        raise src.syntax_error(e) from None
    try:
        return _ToIR(src).transform(tree)
    except lark.exceptions.VisitError as e:  # lark wraps what the callbacks raise
        raise e.orig_exc from None


# --------------------------------------------------------------------------
# Positions, comments and syntax errors


# PDDL is case-insensitive: names are read lower-cased.  Only ASCII letters
# are folded so offsets stay those of the original text (and its comments).
_ASCII_LOWER = str.maketrans("ABCDEFGHIJKLMNOPQRSTUVWXYZ", "abcdefghijklmnopqrstuvwxyz")
_PAREN_OR_COMMENT = re.compile(r";[^\n]*|[()]")
_LINE_COMMENT = re.compile(r"^[ \t]*;+[ \t]?(.*)$", re.M)  # no lazy `.*?` before `\s*$`: quadratic
_WORD = re.compile(r"[^\s()]+|.", re.S)
_HEAD = re.compile(r"\(\s*([^\s()]+)")  # the operator or keyword of a parenthesised form


def _printable(text: str | None) -> str | None:
    return None if text is None else printable(text)


class _Source:
    """The text being read, with what error messages and comments need from it."""

    def __init__(self, text: str, file: str):
        self.text, self.file = text, file
        self._line_starts = [0] + [m.end() for m in re.finditer("\n", text)]
        self._comments = {self.line_of(m.start()): m.group(1).rstrip() for m in _LINE_COMMENT.finditer(text)}

    def line_of(self, offset: int) -> int:
        return bisect.bisect_right(self._line_starts, offset)

    def where(self, offset: int) -> tuple[int, int]:
        line = self.line_of(offset)
        return line, offset - self._line_starts[line - 1] + 1

    def error(self, offset: int, message: str, hint: str | None = None, expected: str | None = None) -> PDDLError:
        line, col = self.where(offset)
        return PDDLError(Diagnostic(self.file, line, col, printable(message), expected=_printable(expected),
                                    hint=_printable(hint)), self.text)

    def comments_above(self, line: int) -> tuple[str, ...]:
        """The block of whole-line comments ending on the line just above `line`."""
        out = []
        while line - 1 in self._comments:
            line -= 1
            out.append(self._comments[line])
        return tuple(reversed(out))

    def open_parens(self, upto: int) -> tuple[list[int], int | None]:
        """Offsets of the `(` still open at `upto`, and where the stack last became empty."""
        stack: list[int] = []
        closed_at = None
        for m in _PAREN_OR_COMMENT.finditer(self.text, 0, upto):
            if m.group() == "(":
                stack.append(m.start())
            elif m.group() == ")" and stack:
                stack.pop()
                if not stack:
                    closed_at = m.start()
        return stack, closed_at

    def check_nesting(self) -> None:
        depth = 0
        for m in _PAREN_OR_COMMENT.finditer(self.text):
            if m.group() == "(":
                depth += 1
                if depth > MAX_NESTING:
                    raise self.error(
                        m.start(),
                        f"parentheses nested more than {MAX_NESTING} deep",
                        hint="is a `)` missing? Hand-written PDDL rarely nests more than 15 levels",
                    )
            elif m.group() == ")":
                depth -= 1

    def snippet(self, offset: int) -> str:
        line = self.line_of(offset)
        end = self._line_starts[line] - 1 if line < len(self._line_starts) else len(self.text)
        piece = self.text[offset:end].strip()
        return piece if len(piece) <= 40 else piece[:37] + "..."

    def syntax_error(self, e: lark.exceptions.UnexpectedInput) -> PDDLError:
        """A lark error, translated into words: what was found, what fits, and a hint."""
        slip = syntax.slip(e, self.text, _language())
        offset = len(self.text.rstrip()) if slip.at_end or slip.offset is None else slip.offset
        expected = slip.expected
        stack, closed_at = self.open_parens(offset)
        if slip.at_end and not self.text.strip():
            return self.error(0, "the file is empty", hint="a PDDL file holds one `(define (domain ...) ...)` or `(define (problem ...) ...)`")
        if slip.at_end:
            line, col = self.where(stack[-1]) if stack else (1, 1)
            hint = f"{len(stack)} `(` never closed; the innermost is `{self.snippet(stack[-1])}` at {line}:{col}" if stack else None
            return self.error(offset, "unexpected end of file", hint=hint, expected=expected)
        found = _WORD.match(self.text, offset)  # any one character matches: None only at the text's end
        word = found.group() if found else ""
        head = _HEAD.match(self.text, stack[-1]) if stack else None
        for w, at in [(word, offset)] + ([(head.group(1), head.start(1))] if head else []):
            if w and w.lower() in _UNSUPPORTED:
                return self.error(at, f"`{w}` is not supported: {_UNSUPPORTED[w.lower()]} are outside the subset cpsdsl reads", hint=SUBSET)
        hint = _language().hint(slip, _Around(self, word, stack, closed_at))
        return self.error(offset, f"unexpected `{_shown(word)}`", hint=hint, expected=expected)


@dataclass(frozen=True)
class _Around:
    """What the text says around a syntax error, for PDDL's hints: the word there, the `(` still
    open and where the definition last closed."""

    src: _Source
    word: str
    stack: list[int]
    closed_at: int | None


# PDDL's hints, in the order they are tried (`syntax.Language.hints`).

def _closed_already(s: syntax.Slip, at: _Around) -> str | None:
    if at.stack or at.closed_at is None:
        return None
    line, col = at.src.where(at.closed_at)
    return f"the definition was already closed by the `)` at {line}:{col}; is there one `)` too many?"


def _parenthesis_missing(s: syntax.Slip, at: _Around) -> str | None:
    if "RPAR" not in s.allowed or at.word != "(" or not at.stack:
        return None
    line, col = at.src.where(at.stack[-1])
    return f"a `)` may be missing: `{at.src.snippet(at.stack[-1])}` at {line}:{col} is still open"


def _binary(s: syntax.Slip, at: _Around) -> str | None:
    return None if at.word.isprintable() else "this does not look like a PDDL text file: it holds unprintable characters"


def _misspelt(s: syntax.Slip, at: _Around) -> str | None:
    return did_you_mean(at.word.lower(), [_terminal_text(t) for t in s.allowed if _terminal_text(t)])


@lru_cache(maxsize=1)
def _language() -> syntax.Language:
    return syntax.Language(_WORDS, _terminals, (_closed_already, _parenthesis_missing, _binary, _misspelt))


@lru_cache(maxsize=1)
def _terminals() -> dict:
    return {t.name: t for t in parser().terminals}


def printable(text: str) -> str:
    """`text` with each unprintable character (NUL, a control character) written as its
    Python escape, `\\x00`, so a message never puts raw bytes on a terminal."""
    if text.isprintable():
        return text
    return "".join(ch if ch.isprintable() else ch.encode("unicode_escape").decode("ascii") for ch in text)


def _terminal_text(name: str) -> str | None:
    """The fixed spelling of a terminal (`:action`, `(`), None for patterns like NAME."""
    return spelling(_terminals().get(name))


# --------------------------------------------------------------------------
# Tree -> IR


@dataclass(frozen=True)
class _TypeSep:
    type: Token


@dataclass(frozen=True)
class _Section:
    kind: str
    value: object
    meta: object


def _pairs(typed) -> tuple[tuple[str, str], ...]:
    return tuple((str(n), str(t)) for n, t in typed)


def _section(kind, many=False):
    """A transformer method tagging a section's value (one child, or all) with kind and position."""

    @v_args(meta=True)
    def method(self, meta, children):
        return _Section(kind, tuple(children) if many else children[0], meta)

    return method


def _free_variables(f) -> set[str]:
    """Variables of `f` not bound by a quantifier inside `f`."""
    if f is None or isinstance(f, float):
        return set()
    if isinstance(f, ir.Atom):
        return {a for a in f.args if a.startswith("?")}
    if isinstance(f, ir.Eq):
        return {a for a in (f.left, f.right) if a.startswith("?")}
    if isinstance(f, (ir.Exists, ir.Forall)):
        return _free_variables(f.body) - {v for v, _ in f.params}
    if isinstance(f, (ir.Increase, ir.InitNum)):
        return _free_variables(f.fluent) | _free_variables(getattr(f, "amount", None))
    if isinstance(f, ir.Not):
        return _free_variables(f.body)
    if isinstance(f, (ir.And, ir.Or)):
        return set().union(*map(_free_variables, f.items))
    if isinstance(f, ir.Imply):
        return _free_variables(f.left) | _free_variables(f.right)
    return _free_variables(f.cond) | _free_variables(f.effect)  # When


def _shown(token) -> str:
    return token if len(token) <= 40 else token[:37] + "..."


def _metric_text(e) -> str:
    if isinstance(e, ir.Atom):
        return ir.sexpr(e)
    return ir.number(e) if isinstance(e, float) else e


class _ToIR(Transformer):
    """Builds the IR bottom-up and records where names are used, for the checks."""

    def __init__(self, src: _Source):
        super().__init__()
        self.src = src
        self.atoms: list[tuple[ir.Atom, Token, tuple[Token, ...]]] = []  # predicate uses, in source order
        self.fluents: list[tuple[ir.Atom, Token, tuple[Token, ...]]] = []  # function uses
        self.last_number: Token | None = None  # the NUMBER of the latest `number`, for `increase`
        self.types_used: list[Token] = []
        self.terms: list[Token] = []  # every argument of an atom, function or `=`

    def err(self, tok, message, hint=None) -> PDDLError:
        return self.src.error(tok.start_pos, message, hint=hint)

    def first_use(self, var: str, meta) -> Token:
        """The first token naming `var` inside the span `meta`."""
        return next(t for t in self.terms if t == var and meta.start_pos <= t.start_pos < meta.end_pos)

    # ---- names and typed lists

    def start(self, children):
        return children[0]

    def type_sep(self, children):
        self.types_used.append(children[0])
        return _TypeSep(children[0])

    @v_args(meta=True)
    def either(self, meta, children):
        raise self.src.error(meta.start_pos, "`either` types are not supported", hint="declare a common supertype and use it instead")

    def typed_list(self, children):
        """Flat `a b - t c` -> [(a, t), (b, t), (c, object)]; names keep their tokens."""
        out, pending = [], []
        for item in children:
            if isinstance(item, _TypeSep):
                if not pending:
                    raise self.err(item.type, f"`- {item.type}` has nothing before it to type", hint="write the names first: `a b - type`")
                out += [(n, item.type) for n in pending]
                pending = []
            else:
                pending.append(item)
        return out + [(n, ROOT) for n in pending]

    def _variables(self, typed, what):
        """A parameter list or quantifier, by `validate`'s rules; its types are checked with the domain's."""
        for p in validate.variable_findings(_pairs(typed), None, what):
            if p.kind == "not-a-variable":
                n = typed[p.index][0]
                raise self.err(n, f"{what} `{n}` is not a variable", hint=f"write `?{n}`")
        first: dict = {}  # listed twice (`variable-twice`): refused at the first repetition in the text
        for n, _ in typed:
            if n in first:
                raise self.err(n, f"{what} `{n}` is listed twice", hint=f"the first `{n}` is at {first[n].line}:{first[n].column}; give each its own name")
            first[n] = n
        return _pairs(typed)

    def _names(self, typed, what):
        for n, _ in typed:
            if n.type == "VARIABLE":
                raise self.err(n, f"{what} `{n}` cannot be a variable", hint=f"write `{n[1:]}`")
        self._once([n for n, _ in typed], what)
        return _pairs(typed)

    def _once(self, names, what):
        """Refuse a name declared twice, at the second declaration."""
        first: dict = {}
        for n in names:
            if n in first:
                raise self.err(n, f"{what} `{n}` is declared twice", hint=f"the first declaration is at {first[n].line}:{first[n].column}")
            first[n] = n

    def _float(self, tok) -> float:
        """A NUMBER token as a float; one no float holds exactly is refused."""
        if abs(Decimal(str(tok))) > MAX_NUMBER:  # exact: 2^53 + 1 would read as 2^53, 330 digits as `inf`
            raise self.err(tok, f"the number `{_shown(tok)}` is too large",
                           hint=f"cpsdsl reads numbers up to 2^53 = {MAX_NUMBER} in size, which print back exactly")
        return float(tok)

    # ---- formulas

    def atom(self, children):
        name, *args = children
        a = ir.Atom(str(name), tuple(map(str, args)))
        self.atoms.append((a, name, args))
        self.terms += args
        return a

    def fhead(self, children):
        name, *args = children
        f = ir.Atom(str(name), tuple(map(str, args)))
        self.fluents.append((f, name, args))
        self.terms += args
        return f

    def number(self, children):
        self.last_number = children[0]
        return self._float(children[0])

    def empty(self, children):
        return None

    def and_(self, children):
        return ir.And(tuple(children))

    def or_(self, children):
        return ir.Or(tuple(children))

    def not_(self, children):
        return ir.Not(children[0])

    def imply(self, children):
        return ir.Imply(*children)

    def exists(self, children):
        return ir.Exists(self._variables(children[0], "quantified variable"), children[1])

    def forall(self, children):
        return ir.Forall(self._variables(children[0], "quantified variable"), children[1])

    def eq(self, children):
        self.terms += children
        return ir.Eq(*map(str, children))

    def when(self, children):
        return ir.When(*children)

    def increase(self, children):
        fluent, amount = children
        if isinstance(amount, float) and amount < 0:  # the amount, transformed last, is `last_number`
            raise self.err(self.last_number, f"a negative action cost `{_shown(self.last_number)}`: action costs must be non-negative",
                           hint="`:action-costs` allows only costs of 0 or more; a free action costs 0")
        return ir.Increase(fluent, amount)

    # ---- domain

    @v_args(meta=True)
    def requirements(self, meta, children):
        for r in children:
            if r not in REQUIREMENTS:
                raise self.err(r, f"unknown requirement `{_shown(r)}`",
                               hint=did_you_mean(str(r), REQUIREMENTS) or "the known requirements are " + " ".join(REQUIREMENTS))
        return _Section("requirements", tuple(children), meta)

    types = _section("types")
    constants = _section("constants")
    predicates = _section("predicates", many=True)
    functions = _section("functions", many=True)

    def skeleton(self, children):
        name, typed = children
        return name, self._variables(typed, "parameter")

    @v_args(meta=True)
    def action(self, meta, children):
        name, params, pre, eff = children
        a = ir.ActionIR(
            name=str(name),
            params=self._variables(params or [], "parameter"),
            pre=pre,
            eff=eff,
            comment=self.src.comments_above(meta.line),
        )
        return _Section("action", (a, name), meta)

    @v_args(meta=True)
    def domain(self, meta, children):
        name, *sections = children
        s, _, actions = self._sections(sections, "domain")
        types = self._names(s.get("types", []), "type")
        self._check_type_cycles(s.get("types", []))
        declared = {t for t, _ in types} | {ROOT}
        types += tuple((p, ROOT) for p in sorted({p for _, p in types} - declared))
        d = ir.DomainIR(
            name=str(name),
            requirements=tuple(map(str, s.get("requirements", ()))) or (":strips",),  # PDDL's default
            types=tuple((t, p) for t, p in types if t != ROOT),
            constants=self._names(s.get("constants", []), "constant"),
            predicates=self._predicates(s.get("predicates", ())),
            functions=self._functions(s.get("functions", ())),
            actions=tuple(sec.value[0] for sec in actions),
            comment=self.src.comments_above(meta.line),
        )
        self._check_domain(d, actions)
        return d

    def _sections(self, sections, what) -> tuple[dict, dict, list]:
        """Section values and positions by kind (each kind at most once), and the action sections."""
        values: dict = {}
        metas: dict = {}
        actions = []
        for sec in sections:
            if sec.kind == "action":
                actions.append(sec)
            elif sec.kind in values:
                first = metas[sec.kind]
                raise self.src.error(sec.meta.start_pos, f"a second `:{sec.kind}` section in this {what}", hint=f"merge it into the first one at {first.line}:{first.column}")
            else:
                values[sec.kind], metas[sec.kind] = sec.value, sec.meta
        return values, metas, actions

    def _check_type_cycles(self, typed) -> None:
        """Refuse a type that is its own parent or ancestor (each type is declared once by now),
        at the first loop `validate.type_cycles` finds."""
        loops = validate.type_cycles({n: p for n, p in typed if n != ROOT})
        if not loops:
            return
        loop = loops[0]
        name = next(n for n, _ in typed if n == loop[0])  # its declaration, for the position
        if len(loop) == 1:
            raise self.err(name, f"type `{name}` is declared as its own parent", hint="a type's parent is another type, or `object`")
        chain = " - ".join(map(str, loop + [loop[0]]))
        raise self.err(name, f"type `{name}` is its own ancestor: {chain}", hint="a type hierarchy cannot loop; make one of these a subtype of `object` or of another type")

    def _predicates(self, skeletons) -> tuple:
        self._once([name for name, _ in skeletons], "predicate")
        return tuple((str(n), params) for n, params in skeletons)

    def _functions(self, items) -> tuple:
        """`(f ?x - t) (g) - number` -> ((f, ...), (g, ())); only numeric functions."""
        out = []
        for item in items:
            if isinstance(item, _TypeSep):
                if item.type != "number":
                    raise self.err(item.type, f"functions of type `{item.type}` are not supported", hint="only numeric functions: `- number`")
            else:
                out.append(item)
        self._once([name for name, _ in out], "function")
        return tuple((str(name), params) for name, params in out)

    def _check_domain(self, d: ir.DomainIR, actions) -> None:
        """Typos a parser alone would let through, the first in the text: unknown names, arities,
        unbound variables.  The rules are `validate`'s; this is where each is found and its hint."""
        names = validate.Names.of(d)
        found = validate.declaration_findings(d, names)
        per_action = [validate.action_findings(sec.value[0], names) for sec in actions]
        found += [p for ps in per_action for p in ps]
        unknown = {p.names[0] for p in found if p.kind == "unknown-type"}
        types = {t for t, _ in d.types} | {ROOT}
        for t in self.types_used:
            if t in unknown:
                raise self.err(t, f"unknown type `{t}`", hint=did_you_mean(str(t), types) or "declare it in `(:types ...)`")
        at_node: dict[int, list[validate.Problem]] = {}
        for p in found:
            if p.node is not None:
                at_node.setdefault(id(p.node), []).append(p)
        constants = {c for c, _ in d.constants}
        for uses, kind, where in ((self.atoms, "predicate", list(names.predicates) + _KEYWORDS), (self.fluents, "function", list(names.functions))):
            for atom, name, args in uses:
                for p in at_node.get(id(atom), ()):
                    if p.kind == "undeclared":
                        raise self.err(name, f"unknown {kind} `{name}`", hint=did_you_mean(str(name), where) or f"declare it in `(:{kind}s ...)`")
                    if p.kind == "arity":
                        raise self.err(name, f"`{name}` takes {p.names[1]} argument(s), {p.names[2]} given",
                                       hint="write `(total-cost)`" if atom.predicate == "total-cost" and kind == "function" else None)
                for p in at_node.get(id(atom), ()):
                    if p.kind in _UNBOUND_NAME and p.index is not None:
                        a = args[p.index]
                        raise self.err(a, f"unknown constant `{a}`", hint=did_you_mean(str(a), constants) or f"declare it in `(:constants ...)`, or make it a parameter `?{a}`")
        twice = {p.names[0] for p in validate.duplicate_actions(d)}
        seen: dict = {}
        for sec, problems in zip(actions, per_action):
            a, name = sec.value
            if a.name in twice and a.name in seen:
                raise self.err(name, f"action `{a.name}` is defined twice", hint=f"the first definition is at {seen[a.name].line}:{seen[a.name].column}")
            seen[a.name] = name
            free = sorted({p.names[0] for p in problems if p.kind == "unbound-variable"})
            if free:
                raise self.err(self.first_use(free[0], sec.meta), f"variable `{free[0]}` is not a parameter of `{a.name}`", hint="add it to `:parameters`, or bind it with `exists`/`forall`")

    # ---- problem

    objects = _section("objects")
    init = _section("init", many=True)
    goal = _section("goal")

    def init_num(self, children):
        fluent, value = children
        return ir.InitNum(fluent, self._float(value))

    def total_time(self, children):
        return "total-time"

    def mop(self, children):
        op, *args = children
        return f"({op} {' '.join(_metric_text(a) for a in args)})"

    def minus(self, children):
        return f"(- {' '.join(_metric_text(a) for a in children)})"

    @v_args(meta=True)
    def metric(self, meta, children):
        direction, expr = children
        return _Section("metric", f"{direction} {_metric_text(expr)}", meta)

    @v_args(meta=True)
    def problem(self, meta, children):
        name, domain, *sections = children
        s, where, _ = self._sections(sections, "problem")
        if "goal" not in s:
            raise self.src.error(meta.end_pos - 1, f"problem `{name}` has no `(:goal ...)`", hint="add the goal before the final `)`")
        for part in ("init", "goal"):
            free = sorted(set().union(*map(_free_variables, s.get(part, ()) if part == "init" else [s[part]])))
            if free:
                what = "initial facts are ground" if part == "init" else "goal variables must be bound by `exists`/`forall`"
                raise self.err(self.first_use(free[0], where[part]), f"`{free[0]}` is a variable: {what}", hint="name an object instead")
        return ir.ProblemIR(
            name=str(name),
            domain=str(domain),
            objects=self._names(s.get("objects", []), "object"),
            init=tuple(s.get("init", ())),
            goal=s["goal"],
            metric=s.get("metric"),
            comment=self.src.comments_above(meta.line),
        )
