"""Files and modules: reading them, resolving `use`, and what each file is.

`use NAME` is resolved before anything is checked, so a scenario's modules
are parsed once each, dependencies first, with import cycles, missing modules
and unreadable files reported at the `use` that names them.  The first phase
of checking lives here too, because it is about the files themselves: each
file says once what it is (`scenario` or `domain`), a used module is a domain,
and only the main scenario describes a world.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

from ... import assets
from ... import model as m
from ...diagnostics import Diagnostic, InputError, did_you_mean
from ...io import MAX_SOURCE_BYTES, NotReadable, read_input
from .. import ast
from ..parse import parse_text
from .context import Checker

MODULE_SUFFIX = ".cpsd"
_WORLD_ITEMS = (ast.RobotA, ast.TableA, ast.LocationA, ast.RegionA, ast.EntityDecl,
                ast.InitDecl, ast.GoalDecl, ast.NoveltyDecl, ast.JitterDecl)


def read_source(path: Path, label: str | None = None) -> str:
    """File text, or InputError for anything that is not a readable UTF-8 file.

    Messages name the file as `label` (what the user wrote), else as `path`."""
    shown = label or path
    if not path.exists():
        raise InputError(f"{shown}: no such file")
    if path.is_dir():
        raise InputError(f"{shown}: is a directory, expected a .cps or .cpsd file")
    try:
        data = read_input(path, MAX_SOURCE_BYTES)
    except NotReadable as e:
        raise InputError(f"{shown}: {e.strerror}") from None
    except OSError as e:
        raise InputError(f"{shown}: cannot read: {e.strerror}") from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise InputError(f"{shown}: not a UTF-8 text file (byte {e.start})") from None


def search_dirs(importer: Path, extra: tuple[str, ...] = ()) -> list[Path]:
    """Where `use NAME` looks, in order: the importer's folder, a `domains/` folder
    next to or above it, `--path` folders, `CPSDSL_PATH`, then the library installed
    with the package (so a scenario in any folder can `use kitchen`)."""
    here = importer.resolve().parent
    dirs = [here]
    for d in (here, *here.parents):
        dirs.append(d / "domains")
    dirs += [Path(p) for p in extra]
    dirs += [Path(p) for p in os.environ.get("CPSDSL_PATH", "").split(os.pathsep) if p]
    dirs.append(library())
    return dirs


def library() -> Path:
    """The folder of the domain modules shipped with cpsdsl (`cpsdsl.domains`)."""
    return Path(str(resources.files("cpsdsl.domains")))


@dataclass
class Loaded:
    modules: list[ast.Module] = field(default_factory=list)  # dependencies first, the main file last
    sources: dict[str, str] = field(default_factory=dict)
    diags: list[Diagnostic] = field(default_factory=list)
    broken: set[str] = field(default_factory=set)  # files with syntax errors (some items did not parse)
    missing: bool = False  # a `use` named no module (or an unreadable one): its names are unknown
    asset_dirs: list[Path] = field(default_factory=list)  # where an `asset` shape's file is looked for


def load_modules(path: Path, extra_path: tuple[str, ...] = (), text: str | None = None) -> Loaded:
    """Parse `path` and everything it `use`s, in dependency order.

    `text` is the main file's content when it is not on disk (`cpsdsl.loads`):
    `path` then only names it in diagnostics and anchors the `use` search."""
    out = Loaded()
    done: set[Path] = set()

    def visit(p: Path, stack: list[Path], file_label: str, text: str | None = None) -> None:
        text = read_source(p, file_label) if text is None else text
        out.sources[file_label] = text
        module, diags = parse_text(text, file_label)
        out.diags.extend(diags)
        if diags:
            out.broken.add(file_label)
        for use in module.uses:
            target = _find_module(use.name.value, p, extra_path)
            if target is None:
                out.diags.append(Diagnostic(
                    file_label, use.name.span.line, use.name.span.col, f"no domain module `{use.name.value}`",
                    expected=f"a file {use.name.value}{MODULE_SUFFIX}",
                    hint=_missing_hint(use.name.value)))
                out.missing = True
                continue
            if target in stack:
                cycle = " -> ".join(s.stem for s in stack[stack.index(target):] + [target])
                out.diags.append(Diagnostic(file_label, use.name.span.line, use.name.span.col,
                                            f"import cycle: {cycle}", hint="remove one of these `use` lines"))
                continue
            if target not in done:
                try:
                    visit(target, stack + [target], _label(target))
                except InputError as e:
                    out.diags.append(Diagnostic(file_label, use.name.span.line, use.name.span.col, str(e)))
                    out.missing = True
        done.add(p)
        out.modules.append(module)

    main = path.resolve()
    visit(main, [main], str(path), text)
    out.asset_dirs = assets.search_dirs(main, tuple(sorted(done - {main})), extra_path)
    return out


def _missing_hint(name: str) -> str:
    """Where modules are looked for, what the library has, and the closest of its names."""
    names = sorted(p.stem for p in library().glob("*" + MODULE_SUFFIX))
    close = did_you_mean(name, names)
    return ("modules are looked up next to the file, in a domains/ folder next to or above it, in --path "
            "folders, in CPSDSL_PATH and in cpsdsl's library (" + (", ".join(f"`{n}`" for n in names) or "empty")
            + ")" + (f"; {close}" if close else ""))


def _label(p: Path) -> str:
    try:
        return os.path.relpath(p)
    except ValueError:
        return str(p)


def _find_module(name: str, importer: Path, extra: tuple[str, ...]) -> Path | None:
    for d in search_dirs(importer, extra):
        cand = d / (name + MODULE_SUFFIX)
        if cand.is_file():
            return cand.resolve()
    return None


def check_modules(ck: Checker) -> None:
    """Headers, and world items outside the main scenario."""
    for mod in ck.modules:
        _check_header(ck, mod, mod is ck.main)
    for mod, it in ck.items:
        if isinstance(it, _WORLD_ITEMS) and (mod is not ck.main or ck.header is not None and not ck.is_scenario):
            ck.error(_item_span(it), "only a scenario can describe a world",
                     hint="move this into the scenario (.cps) that uses this module")


def _check_header(ck: Checker, mod: ast.Module, is_main: bool) -> None:
    headers = [i for i in mod.items if isinstance(i, ast.Header)]
    for extra in headers[1:]:
        ck.error(extra.name.span, "a file has one `domain` or `scenario` line; this is a second one")
    h = headers[0] if headers else None
    if h is None:
        if mod.file not in ck.broken:
            span = _item_span(mod.items[0]) if mod.items else m.Span(mod.file, 1, 1)
            ck.error(span, "the file does not say what it is" if mod.items else "the file is empty",
                     expected="`scenario NAME` or `domain NAME` as its first item")
        return
    ck.pddl_name(h.kind, h.name)  # the domain's or the problem's name
    if not is_main and h.kind != "domain":
        ck.error(h.name.span, f"`{h.name.value}` is a scenario, not a domain module",
                 hint="only domain modules (`domain NAME`, .cpsd files) can be used")
    if is_main and mod.file.endswith(".cps") and h.kind != "scenario":
        ck.error(h.name.span, "a .cps file holds a scenario", expected="`scenario NAME`",
                 hint="domain modules are .cpsd files")


def _item_span(it) -> m.Span:
    for attr in ("name", "entity", "literals", "facts", "props"):
        v = getattr(it, attr, None)
        if isinstance(v, ast.Name):
            return v.span
        if isinstance(v, ast.EntityDecl):
            return v.name.span
        if isinstance(v, tuple) and v:
            first = v[0]
            if isinstance(first, ast.LiteralA):
                return first.predicate.span
            if isinstance(first, tuple):
                return first[2]
    return m.Span("?", 1, 1)
