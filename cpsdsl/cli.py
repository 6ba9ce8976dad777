"""The `cpsdsl` command: subcommands that wire the stages together.

No logic lives here beyond argument handling and exit codes:
0 success / equal, 1 errors in the input / not solved / different,
2 usage or I/O trouble.  Errors are printed, never raised as tracebacks
(set CPSDSL_DEBUG=1 to see one for an internal error).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
from pathlib import Path

from .lang import InputError, LangError

EXIT_OK, EXIT_FAIL, EXIT_USAGE, EXIT_INTERNAL = 0, 1, 2, 3


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # argparse's own usage errors exit 2, as ours do
        self.print_usage(sys.stderr)
        print(f"cpsdsl: error: {message}", file=sys.stderr)
        raise SystemExit(EXIT_USAGE)


def _load(args):
    from .lang import load

    return load(args.file, tuple(args.path or ()))


def _world_choice(args, model) -> str | None:
    """--original -> None; --novelty NAME -> NAME; default: the scenario's first novelty."""
    if getattr(args, "original", False):
        return None
    name = getattr(args, "novelty", None)
    if name is None:
        return model.default_novelty()
    known = [n.name for n in model.novelties]
    if name not in known:
        raise InputError(f"{args.file}: no novelty `{name}`" + (f" (it has: {', '.join(known)})" if known else " (it has none)"))
    return name


def cmd_check(args) -> int:
    model = _load(args)
    n = len(model.novelties)
    print(f"{args.file}: ok ({len(model.actions)} actions, {len(model.predicates)} predicates, "
          f"{len(model.entities)} entities, {n} novelt{'y' if n == 1 else 'ies'})")
    return EXIT_OK


def cmd_compile(args) -> int:
    from .io import write_atomic
    from .pddl.emit import compile_model

    if args.dump == "ast":
        return _dump_ast(args)
    model = _load(args)
    if args.dump == "model":
        import yaml

        print(yaml.safe_dump(_plain(dataclasses.asdict(model)), sort_keys=False, width=120), end="")
        return EXIT_OK
    domain, problem = compile_model(model, _world_choice(args, model))
    if args.dump == "pddl" or args.out is None:
        print(domain)
        print(problem, end="")
        if args.out is None:
            return EXIT_OK
    out = Path(args.out)
    write_atomic(out / "domain.pddl", domain)
    write_atomic(out / "problem.pddl", problem)
    if args.dump != "pddl":
        print(f"wrote {out / 'domain.pddl'} and {out / 'problem.pddl'}")
    return EXIT_OK


def _dump_ast(args) -> int:
    from .lang.check import load_modules

    loaded = load_modules(Path(args.file), tuple(args.path or ()))
    if loaded.diags:
        raise LangError(loaded.diags, loaded.sources)
    for mod in loaded.modules:
        print(f"# {mod.file}")
        for item in mod.items:
            print(_plain_repr(item))
    return EXIT_OK


def _plain(x):
    """dataclasses.asdict output made YAML-safe (tuples -> lists)."""
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items()}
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


def cmd_diff(args) -> int:
    from .pddl.diff import diff_command

    return diff_command(args.a, args.b, args.format, args.stat, None)


def cmd_fmt_pddl(args) -> int:
    from .pddl.diff import fmt_command

    return fmt_command(args.file)


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="cpsdsl", description="Creative problem solving by behaviour babbling (Gizzi et al.), as a tool.")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    def scenario_args(sp, worlds=True):
        sp.add_argument("file", help="a scenario (.cps) or domain module (.cpsd)")
        sp.add_argument("--path", action="append", metavar="DIR", help="another folder to look for `use`d modules in")
        if worlds:
            g = sp.add_mutually_exclusive_group()
            g.add_argument("--original", action="store_true", help="the world without its novelty")
            g.add_argument("--novelty", metavar="NAME", help="the world with this novelty (default: the first)")

    sp = sub.add_parser("check", help="validate a scenario or domain module")
    scenario_args(sp, worlds=False)
    sp.set_defaults(func=cmd_check)

    sp = sub.add_parser("compile", help="compile a scenario to PDDL (domain.pddl, problem.pddl)")
    scenario_args(sp)
    sp.add_argument("--out", metavar="DIR", help="write domain.pddl and problem.pddl here (default: print them)")
    sp.add_argument("--dump", choices=("ast", "model", "pddl"), help="show one stage of the compilation")
    sp.set_defaults(func=cmd_compile)

    sp = sub.add_parser("diff", help="semantic diff of two PDDL domains or problems (or run directories)")
    sp.add_argument("a")
    sp.add_argument("b", nargs="?")
    sp.add_argument("--format", choices=("human", "unified", "json"), default="human")
    sp.add_argument("--stat", action="store_true", help="one line per category")
    sp.set_defaults(func=cmd_diff)

    sp = sub.add_parser("fmt-pddl", help="print a PDDL file in cpsdsl's canonical form")
    sp.add_argument("file")
    sp.set_defaults(func=cmd_fmt_pddl)
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except LangError as e:
        print(e.render(), file=sys.stderr)
        return EXIT_FAIL
    except InputError as e:
        print(f"cpsdsl: error: {e}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("cpsdsl: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return EXIT_OK
    except Exception as e:  # the last line of defence: a message, not a traceback
        if os.environ.get("CPSDSL_DEBUG"):
            raise
        print(f"cpsdsl: internal error: {type(e).__name__}: {e} (set CPSDSL_DEBUG=1 for details)", file=sys.stderr)
        return EXIT_INTERNAL
