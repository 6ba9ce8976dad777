"""lark LALR parsers whose tables are built once per machine, not once per process.

Building the LALR tables takes about 0.4 s for the scenario grammar and 0.3 s for the PDDL
grammar, and every `cpsdsl` command paid it before doing anything (as did each of the test
suite's hundreds of processes).  The built parser is kept with lark's own `save` in a file named
by a digest of the grammar, the options and lark's version, written whole or not at all
(`io.write_atomic`: two commands starting at once each write a complete file); a file that
cannot be loaded is built and written again.  The file is a pickle, so it is only kept in a
folder no one else can write: `$XDG_CACHE_HOME/cpsdsl` (by default `~/.cache/cpsdsl`), made with
mode 0700 and used only while it is this user's and not writable by group or others.  Where
there is no such folder the tables are built as before.
"""

from __future__ import annotations

import hashlib
import io
import os
from pathlib import Path

import lark

from .io import write_atomic


def lalr(grammar: str, **options) -> lark.Lark:
    """`lark.Lark(grammar, parser="lalr", **options)`, read from the cache when it was built
    before for this grammar, these options and this lark."""
    folder = cache_folder()
    if folder is None:
        return lark.Lark(grammar, parser="lalr", **options)
    key = hashlib.sha256(f"{lark.__version__}\n{sorted(options.items())!r}\n{grammar}".encode()).hexdigest()[:24]
    path = folder / f"lark-{key}.pickle"
    try:
        with open(path, "rb") as f:
            return lark.Lark.load(f)
    except Exception:  # missing, cut short, or from another lark: built again below
        pass
    parser = lark.Lark(grammar, parser="lalr", **options)
    data = io.BytesIO()
    parser.save(data)
    try:
        write_atomic(path, data.getvalue())
    except OSError:  # a full disk: the next command builds it again
        pass
    return parser


def cache_folder() -> Path | None:
    """The private cache folder, made if missing; None where it cannot be made or is not private."""
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    folder = Path(base, "cpsdsl")
    try:
        folder.mkdir(mode=0o700, parents=True, exist_ok=True)
        st = folder.stat()
    except OSError:
        return None
    uid = getattr(os, "getuid", lambda: st.st_uid)()
    return folder if st.st_uid == uid and not st.st_mode & 0o022 else None
