"""A run directory's layout: the names of its files, its format number, and which of its
files a command means when it is given the directory (`diff RUN_DIR`).  Written by the
agent (`rundir.write`, `cps.run`), the recorder (`sim.record`) and the bench; read by
`rundir.read`, `--knowledge`, `diff`, pages and the bench.  docs/run-directory.md is the
specification; a test holds the two to each other."""

from __future__ import annotations

from pathlib import Path

from ..diagnostics import InputError

# The run directory's format, written as summary.json's `format`; what bumps it: docs/run-directory.md.
FORMAT = 1
MEDIA_FORMAT = 1  # media/index.json's `format`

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


def domains_to_compare(a: str, b: str | None) -> tuple[Path, Path]:
    """The two files `cpsdsl diff A [B]` compares: `diff RUN_DIR` that run's domain.pddl and
    its domain.learned.pddl; otherwise each argument that is a directory stands for its
    learned domain.  InputError when a run directory lacks the file."""
    pa = Path(a)
    if b is None:
        if not pa.is_dir():
            raise InputError(f"{a}: give a second file to compare with, or a run directory")
        return _in_run(pa, DOMAIN), _in_run(pa, LEARNED_DOMAIN)
    pb = Path(b)
    return (_in_run(pa, LEARNED_DOMAIN) if pa.is_dir() else pa, _in_run(pb, LEARNED_DOMAIN) if pb.is_dir() else pb)


def _in_run(run: Path, name: str) -> Path:
    path = run / name
    if not path.is_file():
        raise InputError(f"{run}: a run directory should contain {name}, and this one does not")
    return path
