"""The commands on scenario and PDDL text: `new`, `check`, `fmt`, `compile`, `fmt-pddl`, `diff`, `lsp`."""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

from ..diagnostics import InputError, LangError, inert
from .common import (EXIT_FAIL, EXIT_OK, EXIT_USAGE, check_planner, check_val, load_model, planner_args, scenario_args,
                     world_choice)


def cmd_new(args) -> int:
    from ..new import new_scenario

    scenario, rules = new_scenario(args.name, args.domain, args.out)
    print(f"wrote {scenario} and {rules}; next, see docs/tutorial.md:\n"
          f"  cpsdsl check {scenario}\n"
          f"  cpsdsl run {scenario} --backend symbolic --rules {rules}  (seconds: outcomes declared by the rules)\n"
          f"  cpsdsl run {scenario}  (PyBullet: contact physics decides)")
    return EXIT_OK


def cmd_check(args) -> int:
    """Each file in turn, as linters do: every file's diagnostics, exit 1 if any had errors
    (or, with --strict, warnings)."""
    from ..lang.check import analyse

    status = EXIT_OK
    for file in args.files:
        try:
            model, report = analyse(file, tuple(args.path or ()))
        except InputError as e:
            print(inert(f"cpsdsl: error: {e}"), file=sys.stderr)
            status = EXIT_USAGE
            continue
        if args.strict:  # warnings are errors
            report = LangError([dataclasses.replace(d, severity="error") for d in report.diagnostics], report.sources)
        if report.diagnostics:
            print(report.render(), file=sys.stderr)
        if model is None or report.errors:
            status = max(status, EXIT_FAIL)
            continue
        n = len(model.novelties)
        print(inert(f"{file}: ok") + f" ({len(model.actions)} actions, {len(model.predicates)} predicates, "
              f"{len(model.entities)} entities, {n} novelt{'y' if n == 1 else 'ies'})")
    return status


def cmd_fmt(args) -> int:
    return fmt_command(args.files, check=args.check, diff=args.diff)


def fmt_command(files: list[str], check: bool = False, diff: bool = False) -> int:
    """`cpsdsl fmt FILE...`: rewrite each file in place (atomically), or with `check` / `diff`
    only say which would change.  0 when nothing is wrong, 1 on syntax errors or (with
    `check`) a file that would change, 2 when a file cannot be read; every file is tried."""
    import difflib
    import os
    import stat

    from ..io import write_atomic
    from ..lang.check import read_source
    from ..lang.fmt import format_text

    status = 0
    for name in files:
        try:
            text = read_source(Path(name), name)
        except InputError as e:
            print(inert(f"cpsdsl: error: {e}"), file=sys.stderr)
            status = 2
            continue
        out, diags = format_text(text, name)
        if out is None:
            print(LangError(diags, {name: text}).render(), file=sys.stderr)
            print(inert(f"{name}: not formatted (syntax errors)"), file=sys.stderr)
            status = max(status, 1)
            continue
        if out == text:
            continue
        if diff:
            sys.stdout.writelines(map(inert, difflib.unified_diff(  # a comment's ESC is shown, not obeyed
                _lines(text), _lines(out), f"{name}", f"{name} (formatted)")))
        if check:
            print(inert(f"{name}: would be reformatted"))
            status = max(status, 1)
        elif not diff:
            target = Path(name).resolve()  # through a symbolic link, which stays one
            mode = stat.S_IMODE(target.stat().st_mode)
            write_atomic(target, out)
            os.chmod(target, mode)  # the file's own mode, not a new file's
            print(f"{name}: reformatted")
    return status


def _lines(text: str) -> list[str]:
    """Lines with their ends, cut at newlines only, as the parser counts them (splitlines also
    cuts at a CR or form feed inside a comment, and the diff showed lines the file does not have)."""
    lines = [line + "\n" for line in text.split("\n")]
    lines[-1] = lines[-1][:-1]
    return lines if lines[-1] else lines[:-1]


def cmd_compile(args) -> int:
    from ..io import write_atomic
    from ..rundir.layout import DOMAIN, PROBLEM
    from ..pddl.compile import compile_model

    if args.dump == "ast":
        return _dump_ast(args)
    model = load_model(args)
    if args.dump == "model":
        import yaml

        print(yaml.safe_dump(_plain(model), sort_keys=False, width=120), end="")
        return EXIT_OK
    planner = check_planner(args.planner, costs=False) if args.plan else None
    if args.validate and not args.plan:
        raise InputError("--validate checks the plan of --plan; add --plan")
    if args.validate:
        check_val()
    domain, problem = compile_model(model, world_choice(args, model))
    if args.dialect != "costs":
        domain, problem = _in_dialect(domain, problem, args.dialect)
    if args.dump == "pddl" or (args.out is None and planner is None):
        print(domain)
        print(problem, end="")
    if args.out is not None:
        out = Path(args.out)
        write_atomic(out / DOMAIN, domain)
        write_atomic(out / PROBLEM, problem)
        if args.dump != "pddl":  # on stderr when stdout is for the plan
            print(f"wrote {out / 'domain.pddl'} and {out / 'problem.pddl'}", file=sys.stderr if planner else sys.stdout)
    return _print_plan(planner, domain, problem, args) if planner else EXIT_OK


def _in_dialect(domain: str, problem: str, dialect: str) -> tuple[str, str]:
    """Compiled domain and problem texts in `dialect` (`pddl.dialect`)."""
    from ..pddl.dialect import DialectError, in_dialect
    from ..pddl.read import read_text
    from ..pddl.render import render_domain, render_problem

    d, p = read_text(domain), read_text(problem)
    try:
        return render_domain(in_dialect(d, dialect)), render_problem(in_dialect(p, dialect, d))
    except DialectError as e:
        raise InputError(str(e)) from None


def _print_plan(planner, domain: str, problem: str, args) -> int:
    """`compile --plan`: the plan on stdout in the standard form; 1 when there is none."""
    from ..pddl.planner import PlannerError
    from ..pddl.read import read_text

    try:
        found = planner.solve(read_text(domain), read_text(problem), validate=args.validate)
    except PlannerError as e:
        hint = " (--dialect strips has no negative preconditions)" if e.kind == "unsupported" and \
            args.dialect == "costs" else ""
        if e.kind in ("missing", "unknown", "unsupported"):
            raise InputError(f"{e}{hint}") from None
        print(f"cpsdsl: no plan: {e}", file=sys.stderr)
        return EXIT_FAIL
    print(found.text(), end="")
    return EXIT_OK


def _dump_ast(args) -> int:
    from ..lang.check import load_modules

    loaded = load_modules(Path(args.file), tuple(args.path or ()))
    if loaded.diags:
        raise LangError(loaded.diags, loaded.sources)
    for mod in loaded.modules:
        print(f"# {mod.file}")
        for item in mod.items:
            print(_plain_repr(item))
    return EXIT_OK


def _plain(x):
    """A model as YAML-safe data; members of the model's unions (groundings, terms,
    novelty changes) carry their kind, or the dump could not be read back."""
    from .. import model as m

    tagged = set(m.Grounding.__args__) | set(m.Term.__args__) | set(m.Change.__args__)
    if dataclasses.is_dataclass(x):
        fields = {f.name: _plain(getattr(x, f.name)) for f in dataclasses.fields(x) if f.compare}  # not the text
        return {"kind": type(x).__name__, **fields} if type(x) in tagged else fields
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    return x


def _plain_repr(item) -> str:
    """One AST item, without the source spans that make reprs unreadable."""
    if dataclasses.is_dataclass(item):
        if type(item).__name__ == "Name":
            return item.value
        if type(item).__name__ == "Number":
            return f"{item.value:g}"
        fields = [f"{f.name}={_plain_repr(getattr(item, f.name))}" for f in dataclasses.fields(item) if f.name != "span"]
        return f"{type(item).__name__}({', '.join(fields)})"
    if isinstance(item, tuple):
        return "(" + ", ".join(_plain_repr(i) for i in item) + ")"
    return repr(item)


def cmd_fmt_pddl(args) -> int:
    from ..pddl.diff import Trouble, load
    from ..pddl.read import PDDLError

    if args.dialect == "costs" and args.domain is None:
        return fmt_pddl_command(args.file)
    if args.dialect == "costs":
        raise InputError("--domain: only a problem in --dialect strips needs its domain")
    from ..pddl import ir
    from ..pddl.dialect import DialectError, in_dialect
    from ..pddl.render import render_domain, render_problem

    try:
        x = load(Path(args.file))
        domain = load(Path(args.domain)) if args.domain else None
        if domain is not None and not isinstance(domain, ir.DomainIR):
            raise InputError(f"--domain {args.domain}: not a domain")
        if isinstance(x, ir.DomainIR) and domain is not None:
            raise InputError(f"{args.file} is a domain; --domain is for a problem")
        if isinstance(x, ir.ProblemIR) and domain is None:
            raise InputError(f"{args.file} is a problem: --dialect strips needs its domain too (--domain FILE)")
        text = render_domain(in_dialect(x, args.dialect)) if isinstance(x, ir.DomainIR) else \
            render_problem(in_dialect(x, args.dialect, domain))
    except PDDLError as e:
        print(e.render(), file=sys.stderr)
        return EXIT_USAGE
    except (Trouble, DialectError) as e:
        raise InputError(str(e)) from None
    sys.stdout.write(text)
    return EXIT_OK


def cmd_diff(args) -> int:
    return diff_command(args.a, args.b, args.format, args.stat, None)


def diff_command(a: str, b: str | None, fmt: str = "human", stat: bool = False, color: bool | None = None) -> int:
    """`cpsdsl diff A [B]`: print the differences to stdout; 0 equal, 1 different, 2 trouble."""
    from rich.console import Console
    from rich.text import Text

    from ..pddl.diff import Trouble, as_json, compare, human_lines, stat_lines, unified_lines
    from ..pddl.read import PDDLError
    from ..rundir.layout import domains_to_compare
    from ..rundir.read import learned_meanings

    if fmt not in ("human", "unified", "json"):
        print(f"cpsdsl diff: error: unknown format `{fmt}` (human, unified or json)", file=sys.stderr)
        return 2
    try:
        path_a, path_b = domains_to_compare(a, b)
        report = compare(path_a, path_b, (learned_meanings(path_a.parent), learned_meanings(path_b.parent)))
    except (InputError, PDDLError, Trouble) as e:
        return _unread("diff", e)
    console = Console(file=sys.stdout, force_terminal=color, no_color=color is False, highlight=False, soft_wrap=True)
    if fmt == "json":
        print(as_json(report))
    elif stat:
        for line in stat_lines(report):
            print(line)
    elif fmt == "unified":
        for line in unified_lines(report):
            console.print(Text(line, style=_unified_style(line) or ""))
    else:
        for text in human_lines(report):
            console.print(text)
    return 0 if report.equal else 1


def fmt_pddl_command(path: str) -> int:
    """`cpsdsl fmt-pddl FILE`: print a domain or problem in canonical form; 2 if it cannot be read."""
    from ..pddl import ir
    from ..pddl.diff import Trouble, load
    from ..pddl.read import PDDLError
    from ..pddl.render import render_domain, render_problem

    try:
        x = load(Path(path))
    except (PDDLError, Trouble) as e:
        return _unread("fmt-pddl", e)
    sys.stdout.write(render_domain(x) if isinstance(x, ir.DomainIR) else render_problem(x))
    return 0


def _unread(command: str, e: Exception) -> int:
    """Say why `command` could not read its PDDL (a located error, or the trouble): exit 2."""
    from ..pddl.read import PDDLError

    print(e.render() if isinstance(e, PDDLError) else inert(f"cpsdsl {command}: error: {e}"), file=sys.stderr)
    return EXIT_USAGE


def cmd_lsp(args) -> int:
    try:
        from ..lsp import serve
    except ImportError as e:
        raise InputError(f"the language server needs pygls ({e}); pip install 'cpsdsl[lsp]'") from None
    serve()
    return EXIT_OK


def register(sub) -> None:
    """Add this group's commands to the `cpsdsl` parser's subcommands."""
    from ..new import DOMAINS
    from ..pddl.dialect import DIALECTS

    sp = sub.add_parser("new", help="write a scenario skeleton (NAME.cps and its symbolic rules) that checks and runs")
    sp.add_argument("name", help="the scenario's name (letters, digits, _): NAME.cps and NAME.rules.yaml")
    sp.add_argument("--domain", choices=DOMAINS, default="kitchen", help="the domain module it uses (default kitchen)")
    sp.add_argument("--out", metavar="DIR", default=".", help="the folder to write into (default: here)")
    sp.set_defaults(func=cmd_new)

    sp = sub.add_parser("check", help="validate scenarios and domain modules")
    sp.add_argument("files", nargs="+", metavar="file", help="scenarios (.cps) and domain modules (.cpsd)")
    sp.add_argument("--path", action="append", metavar="DIR", help="another folder to look for `use`d modules in")
    sp.add_argument("--strict", action="store_true", help="warnings are errors: exit 1 if there are any")
    sp.set_defaults(func=cmd_check)

    sp = sub.add_parser("fmt", help="rewrite scenarios and domain modules in the canonical layout")
    sp.add_argument("files", nargs="+", metavar="FILE", help="scenarios (.cps) and domain modules (.cpsd)")
    sp.add_argument("--check", action="store_true", help="write nothing; exit 1 if a file would change")
    sp.add_argument("--diff", action="store_true", help="write nothing; print what would change as a unified diff")
    sp.set_defaults(func=cmd_fmt)

    sp = sub.add_parser("compile", help="compile a scenario to PDDL (domain.pddl, problem.pddl)")
    scenario_args(sp)
    sp.add_argument("--out", metavar="DIR", help="write domain.pddl and problem.pddl here (default: print them)")
    sp.add_argument("--dump", choices=("ast", "model", "pddl"), help="show one stage of the compilation")
    sp.add_argument("--dialect", choices=DIALECTS, default="costs",
                    help="costs: PDDL as cpsdsl writes it (default); strips: no action costs, no negative "
                         "preconditions, for pyperplan, PDDLGym and other STRIPS tools (see docs/planners.md)")
    sp.add_argument("--plan", action="store_true", help="plan the compiled problem and print the plan")
    planner_args(sp, "--plan's planner")
    sp.set_defaults(func=cmd_compile)

    sp = sub.add_parser("fmt-pddl", help="print a PDDL file in cpsdsl's canonical form")
    sp.add_argument("file")
    sp.add_argument("--dialect", choices=DIALECTS, default="costs",
                    help="strips: without action costs and negative preconditions (see docs/planners.md)")
    sp.add_argument("--domain", metavar="FILE", help="--dialect strips of a problem: the problem's domain")
    sp.set_defaults(func=cmd_fmt_pddl)

    sp = sub.add_parser("diff", help="semantic diff of two PDDL domains or problems (or run directories)")
    sp.add_argument("a", help="a PDDL domain or problem file, or a run directory (alone: its domain.pddl against "
                              "its domain.learned.pddl, what the run learned)")
    sp.add_argument("b", nargs="?", help="the file or run directory to compare `a` with (a run directory: its "
                                         "domain.learned.pddl)")
    sp.add_argument("--format", choices=("human", "unified", "json"), default="human",
                    help="human: by category, variants named after their parents (default); unified: a unified "
                         "diff of the canonical texts; json: the report as data")
    sp.add_argument("--stat", action="store_true", help="one line per category")
    sp.set_defaults(func=cmd_diff)

    sp = sub.add_parser("lsp", help="the language server, on stdin/stdout (pip install 'cpsdsl[lsp]')")
    sp.add_argument("--stdio", action="store_true", help="accepted for editor clients that pass it; stdio is the only transport")
    sp.set_defaults(func=cmd_lsp)


def _unified_style(line: str) -> str | None:
    if line.startswith(("+++", "---")):
        return "bold"
    return {"+": "green", "-": "red", "@": "cyan"}.get(line[:1])
