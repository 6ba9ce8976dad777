"""Writing outputs so that an interruption never leaves a half-written file,
reading the YAML files cpsdsl takes as input (`load_yaml`), and the names of
the files a run directory holds (written by `cps.run`, read by `--knowledge`,
`diff`, the bench and its validator)."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import yaml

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
PLANS = "plans"  # each episode's plan as the planner returned it, for VAL and other tools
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


class SafeNoAliasLoader(yaml.SafeLoader):
    """YAML without anchors and aliases (and, as SafeLoader, no Python tags): cpsdsl
    never writes them, and an alias bomb expands a file of a few hundred bytes into
    gigabytes.  Refused where the alias stands, before anything is expanded."""

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            raise yaml.composer.ComposerError(None, None, "aliases are not allowed", event.start_mark)
        return super().compose_node(parent, index)


def load_yaml(path: str | Path):
    """The plain data of a YAML input file (UTF-8), read with `SafeNoAliasLoader`.

    Raises OSError, UnicodeDecodeError or yaml.YAMLError; YAML nested too deeply for
    the recursive parser (thousands of `[`) is a yaml.YAMLError too, not a RecursionError."""
    text = Path(path).read_text(encoding="utf-8")
    try:
        return yaml.load(text, Loader=SafeNoAliasLoader)  # safe: a SafeLoader, no aliases
    except RecursionError:
        raise yaml.YAMLError("nested too deeply") from None
