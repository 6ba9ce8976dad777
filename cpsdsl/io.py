"""Writing outputs so that an interruption never leaves a half-written file,
reading input files (`read_input`: regular files only, with a size cap; the YAML
ones strictly, `load_yaml`), and the names of
the files a run directory holds (written by `cps.run`, read by `--knowledge`,
`diff`, the bench and its validator)."""

from __future__ import annotations

import errno
import os
import stat
import tempfile
from pathlib import Path


DOMAIN = "domain.pddl"  # the original domain, compiled from the scenario
PROBLEM = "problem.pddl"  # the problem in the world the run saw at time zero
LEARNED_DOMAIN = "domain.learned.pddl"  # Σ': the original actions and what was learned, with action costs
LEARNED_PROBLEM = "problem.learned.pddl"  # the problem for it (the total-cost metric)
LEARNED_MODULE = "learned.cpsd"  # the predicates the learner invented, in the scenario language (when it did)
CAMPAIGN = "campaign.json"  # `cpsdsl campaign`'s directory: one row per world, each run beside it
LESSONS = "lessons.json"  # the lessons of the learned domain and the cases they were drawn from (when there are)
CONTROLLERS = "controllers.yaml"  # M': every action's skill, base action, settings, cost, provenance
TRACE = "trace.jsonl"  # one record per event of the loop
SUMMARY = "summary.json"  # the run's measures
RUN_FILES = (DOMAIN, PROBLEM, LEARNED_DOMAIN, LEARNED_PROBLEM, CONTROLLERS, TRACE, SUMMARY)
PLANS = "plans"  # each episode's plan as the planner returned it, for validators and other tools
SCENARIO = "scenario.cps"  # the scenario's text as the run read it (absent for a model built otherwise)
REPORT = "report.html"  # `cpsdsl report RUN_DIR`, `cpsdsl run --report`; a bench's DIR/report.html too
MEDIA = "media"  # `--record` / `cpsdsl replay`: a video and a poster of each clip, and MEDIA_INDEX
MEDIA_INDEX = f"{MEDIA}/index.json"  # the clips, in the order they happened (cpsdsl.sim.record)


def plan_file(episode: int) -> str:
    """The run directory's file for episode `episode`'s plan: `plans/episode-003.plan`."""
    return f"{PLANS}/episode-{episode:03d}.plan"


def write_atomic(path: str | Path, text: str | bytes) -> None:
    """Write `text` (UTF-8) or bytes to a temporary file beside `path`, then rename it into place."""
    f = AtomicFile(path)
    try:
        with open(f.tmp, "wb") as out:
            out.write(text if isinstance(text, bytes) else text.encode("utf-8"))
            out.flush()
            os.fsync(out.fileno())
        f.commit()
    except BaseException:
        f.discard()
        raise


class AtomicFile:
    """A temporary file beside `path` for a writer to fill (`write_atomic`, a video encoder):
    `commit` renames it to `path`, `discard` removes it, so `path` is either absent or complete.
    It keeps `path`'s suffix, by which encoders pick a format, and has the mode `open` would
    give it (0666 less the umask): mkstemp's 0600 made results unreadable to a group sharing
    a machine."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{self.path.name}.", suffix=self.path.suffix, dir=self.path.parent)
        self.tmp = Path(tmp)
        try:
            os.fchmod(fd, 0o666 & ~_umask())
        finally:
            os.close(fd)

    def commit(self) -> None:
        os.replace(self.tmp, self.path)

    def discard(self) -> None:
        self.tmp.unlink(missing_ok=True)


def _umask() -> int:
    """The process's umask (reading it means setting it: set it straight back)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def append_line(path: str | Path, line: str) -> None:
    """Append one complete line (a record) and flush it to disk."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "a", encoding="utf-8", newline="\n") as f:
        f.write(line.rstrip("\n") + "\n")
        f.flush()
        os.fsync(f.fileno())


# The largest input files read (README, "Limits"): a scenario or module of the library is
# under 2 KB; a learned domain or a controllers.yaml of 10,000 actions is about 1.5 MB.
MAX_SOURCE_BYTES = 1 * 2**20  # .cps / .cpsd
MAX_YAML_BYTES = 8 * 2**20  # rules files, controllers.yaml; a run's summary.json, a media index
MAX_RECORDS_BYTES = 256 * 2**20  # trace.jsonl, trials.jsonl: a record a line (a long run writes a few MB)
_KINDS = {stat.S_IFIFO: "a FIFO", stat.S_IFCHR: "a character device",
          stat.S_IFBLK: "a block device", stat.S_IFSOCK: "a socket"}


class NotReadable(OSError):
    """An input path that is not a regular file, or one larger than cpsdsl reads: the CLI's
    OSError handler prints `cpsdsl: error: FILE: what` and exits 2.  `size` is the size of a
    file too large (None otherwise), for a reader that reports it its own way."""

    def __init__(self, path: str | Path, what: str, size: int | None = None):
        super().__init__(errno.EFBIG if size is not None else errno.EINVAL, what, str(path))
        self.size = size

    def __str__(self) -> str:
        return f"{self.filename}: {self.strerror}"


def read_input(path: str | Path, limit: int) -> bytes:
    """The bytes of the regular file `path`, at most `limit` of them: a FIFO is never opened
    (stat first; the open does not block either, should one appear in between), and /dev/zero,
    a directory or a file that grows is refused before it fills memory."""
    st = os.stat(path)
    if not stat.S_ISREG(st.st_mode):
        raise NotReadable(path, _not_regular(st.st_mode))
    fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_NOCTTY", 0))
    with os.fdopen(fd, "rb") as f:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):  # swapped after the stat
            raise NotReadable(path, _not_regular(st.st_mode))
        if st.st_size > limit:
            raise NotReadable(path, _too_large(st.st_size, limit), st.st_size)
        data = f.read(limit + 1)
    if len(data) > limit:  # a file that grew, or a /proc file whose size is 0
        raise NotReadable(path, _too_large(len(data), limit), len(data))
    return data


def _not_regular(mode: int) -> str:
    if stat.S_ISDIR(mode):
        return "is a directory"
    kind = _KINDS.get(stat.S_IFMT(mode))
    return f"not a regular file ({kind})" if kind else "not a regular file"


def _too_large(size: int, limit: int) -> str:
    return f"larger than the {limit / 2**20:g} MiB cpsdsl reads ({size / 2**20:.1f} MiB)"


def load_yaml(path: str | Path, limit: int = MAX_YAML_BYTES):
    """The plain data of a YAML input file (UTF-8, `read_input`), read strictly (`yamlin`:
    no aliases, no key twice).  Raises OSError, UnicodeDecodeError or yaml.YAMLError (`line 4,
    column 1: what`).  PyYAML is imported here, not with this module: `import cpsdsl` stays light."""
    from .yamlin import load

    return load(read_input(path, limit).decode("utf-8"))