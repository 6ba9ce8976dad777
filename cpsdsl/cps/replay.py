"""`cpsdsl replay`: one episode or babbled variant of a finished run, simulated again and recorded.

The world is rebuilt as the run had it: the scenario's model (checked against
summary.json's `scenario_digest`), the run's novelty and jitter.  Every episode
of a run starts from the world at time zero and PyBullet's saved states are
exact, so an episode is its trace's steps run from a reset world with the
settings the trace records.  A variant ran from a failure context, which its
`aep` record names (`context_episode`, `context_step`): that episode's steps
before it run first, unfilmed.

Every step's outcome is compared with the trace's (atoms that became true and
false, expected effects missing, the controller's message, simulated seconds):
a replay that differs is a `ReplayMismatch` and its clip is not kept, so a
video in media/ is always of the run as it happened.
"""

from __future__ import annotations

import json
import re
from contextlib import contextmanager
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Callable

from .. import assets
from ..diagnostics import InputError
from ..model import Param
from ..rundir.layout import TRACE
from ..rundir.read import Event, RunDir, read_media, read_run
from .agent import Agent, Options
from .executor import fact_text, parse_literal
from .kb import KAction, KnowledgeBase
from .run import _settings as _checked_settings, load_knowledge, scenario_digest
from ..rundir.write import Trace

AEP = re.compile(r"(?P<name>[^(]+)\((?P<args>[^)]*)\)\[(?P<param>[^\]]+)\](?:#\d+)?(?:#probe)?(?:#array)?")  # incubate.AEP.__str__


class ReplayMismatch(Exception):
    """The replay is not the run: the scenario changed, or a step came out otherwise."""


@dataclass(frozen=True)
class Step:
    """One action to run again, and what the trace says came of it."""

    name: str
    args: tuple[str, ...]
    settings: dict
    record: Event  # the trace's `action` or `variant` record


@dataclass(frozen=True)
class Clip:
    """What a replay films: `setup` runs first unfilmed (a variant's failure context), then `steps`."""

    kind: str  # "episode" | "variant"
    episode: int
    action: str | None  # a variant's action
    variant: int | None  # a variant's number in the run, from 1
    setup: tuple[Step, ...]
    steps: tuple[Step, ...]

    def sim_s(self) -> float:
        return sum(s.record["sim_s"] for s in self.steps)


def plan_clip(run: RunDir, episode: int | None = None, variant: str | None = None) -> Clip:
    """The clip of episode `episode`, or of the variant `variant` (its number in the run, from 1,
    or the name of the action it was learned as), from the run's trace; InputError if there is none."""
    with _reading(run):
        return _plan_clip(run, episode, variant)


@contextmanager
def _reading(run: RunDir):
    """A record or entry that lacks a field or has one of the wrong kind (a hand-edited or
    foreign trace): InputError naming the directory, not a traceback."""
    try:
        yield
    except (KeyError, TypeError, ValueError, AttributeError) as e:
        raise InputError(f"{run.path}: not a run this cpsdsl can replay (trace.jsonl or controllers.yaml: "
                         f"{type(e).__name__} {' '.join(str(e).split())})") from None


def _plan_clip(run: RunDir, episode: int | None, variant: str | None) -> Clip:
    if episode is not None:
        return Clip("episode", episode, None, None, (), _episode_steps(run, episode))
    variants = run.of_type("variant")
    if variant.isdigit():
        k = int(variant)
        if not 1 <= k <= len(variants):
            raise InputError(f"{run.path}: no variant {k} (the run babbled {len(variants)})")
    else:
        learned = [e for e in run.of_type("learned") if e["action"] == variant]
        if not learned:
            names = ", ".join(e["action"] for e in run.of_type("learned")) or "none"
            raise InputError(f"{run.path}: no learned action `{variant}` (learned: {names}); or give a variant's number")
        k = sum(1 for v in variants if v.line < learned[0].line)  # the variant right before it was learned
        if not k:
            raise InputError(f"{run.path}: `{variant}` was not learned from a variant of this run")
    v = variants[k - 1]
    at = f"{run.path / TRACE}:{v.line}: `variant` record"
    aeps = [e for e in run.of_type("aep") if e.line < v.line and e["aep"] == v["aep"] and e.incubation == v.incubation]
    if not aeps:
        raise InputError(f"{at}: no `aep` record of {v['aep']!r} in incubation {v.incubation} before it, which would "
                         f"say where it ran from")
    aep = aeps[-1]
    if "context_step" not in aep.raw:
        raise InputError(f"{run.path}: its trace does not say where variants ran from (a run of an older cpsdsl): "
                         f"only its episodes can be replayed")
    m = AEP.fullmatch(v["aep"])
    if m is None:
        raise InputError(f"{at}: `aep` {v['aep']!r} is not an AEP, `action(arg, ...)[param]`")
    name, args = m["name"], tuple(a.strip() for a in m["args"].split(",") if a.strip())
    setup = _episode_steps(run, aep["context_episode"])[:aep["context_step"]]
    base = _settings(run, name)
    if isinstance(v["param"], list) != isinstance(v["value"], list):  # a joint search varies two, one value each
        raise InputError(f"{at}: `param` {json.dumps(v['param'])} and `value` {json.dumps(v['value'])} are not one "
                         f"value per parameter")
    varied = dict(zip(v["param"], v["value"])) if isinstance(v["param"], list) else {v["param"]: v["value"]}  # joint
    return Clip("variant", v.episode, name, k, setup, (Step(name, args, {**base, **varied}, v),))


def _episode_steps(run: RunDir, episode: int) -> tuple[Step, ...]:
    episodes = {e.episode: e for e in run.of_type("episode")}
    if episode not in episodes or episodes[episode]["plan"] is None:
        ran = [n for n, e in episodes.items() if e["plan"] is not None]
        raise InputError(f"{run.path}: no episode {episode} with a plan (the run has episodes "
                         f"{', '.join(map(str, ran)) or 'none'})")
    return tuple(Step(a["name"], tuple(a["args"]), a["params"], a) for a in run.of_type("action")
                 if a.episode == episode)


def _settings(run: RunDir, action: str) -> dict:
    entry = run.controllers.get(action)
    if not isinstance(entry, dict):
        raise InputError(f"{run.path}: controllers.yaml has no entry for `{action}`")
    return dict(entry["settings"])


def knowledge(model, run: RunDir) -> KnowledgeBase:
    """Every action the run could execute: the scenario's, those it started from (--knowledge:
    its domain.learned.pddl), and each it learned, from its `learned` record and controllers.yaml."""
    kb = load_knowledge(model, run.path) if "knowledge" in run.summary else KnowledgeBase.from_model(model)
    for e in run.of_type("learned"):
        entry = run.controllers.get(e["action"])
        if entry is None or any(len(p.split(": ")) != 2 for p in e["params"]):
            why = "controllers.yaml has no entry for it" if entry is None else "a parameter is not `name: type`"
            raise InputError(f"{run.path / TRACE}:{e.line}: `learned` record of `{e['action']}`: {why}")
        kb.actions[e["action"]] = KAction(
            e["action"], entry["base"], tuple(Param(*p.split(": ")) for p in e["params"]),
            tuple(map(parse_literal, e["pre"])), tuple(map(parse_literal, e["eff"])),
            tuple(entry["settings"].items()), tuple(entry.get("bound", {}).items()))
    return kb


def asset_roots(summary: dict, where: str = "summary.json") -> tuple[str, ...]:
    """The folders the run found its asset files in: a replay looks there too, so a scenario kept
    elsewhere (`--scenario RUN_DIR/scenario.cps`) still finds them; the digest says whether they
    are still the same files."""
    found = summary.get("assets", {})
    for entity, a in found.items():
        if not 0 < len(Path(a["file"]).parts) <= len(Path(a["path"]).parents):
            raise InputError(f"{where}: `assets`: `{entity}` was found at {a['path']!r}, which cannot hold "
                             f"its file {a['file']!r}")
    return tuple(dict.fromkeys(str(assets.root(a["file"], a["path"])) for a in found.values()))


class Replay:
    """A run read back with its scenario: the world model it ran in and every action it could
    execute; `film` rebuilds the world and runs a clip on the agent's executor (`Agent.run_action`)."""

    def __init__(self, run_dir: Path, scenario: Path | None = None, search_path: tuple[str, ...] = ()):
        from ..lang import load
        from ..jitter import apply_jitter
        from ..sim.record import FILMED

        self.run = run = read_run(run_dir)
        s = run.summary
        self.backend = s.get("backend", "pybullet")
        if self.backend not in FILMED:
            raise InputError(f"{run_dir}: a run in the {s['backend']} world; only a run in a physics world "
                             f"({' or '.join(FILMED)}) can be replayed and filmed")
        file = scenario or (Path(s["scenario_file"]) if s.get("scenario_file") else None)
        if file is None:
            raise InputError(f"{run_dir}: summary.json does not say which file the scenario was; give it with --scenario FILE")
        if not file.is_file():
            raise InputError(f"{file}: no such file (the run's scenario); give it with --scenario FILE")
        self.model = model = load(file, (*search_path, *asset_roots(s, str(run_dir / "summary.json"))))
        if model.name != s.get("scenario"):
            raise InputError(f"{file}: scenario `{model.name}`, but the run was of `{s.get('scenario')}`")
        if s.get("scenario_digest") not in (None, scenario_digest(model)):
            raise ReplayMismatch(f"{file} changed since the run ({run_dir}): what it says (bodies, places, actions, "
                                 f"novelties) is not what the run simulated, so a replay would not be the run")
        try:
            world_model = model.world(None if s.get("novelty") is None else model.check_novelty(s["novelty"]))
        except ValueError as e:
            raise InputError(f"{run_dir}/summary.json: {e}") from None
        with _reading(run):
            if s.get("jitter_seed") is not None:
                import numpy as np

                world_model = apply_jitter(world_model, np.random.default_rng(s["jitter_seed"]))
            self.kb = knowledge(model, run)
        self.world_model = world_model

    def film(self, clip: Clip, recording, on_frame: Callable[[int], None] | None = None,
             progress: Callable[[str], None] = lambda line: None) -> dict:
        """Run `clip` again and film its steps as `recording` (a `sim.record.Recording`) says, among
        the clips media/ already has; its index entry.  ReplayMismatch, and nothing kept, when a
        step's outcome is not the trace's; InputError for an index of another fps or size."""
        from ..sim.record import Recorder, read_index
        from ..world import backend_class

        unknown = sorted({s.name for s in (*clip.setup, *clip.steps)} - set(self.kb.actions))
        if unknown:
            raise InputError(f"{self.run.path}: the trace runs {', '.join(unknown)}, which neither the scenario, "
                             f"nor a `learned` record, nor domain.learned.pddl defines")
        for step in (*clip.setup, *clip.steps):  # the rule --knowledge holds controllers.yaml to
            _checked_settings(self.kb.base_action(self.kb[step.name]), {"settings": step.settings},
                              f"{self.run.path / TRACE}:{step.record.line}", step.name)
        read_media(self.run.path)  # the index, checked as `cpsdsl report` checks it
        index = read_index(self.run.path)
        if index is not None and (index["fps"], index["size"]) != (recording.fps, [recording.width, recording.height]):
            w, h = index["size"]
            raise InputError(f"{self.run.path / 'media'} was recorded at {index['fps']} fps, {w}x{h}: "
                             f"replay with --fps {index['fps']} --size {w}x{h}")
        world = backend_class(self.backend)(self.world_model)
        try:
            agent = Agent(self.model, world, Options(), Trace(None), kb=self.kb)
            recorder = Recorder(world, self.run.path, recording, index["clips"] if index else (), on_frame=on_frame)
            state = agent.reset_world()
            for step in clip.setup:
                state = self._check(agent, step, state, progress, "context")
            recorder.start(clip.kind, clip.episode, clip.action, clip.variant)
            try:
                for step in clip.steps:
                    state = self._check(agent, step, state, progress, "filmed")
            except BaseException:
                recorder.abort()
                raise
            return recorder.stop(clip.steps[0].record["verdict"] if clip.kind == "variant" else None)
        finally:
            world.close()

    def _check(self, agent: Agent, step: Step, state, progress, what: str):
        k = replace(agent.kb[step.name], settings=tuple(step.settings.items()))
        result, after, verdict = agent.run_action(k, step.args, state)
        rec = step.record
        if rec.type == "action":
            got = {"observed_adds": sorted(map(fact_text, after - state)),
                   "observed_deletes": sorted(map(fact_text, state - after)), "missing": list(verdict.missing),
                   "verdict": "ok" if verdict.ok else "fail", "message": verdict.message}
        else:
            got = {"missing": list(verdict.missing), "novel_adds": sorted(map(fact_text, verdict.unexpected.added)),
                   "novel_deletes": sorted(map(fact_text, verdict.unexpected.deleted)), "controller": verdict.message}
        got["sim_s"] = round(result.sim_s, 6)
        differs = {f: (rec.get(f), v) for f, v in got.items() if rec.get(f) != v}
        label = f"{step.name}({', '.join(step.args)})" + (f" [{rec['param']} = {rec['value']}]" if rec.type == "variant" else "")
        if differs:
            f, (want, have) = next(iter(differs.items()))
            raise ReplayMismatch(f"{self.run.path}: the replay differs from the trace at {label} (trace.jsonl line "
                                 f"{rec.line}): {f} {json.dumps(have)} instead of {json.dumps(want)}"
                                 + (f" (and {len(differs) - 1} more)" if len(differs) > 1 else ""))
        progress(f"{what} {label}: {rec['sim_s']:g} sim s, as in the trace")
        return after
