"""The language server: `cpsdsl lsp`, on stdin/stdout, built on pygls.

What an editor gets, all from the parts `cpsdsl check` and `cpsdsl fmt` use:

- diagnostics: the document's text is loaded as `check` loads a file (its
  `use` resolved from the document's folder, the modules it uses read from
  disk), on open, on every change and on save; an error inside a used module
  is shown at the document's `use` line, pointing at the module;
- hover: the catalog's documentation of a built-in relation, measure, skill,
  shape, unit or colour, and for a declared name the line that declares it;
- completion: keywords, the built-ins, and the types, predicates, actions,
  entities, locations and parameters declared so far, chosen by where the
  cursor is (after `:` a type, after `controller` a skill, ...);
- go to definition of a type, predicate, action, entity, location, region,
  parameter or `use`d module, across `use` into domain modules;
- formatting: `cpsdsl.lang.fmt`, nothing for a text with syntax errors.

Positions: cpsdsl counts lines and columns from 1 in characters; LSP from 0
in the code units the client negotiated (UTF-16 unless it asks otherwise),
so every position goes through the document's position codec.

Every request gets a reply, and no Python traceback is part of one: a request
on a document the client never opened is answered from disk only for a `file:`
URI of a regular file of at most MAX_DOCUMENT_BYTES (else an empty result), a
request whose params do not parse (a negative position) gets an Invalid Params
error, and a handler that fails answers an internal error in one line.
"""

from __future__ import annotations

import functools
import logging
import os
import re
import stat
from dataclasses import dataclass
from pathlib import Path
from urllib.parse import unquote

from lsprotocol import types
from pygls.exceptions import JsonRpcException, JsonRpcInternalError, JsonRpcInvalidParams
from pygls.protocol import LanguageServerProtocol
from pygls.uris import to_fs_path
from pygls.workspace import TextDocument

try:  # pygls 2
    from pygls.lsp.server import LanguageServer
except ImportError:  # pygls 1.3 (mypy reads the installed pygls 2, whose pygls.server has none)
    from pygls.server import LanguageServer  # type: ignore[attr-defined, no-redef]

from . import __version__, catalog
from .diagnostics import Diagnostic
from .lang import ast
from .lang.check import MODULE_SUFFIX, check_loaded, load_modules
from .lang.fmt import format_text
from .lang.parse import TOP_KEYWORDS, parse_text, split_items

_WORD = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
# How far a diagnostic's range reaches from its position: the token that starts there.
_EXTENT = re.compile(r'[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|[A-Za-z_][A-Za-z0-9_]*|"[^"\n]*"?|:=|\*=|\+-|\.\.|[<>]=|\S')
_SEVERITY = {"error": types.DiagnosticSeverity.Error, "warning": types.DiagnosticSeverity.Warning}
_GROUNDING_WORDS = ("not", "and", "or", "exists", "forall", "latched", "true", "false")
_PROPERTY_WORDS = ("mass", "friction", "restitution", "color", "static", "at", "on", "joint")
MAX_DOCUMENT_BYTES = 8 * 2**20  # a scenario is a few KB; the cap cpsdsl has on every input (pddl.read)
_log = logging.getLogger(__name__)


@dataclass
class Analysis:
    """One document, loaded: its modules (those it uses first), their texts, the diagnostics."""

    path: Path
    text: str
    modules: list[ast.Module]
    sources: dict[str, str]
    diagnostics: list[Diagnostic]

    @property
    def label(self) -> str:
        return str(self.path)


def analyse(path: Path, text: str) -> Analysis:
    """Load `text` as the file `path`, as `cpsdsl check` would load that file."""
    loaded = load_modules(path, (), text)
    _, diags = check_loaded(loaded, str(path))
    return Analysis(path, text, loaded.modules, loaded.sources, diags)


# --------------------------------------------------------------------------
# Names and where they are declared


@dataclass(frozen=True)
class Declaration:
    kind: str  # type, predicate, action, entity, location, region, novelty, parameter, domain, scenario
    name: ast.Name
    detail: str = ""  # a parameter's type


def declarations(modules: list[ast.Module]) -> list[Declaration]:
    """The global names every module declares, in load order."""
    out: list[Declaration] = []
    for mod in modules:
        for it in mod.items:
            if isinstance(it, ast.Header):
                out.append(Declaration(it.kind, it.name))
            elif isinstance(it, ast.TypeDecl):
                out.append(Declaration("type", it.name, it.parent.value if it.parent else "object"))
            elif isinstance(it, ast.PredicateDecl):
                out.append(Declaration("predicate", it.name, _signature(it.params)))
            elif isinstance(it, ast.ActionDecl):
                out.append(Declaration("action", it.name, _signature(it.params)))
            elif isinstance(it, ast.EntityDecl):
                out.append(Declaration("entity", it.name, it.type.value))
            elif isinstance(it, ast.LocationA):
                out.append(Declaration("location", it.name, "location"))
            elif isinstance(it, ast.RegionA):
                out.append(Declaration("region", it.name, "region"))
            elif isinstance(it, ast.NoveltyDecl):
                out.append(Declaration("novelty", it.name, it.description))
                out += [Declaration("entity", c.entity.name, c.entity.type.value)
                        for c in it.changes if isinstance(c, ast.AddEntityA)]
    return out


def _signature(params) -> str:
    return "(" + ", ".join(f"{p.name.value}: {p.type.value}" for p in params) + ")"


def local_parameters(text: str, label: str, line: int) -> list[Declaration]:
    """Parameters and quantified variables of the item at 1-based `line`, from its text alone."""
    pieces = split_items(text)
    start, piece = next(((n, p) for n, p in reversed(pieces) if n <= line), pieces[0] if pieces else (1, ""))
    module, _ = parse_text("\n" * (start - 1) + piece, label)
    out: list[Declaration] = []
    for it in module.items:
        groundings = []
        if isinstance(it, (ast.PredicateDecl, ast.ActionDecl)):
            out += [Declaration("parameter", p.name, p.type.value) for p in it.params]
            groundings = [it.grounding] if isinstance(it, ast.PredicateDecl) else []
        elif isinstance(it, ast.NoveltyDecl):
            for c in it.changes:
                if isinstance(c, ast.RedefineA):
                    out += [Declaration("parameter", p.name, p.type.value) for p in c.params]
                    groundings.append(c.grounding)
        for g in groundings:
            out += [Declaration("parameter", q.var.name, q.var.type.value) for q in _quantifiers(g)]
    return out


def _quantifiers(g) -> list[ast.GQuantA]:
    found, stack = [], [g]
    while stack:
        node = stack.pop()
        if isinstance(node, ast.GQuantA):
            found.append(node)
        stack.extend(ast.children(node))
    return found


@dataclass(frozen=True)
class Word:
    """The name under the cursor and what surrounds it on its line."""

    text: str
    line: int  # 0-based
    start: int  # characters
    end: int
    before: str  # the line up to the word
    after: str  # the line from the end of the word

    @property
    def called(self) -> bool:
        return self.after.lstrip().startswith("(")

    @property
    def typed(self) -> bool:  # in a type's place: `o: item`, `entity cup : container`, `type lid : item`
        return self.before.rstrip().endswith(":")

    @property
    def previous(self) -> str:
        words = _WORD.findall(self.before)
        return words[-1] if words else ""


def word_at(text: str, line: int, char: int) -> Word | None:
    lines = text.split("\n")
    if not 0 <= line < len(lines):
        return None
    src = lines[line]
    for m in _WORD.finditer(src):
        if m.start() <= char <= m.end():
            return Word(m.group(), line, m.start(), m.end(), src[:m.start()], src[m.end():])
    return None


def resolve(a: Analysis, w: Word) -> Declaration | None:
    """The declaration `w` names, by where it stands: a parameter of its item first, then a
    type after `:`, a predicate or action before `(`, an object elsewhere, then anything."""
    local = [d for d in local_parameters(a.text, a.label, w.line + 1) if d.name.value == w.text]
    if local and not w.typed:
        return local[0]
    found = [d for d in declarations(a.modules) if d.name.value == w.text]
    wanted: tuple[str, ...]
    if w.typed:
        wanted = ("type",)
    elif w.called:
        wanted = ("predicate", "action")
    elif w.previous == "use":
        wanted = ("domain",)
    else:
        wanted = ("entity", "location", "region", "novelty")
    return next((d for d in found if d.kind in wanted), found[0] if found else None)


def builtin_doc(w: Word) -> str | None:
    """The catalog's documentation of the built-in `w` names, in Markdown."""
    name = w.text
    if w.previous == "controller" and not w.after.startswith(".") and name in catalog.SKILLS:
        s = catalog.SKILLS[name]
        params = ", ".join(f"`{p}` ({dim})" for p, dim in s.params.items()) or "none"
        roles = ", ".join(f"`{r}`" for r in s.roles) or "none"
        return f"**skill** `{name}`\n\nroles: {roles}; parameters: {params}\n\n{s.doc}"
    if w.called and name in catalog.RELATIONS:
        r = catalog.RELATIONS[name]
        return f"**relation** `{name}({', '.join(r.args)})`\n\n{r.doc}\n\nexample: `{r.example}`"
    if w.called and name in catalog.MEASURES:
        ms = catalog.MEASURES[name]
        return (f"**measure** `{name}({', '.join(ms.args)})`, in {ms.unit}\n\n{ms.doc}\n\n"
                f"compared with `<`, `<=`, `>` or `>=`; example: `{ms.example}`")
    if w.called and name in catalog.SHAPES:
        sh = catalog.SHAPES[name]
        return f"**shape** `{name}({shape_args(sh)})`" + ("" if sh.file else ", sizes in metres") + f"\n\n{sh.doc}"
    unit = _unit_at(w)
    if unit in catalog.UNITS:
        factor, dimension = catalog.UNITS[unit]
        return f"**unit** `{unit}`: {dimension}, × {factor:g} in SI units"
    if w.previous == "color" and name in catalog.COLORS:
        return f"**colour** `{name}`: RGBA {catalog.COLORS[name]}"
    return None


def shape_args(sh: catalog.ShapeKind) -> str:
    """What a shape is written with: its sizes, or a file and a scale."""
    return f'"FILE", {catalog.ASSET_SCALE}=S' if sh.file else ", ".join(sh.dims)


def _unit_at(w: Word) -> str | None:
    """The unit `w` is part of (`cm` and `s` are both of `cm/s`), if it follows a number."""
    start, unit = w.start, w.text
    if m := re.search(r"([A-Za-z_][A-Za-z0-9_]*)/$", w.before):
        start, unit = m.start(1), f"{m.group(1)}/{w.text}"
    elif m := re.match(r"/([A-Za-z_][A-Za-z0-9_]*)", w.after):
        unit = f"{w.text}/{m.group(1)}"
    return unit if re.search(r"[0-9.]\s*$", w.before[:start]) else None


# --------------------------------------------------------------------------
# The server


class _Protocol(LanguageServerProtocol):
    """pygls's protocol, but a request whose params do not parse (a negative or huge position)
    gets its reply, an Invalid Params error; pygls only logs it and the client waits for good."""

    def structure_message(self, data):
        try:
            return super().structure_message(data)
        except JsonRpcException:
            if isinstance(data, dict) and "id" in data and "method" in data:
                error = JsonRpcInvalidParams(f"invalid params of {data['method']} (a position is two whole numbers "
                                             f"from 0, below 2**31)")
                self._send_response(data["id"], None, error.to_response_error())
            raise


class CpsServer(LanguageServer):
    """pygls's server with the analysis of every open document."""

    def __init__(self):
        super().__init__("cpsdsl", __version__, protocol_cls=_Protocol)
        self.analyses: dict[str, Analysis] = {}

    def document(self, uri: str) -> TextDocument | None:
        """The client's document at `uri`; one it never opened, from disk (`_disk_text`); None if neither."""
        opened = self.workspace.text_documents.get(unquote(uri))
        if opened is not None:
            return opened
        text = _disk_text(uri)
        return None if text is None else TextDocument(uri, source=text, position_codec=self.workspace.position_codec)

    def opened(self, uri: str) -> TextDocument:
        """The document at `uri`, for a request `_answers` let through (it has the document);
        LookupError, answered as an internal error, if it is gone since."""
        doc = self.document(uri)
        if doc is None:
            raise LookupError(f"no document {uri}")
        return doc

    def analysis(self, uri: str) -> Analysis:
        """The analysis of the document at `uri` (`opened`), made again when its text changed."""
        doc = self.opened(uri)
        a = self.analyses.get(uri)
        if a is None or a.text != doc.source:
            a = self.analyses[uri] = analyse(_path_of(doc), doc.source)
        return a

    def validate(self, uri: str) -> None:
        doc = self.document(uri)
        if doc is None:  # a change or save of a document the client never opened
            return
        a = self.analysis(uri)
        lines = a.text.split("\n")
        out = [self._diagnostic(doc, lines, a, d) for d in a.diagnostics]
        self.publish(uri, out, doc.version)

    def publish(self, uri: str, diagnostics: list[types.Diagnostic], version) -> None:
        if hasattr(self, "text_document_publish_diagnostics"):  # pygls 2
            self.text_document_publish_diagnostics(
                types.PublishDiagnosticsParams(uri=uri, diagnostics=diagnostics, version=version))
        else:  # pygls 1.3 (mypy reads the installed pygls 2, which has no such method)
            self.publish_diagnostics(uri, diagnostics, version)  # type: ignore[attr-defined]

    def _diagnostic(self, doc, lines: list[str], a: Analysis, d: Diagnostic) -> types.Diagnostic:
        message = d.message + (f"\nexpected {d.expected}" if d.expected else "") + (f"\nhint: {d.hint}" if d.hint else "")
        related = None
        if d.file != a.label:  # an error in a used module: shown at the `use` that brings it in
            where = _span_range(doc, (a.sources.get(d.file) or "").split("\n"), d.line, d.col)
            related = [types.DiagnosticRelatedInformation(types.Location(_uri(d.file), where), message)]
            message = f"{d.file}:{d.line}:{d.col}: {message}"
            use = _use_for(a, d.file)
            line, col = (use.span.line, use.span.col) if use else (1, 1)
        else:
            line, col = d.line, d.col
        return types.Diagnostic(range=_span_range(doc, lines, line, col), message=message,
                                severity=_SEVERITY.get(d.severity, types.DiagnosticSeverity.Error),
                                source="cpsdsl", related_information=related)


def _path_of(doc) -> Path:
    """Where a document is, for its `use`: only a `file:` URI names a file (pygls reads any URI's path as one)."""
    path = to_fs_path(doc.uri)
    return Path(path).absolute() if path else Path.cwd() / "untitled.cps"


def _disk_text(uri: str) -> str | None:
    """The text of a `file:` URI's regular file of at most MAX_DOCUMENT_BYTES in UTF-8; None for
    any other scheme, a FIFO or a device (opened without waiting for a writer), or a file too large."""
    path = to_fs_path(uri)
    if path is None:
        return None
    try:
        with open(os.open(path, os.O_RDONLY | os.O_NONBLOCK), "rb") as f:
            info = os.fstat(f.fileno())
            if not stat.S_ISREG(info.st_mode) or info.st_size > MAX_DOCUMENT_BYTES:
                return None
            data = f.read(MAX_DOCUMENT_BYTES + 1)
        return data.decode("utf-8") if len(data) <= MAX_DOCUMENT_BYTES else None
    except (OSError, UnicodeDecodeError):
        return None


def _answers(empty=None):
    """A request's handler that replies `empty` for a document it cannot have, and whose failure
    is a one-line internal error (pygls would send the Python traceback); the log keeps it."""
    def wrap(handler):
        @functools.wraps(handler)
        def answered(ls: CpsServer, params):
            if ls.document(params.text_document.uri) is None:
                return empty
            try:
                return handler(ls, params)
            except Exception as e:
                _log.exception("%s failed", handler.__name__)
                raise JsonRpcInternalError(f"cpsdsl: internal error: {type(e).__name__}: {e}") from None
        return answered
    return wrap


def _uri(label: str) -> str:
    return Path(os.path.abspath(label)).as_uri()


def _use_for(a: Analysis, file: str) -> ast.Name | None:
    """The document's `use` that brings in `file` (the first `use` if it comes in indirectly)."""
    uses = a.modules[-1].uses if a.modules else ()
    stem = Path(file).name.removesuffix(MODULE_SUFFIX)
    return next((u.name for u in uses if u.name.value == stem), uses[0].name if uses else None)


def _span_range(doc, lines: list[str], line: int, col: int) -> types.Range:
    """A 1-based (line, column) and the token that starts there, as an LSP range."""
    row = min(max(line - 1, 0), max(len(lines) - 1, 0))
    text = lines[row] if lines else ""
    start = min(max(col - 1, 0), len(text))
    m = _EXTENT.match(text, start)
    end = m.end() if m else start
    return _range(doc, lines, row, start, end)


def _range(doc, lines: list[str], row: int, start: int, end: int) -> types.Range:
    codec = doc.position_codec
    return types.Range(codec.position_to_client_units(lines, types.Position(row, start)),
                       codec.position_to_client_units(lines, types.Position(row, end)))


def _name_location(doc, a: Analysis, name: ast.Name) -> types.Location:
    lines = (a.sources.get(name.span.file) or "").split("\n")
    row, start = name.span.line - 1, name.span.col - 1
    return types.Location(_uri(name.span.file), _range(doc, lines, row, start, start + len(name.value)))


def _word(ls: CpsServer, uri: str, position: types.Position) -> tuple[Analysis, Word | None]:
    a = ls.analysis(uri)
    lines = a.text.split("\n")
    pos = ls.opened(uri).position_codec.position_from_client_units(lines, position)
    return a, word_at(a.text, pos.line, pos.character)


def _declaration_markdown(a: Analysis, d: Declaration) -> str:
    span = d.name.span
    source = (a.sources.get(span.file) or "").split("\n")
    line = source[span.line - 1].strip() if 0 < span.line <= len(source) else ""
    detail = f": {d.detail}" if d.kind == "parameter" else ""
    return f"**{d.kind}** `{d.name.value}{detail}`\n\n```cps\n{line}\n```\n{span.file}:{span.line}:{span.col}"


def completions(a: Analysis, line: int, char: int) -> list[types.CompletionItem]:
    """What may be typed at (0-based) `line`, `char`, by the item it is in."""
    lines = a.text.split("\n")
    before = lines[line][:char] if 0 <= line < len(lines) else ""
    words = _WORD.findall(before)
    partial = before[len(before.rstrip("abcdefghijklmnopqrstuvwxyz0123456789_")):]
    head = before[:len(before) - len(partial)]
    K = types.CompletionItemKind
    items: list[types.CompletionItem] = []

    def add(label, kind, detail="", doc=""):
        items.append(types.CompletionItem(label=label, kind=kind, detail=detail or None,
                                          documentation=types.MarkupContent(types.MarkupKind.Markdown, doc) if doc else None))

    declared = declarations(a.modules)
    if not head.strip() and not before[:1].isspace():  # the start of an item
        for k in TOP_KEYWORDS:
            add(k, K.Keyword)
        return items
    if head.rstrip().endswith(":"):
        for d in declared:
            if d.kind == "type":
                add(d.name.value, K.Class, f"type : {d.detail}")
        add("location", K.Class, "built-in type")
        return items
    if words and words[-1] == "controller" and head.endswith(" "):
        for name, s in catalog.SKILLS.items():
            add(name, K.Method, "skill", s.doc)
        for d in declared:
            if d.kind == "action":
                add(d.name.value, K.Function, "action" + d.detail)
        return items
    item = _item_keyword(a.text, line + 1)
    local = local_parameters(a.text, a.label, line + 1)
    for d in local:
        add(d.name.value, K.Variable, f"{d.name.value}: {d.detail}")
    objects = [d for d in declared if d.kind in ("entity", "location", "region")]
    predicates = [d for d in declared if d.kind == "predicate"]
    if item in ("predicate", "novelty"):
        for name, r in catalog.RELATIONS.items():
            add(name, K.Function, f"relation ({', '.join(r.args)})", r.doc)
        for name, ms in catalog.MEASURES.items():
            add(name, K.Function, f"measure ({', '.join(ms.args)}), {ms.unit}", ms.doc)
        for w in _GROUNDING_WORDS + catalog.SUPPORT_WORDS + (catalog.ROBOT_WORD,):
            add(w, K.Keyword)
    if item in ("entity", "novelty"):
        for name, sh in catalog.SHAPES.items():
            add(name, K.Class, f"shape ({shape_args(sh)})", sh.doc)
        for name in catalog.COLORS:
            add(name, K.Color, "colour")
        for w in _PROPERTY_WORDS:
            add(w, K.Keyword)
    if item == "novelty":
        for w in ("add", "entity", "remove", "redefine", "controller"):
            add(w, K.Keyword)
    if item == "action":
        for w in ("controller", "pre", "eff", "and", "not", "in", "of"):
            add(w, K.Keyword)
        for unit in catalog.UNITS:
            add(unit, K.Unit, f"unit of {catalog.UNITS[unit][1]}")
    if item in ("goal", "init"):
        add("not", K.Keyword)
        add("and", K.Keyword)
    if item in ("predicate", "novelty", "goal", "init", "action"):
        for d in predicates:
            add(d.name.value, K.Function, "predicate" + d.detail)
    if item in ("predicate", "novelty", "goal", "init", "entity", "jitter"):
        for d in objects:
            add(d.name.value, K.Constant, f"{d.kind} : {d.detail}")
    return items


def _item_keyword(text: str, line: int) -> str:
    """The keyword of the top-level item that 1-based `line` is in."""
    piece = next((p for n, p in reversed(split_items(text)) if n <= line), "")
    m = _WORD.match(piece.lstrip())
    return m.group() if m else ""


def make_server() -> CpsServer:
    ls = CpsServer()

    @ls.feature(types.TEXT_DOCUMENT_DID_OPEN)
    def did_open(ls: CpsServer, params: types.DidOpenTextDocumentParams):
        ls.validate(params.text_document.uri)

    @ls.feature(types.TEXT_DOCUMENT_DID_CHANGE)
    def did_change(ls: CpsServer, params: types.DidChangeTextDocumentParams):
        ls.validate(params.text_document.uri)

    @ls.feature(types.TEXT_DOCUMENT_DID_SAVE)
    def did_save(ls: CpsServer, params: types.DidSaveTextDocumentParams):
        ls.analyses.pop(params.text_document.uri, None)  # a used module may have been saved meanwhile
        ls.validate(params.text_document.uri)

    @ls.feature(types.TEXT_DOCUMENT_DID_CLOSE)
    def did_close(ls: CpsServer, params: types.DidCloseTextDocumentParams):
        ls.analyses.pop(params.text_document.uri, None)
        ls.publish(params.text_document.uri, [], None)

    @ls.feature(types.TEXT_DOCUMENT_HOVER)
    @_answers()
    def hover(ls: CpsServer, params: types.HoverParams):
        a, w = _word(ls, params.text_document.uri, params.position)
        if w is None:
            return None
        text = builtin_doc(w)
        if text is None:
            d = resolve(a, w)
            text = _declaration_markdown(a, d) if d else None
        if text is None:
            return None
        doc = ls.opened(params.text_document.uri)
        return types.Hover(types.MarkupContent(types.MarkupKind.Markdown, text),
                           _range(doc, a.text.split("\n"), w.line, w.start, w.end))

    @ls.feature(types.TEXT_DOCUMENT_DEFINITION)
    @_answers()
    def definition(ls: CpsServer, params: types.DefinitionParams):
        a, w = _word(ls, params.text_document.uri, params.position)
        if w is None or builtin_doc(w) is not None:
            return None
        d = resolve(a, w)
        return _name_location(ls.opened(params.text_document.uri), a, d.name) if d else None

    @ls.feature(types.TEXT_DOCUMENT_COMPLETION, types.CompletionOptions(trigger_characters=[":", " ", "("]))
    @_answers(types.CompletionList(is_incomplete=False, items=[]))
    def completion(ls: CpsServer, params: types.CompletionParams):
        a = ls.analysis(params.text_document.uri)
        pos = ls.opened(params.text_document.uri).position_codec.position_from_client_units(
            a.text.split("\n"), params.position)
        return types.CompletionList(is_incomplete=False, items=completions(a, pos.line, pos.character))

    @ls.feature(types.TEXT_DOCUMENT_FORMATTING)
    @_answers()
    def formatting(ls: CpsServer, params: types.DocumentFormattingParams):
        doc = ls.opened(params.text_document.uri)
        out, _ = format_text(doc.source, str(_path_of(doc)))
        if out is None:  # syntax errors: the diagnostics show them
            return None
        if out == doc.source:
            return []
        lines = doc.source.split("\n")
        end = _range(doc, lines, len(lines) - 1, len(lines[-1]), len(lines[-1])).end
        return [types.TextEdit(types.Range(types.Position(0, 0), end), out)]

    return ls


def serve() -> None:
    """Speak LSP on stdin/stdout until the client says exit."""
    make_server().start_io()
