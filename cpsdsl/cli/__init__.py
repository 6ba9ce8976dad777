"""The `cpsdsl` command: subcommands that wire the stages together (`run` and `campaign` through
the public API, `cpsdsl.api`), one module per group
(`authoring`: text in and out; `runs`: a world run; `bench`: many runs), each adding its
commands with `register(sub)`; `common`: what they share.

No logic lives here beyond argument handling and exit codes:
0 success / equal, 1 errors in the input / not solved / different,
2 usage or I/O trouble.  Errors are printed, never raised as tracebacks
(set CPSDSL_DEBUG=1 to see one for an internal error).
"""

from __future__ import annotations

import argparse
import os
import sys

from ..diagnostics import InputError, LangError, Terminated, inert, terminate
from ..diagnostics import interrupted_exit as _interrupted
from . import authoring, bench, runs
from .common import EXIT_FAIL, EXIT_INTERNAL, EXIT_OK, EXIT_USAGE, Parser

GROUPS = (authoring, runs, bench)  # in the order `cpsdsl --help` lists their commands


def build_parser() -> argparse.ArgumentParser:
    from .. import __version__

    p = Parser(prog="cpsdsl", description="Creative problem solving by behaviour babbling (Gizzi et al.), as a tool.")
    p.add_argument("--version", action="version", version=f"cpsdsl {__version__}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=Parser)
    for group in GROUPS:
        group.register(sub)
    for command in sub.choices.values():  # a mistyped option is answered with the command's own usage (`main`)
        command.set_defaults(command_parser=command)
    return p


def main(argv: list[str] | None = None) -> int:
    import signal

    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    if extra:  # the command's own usage, not the top level's: its options are what was mistyped
        args.command_parser.error(f"unrecognized arguments: {' '.join(extra)}")
    signal.signal(signal.SIGTERM, terminate)
    try:
        return args.func(args)
    except LangError as e:
        print(e.render(), file=sys.stderr)
        return EXIT_FAIL
    except InputError as e:
        print(inert(f"cpsdsl: error: {e}"), file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt as e:
        print("cpsdsl: interrupted" if not isinstance(e, Terminated) else "cpsdsl: terminated", file=sys.stderr)
        return _interrupted(e)
    except BrokenPipeError:
        return EXIT_OK
    except OSError as e:  # I/O trouble the stages did not name: an --out that is a file, a full disk, ...
        where = f"{e.filename}: " if e.filename else ""
        print(inert(f"cpsdsl: error: {where}{e.strerror or e}"), file=sys.stderr)
        return EXIT_USAGE
    except Exception as e:  # the last line of defence: a message, not a traceback
        if os.environ.get("CPSDSL_DEBUG"):
            raise
        print(inert(f"cpsdsl: internal error: {type(e).__name__}: {e} (set CPSDSL_DEBUG=1 for details)"), file=sys.stderr)
        return EXIT_INTERNAL
