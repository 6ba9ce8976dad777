"""Fast Downward's translator kept warm: a fork server (run by `pddl.planner`, never imported by it).

A plan's translator run was a fresh Python that imported the translator (0.1 s of CPU, and
0.3-0.5 s of wall on the loaded machine: most of a PyBullet run's planning).  This process
imports it once; for each request it forks a child that does what `python -S -m
fast_downward.translate DOMAIN PROBLEM` does in the request's scratch folder (its `__main__` run
again, argv set, stdout and stderr to files there) and exits with its code.  So every
translation starts from the state the imports left, none from the last one's, and a timeout
kills exactly that child.

Run as `python -S translate_server.py` with Fast Downward's build folder on PYTHONPATH (the
translator needs nothing else: no cpsdsl, no site-packages).  Protocol, one line each way per
step, on stdin and stdout: the parent writes `{"cwd": ..., "argv": [...]}` (JSON); this answers
`pid N` when the child runs, then `exit CODE` (`os.waitstatus_to_exitcode`: -9 if killed).  At
the end of stdin (its parent gone, however it ended) it kills a running child and exits.
"""

from __future__ import annotations

import importlib
import json
import os
import runpy
import select
import signal
import sys

OUT, ERR = "translate.out", "translate.err"  # the child's stdout and stderr, in its scratch folder


def _child(request: dict, keep: tuple[int, ...]) -> None:
    """The translator as its own process would run it, in the request's folder; never returns."""
    code = 1
    try:
        for fd in keep:
            os.close(fd)
        signal.signal(signal.SIGINT, signal.SIG_DFL)
        os.chdir(request["cwd"])
        for fd, name in ((1, OUT), (2, ERR)):
            f = os.open(name, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
            os.dup2(f, fd)
            os.close(f)
        sys.stdout = open(1, "w", closefd=False)
        sys.stderr = open(2, "w", closefd=False)
        sys.argv = ["translate", *request["argv"]]
        code = 0
        runpy.run_module("fast_downward.translate", run_name="__main__", alter_sys=True)
    except SystemExit as e:  # as the interpreter reports it: None 0, an int itself, else printed and 1
        if e.code is None or isinstance(e.code, int):
            code = e.code or 0
        else:
            print(e.code, file=sys.stderr)
            code = 1
    except BaseException:
        import traceback

        traceback.print_exc()
        code = 1
    finally:
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except Exception:
                pass
        os._exit(code)


def _wait(pid: int, stdin: int) -> int:
    """The child's exit code; if stdin ends (or says anything) first, the child is killed."""
    if hasattr(os, "pidfd_open"):
        pidfd = os.pidfd_open(pid)
        try:
            ready, _, _ = select.select([stdin, pidfd], [], [])
            if stdin in ready and pidfd not in ready:
                os.kill(pid, signal.SIGKILL)
        finally:
            os.close(pidfd)
    return os.waitstatus_to_exitcode(os.waitpid(pid, 0)[1])


def serve() -> None:
    """Import the translator once, then fork a child per request until stdin ends."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent stops its children itself
    if sys.path and sys.path[0] == os.path.dirname(os.path.abspath(__file__)):
        del sys.path[0]  # cpsdsl's pddl modules are not the translator's to import
    for name in ("main", "options", "pddl_parser"):  # what the translator's __main__ imports (that module
        importlib.import_module(f"fast_downward.translate.{name}")  # itself runs, as `-m` runs it, in each child)
    importlib.import_module("traceback")

    stdin, stdout = sys.stdin.fileno(), sys.stdout.fileno()
    reader = os.fdopen(stdin, "rb", buffering=0, closefd=False)
    pending = b""
    while True:
        while b"\n" not in pending:
            chunk = reader.read(65536)
            if not chunk:
                return
            pending += chunk
        line, pending = pending.split(b"\n", 1)
        pid = os.fork()
        if pid == 0:
            _child(json.loads(line), (stdin, stdout))
        os.write(stdout, b"pid %d\n" % pid)
        os.write(stdout, b"exit %d\n" % _wait(pid, stdin))


if __name__ == "__main__":
    try:
        serve()
    except (BrokenPipeError, KeyboardInterrupt):
        pass
