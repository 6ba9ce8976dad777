"""One run of a scenario: world, agent and run directory wired together.

Used by `cpsdsl run` and by the benchmark's trials.  Whatever happens (solved,
budget spent, Ctrl-C), the run directory ends consistent: the original and
learned domains, the problems, controllers.yaml, trace.jsonl, summary.json.
"""

from __future__ import annotations

import hashlib
import json
import time
from dataclasses import fields, is_dataclass, replace
from pathlib import Path

import numpy as np

from .. import events
from ..ground import WorldDiverged
from ..io import write_atomic
from ..rundir.layout import CAMPAIGN, CONTROLLERS, DOMAIN, LEARNED_DOMAIN, LEARNED_MODULE, LEARNED_PROBLEM, LESSONS, PROBLEM, SCENARIO, SUMMARY
from ..diagnostics import InputError
from ..model import LOCATION_TYPE, ROOT_TYPE, Literal, Model, Param
from ..pddl.validate import InvalidPDDL
from ..provenance import Provenance, named_after
from ..pddl import ir
from ..pddl.compile import domain_ir, problem_ir
from ..pddl.planner import resolve
from ..pddl.render import render_domain, render_problem
from ..jitter import apply_jitter
from ..world import DEFAULT_BACKEND, backend_class
from .agent import Agent, Options
from . import lessons
from .executor import literal_text
from .kb import TOTAL_COST, KAction, KnowledgeBase
from ..rundir.layout import FORMAT
from ..rundir.read import read_controllers
from ..rundir.write import Trace


def run_scenario(model: Model, novelty: str | None, options: Options, out_dir: Path | None,
                 view=None, knowledge: Path | None = None, jitter_seed: int | None = None,
                 emit: str = "informative", backend: str = DEFAULT_BACKEND, world_options: dict | None = None,
                 record=None) -> dict:
    """Run the CPS loop in the world of `novelty`; returns the summary (also written).

    `jitter_seed` draws the scenario's declared `jitter` into the world (bench trials); None keeps it nominal.
    `emit` is which learned actions domain.learned.pddl carries: "informative" or "all" (see `KnowledgeBase.domain`).
    `backend` names the world's simulator (`cpsdsl.world.BACKENDS`), `world_options` go to its constructor.
    `record` (a `sim.record.Recording`) films every episode and variant into the run directory's media/."""
    if record is not None:
        from ..sim.record import FILMED

        if backend not in FILMED or out_dir is None:
            raise InputError(f"a recording films a physics world ({' or '.join(FILMED)}) into a run directory"
                             + (f" (the {backend} world has nothing to show)" if backend not in FILMED else ""))
    World = backend_class(backend)
    start = time.perf_counter()
    trace = Trace(out_dir)
    if model.text:
        trace.write(SCENARIO, model.text)
    kb = load_knowledge(model, knowledge) if knowledge else KnowledgeBase.from_model(model)
    world_model = model.world(novelty)
    if jitter_seed is not None:
        world_model = apply_jitter(world_model, np.random.default_rng(jitter_seed))
    resolve(options.planner, costs=True)  # here, so that its warm translator starts while the world loads
    try:
        world = World(world_model, **(world_options or {}))
    except WorldDiverged as e:
        raise InputError(f"{model.source or model.name}: the world is not physical before any action ({e}); "
                         f"check the masses, sizes and positions of the scenario and its novelty") from None
    recorder = None
    if record is not None:
        from ..sim.record import Recorder

        recorder = Recorder(world, out_dir, record)
        view = filming(recorder, view)
    agent = Agent(model, world, options, trace, kb=kb, view=view)
    initial = world.observe()
    described = world.describe()
    seen = world.snapshot()  # what the camera shows at the start: learned predicates hold or not in it
    kb.ground(seen, world_model)
    interrupted: KeyboardInterrupt | None = None  # Ctrl-C, or SIGTERM as the CLI's `Terminated`
    rollouts = None
    try:
        rollouts = agent.rollouts = parallel_rollouts(options, backend, world_model, world_options or {}, record)
        summary = agent.run()
        if recorder is not None:
            recorder.stop()  # the last episode's clip
    except KeyboardInterrupt as e:
        interrupted = e
        summary = agent.summary()
    finally:
        if recorder is not None:
            recorder.abort()  # a clip cut short is not kept (nothing, if the run ended)
        if rollouts is not None:
            rollouts.close()
        world.close()
    merged = agent.teach(seen)  # a discovery kept once is named by its twin in the learned domain, no discovery not
    summary["success_actions"] = sorted({merged.get(n, n) for n in summary["success_actions"]} - {None})
    kb.ground(seen, world_model)
    summary["novelty"] = world_model.novelty
    summary["wall_s"] = time.perf_counter() - start
    summary["interrupted"] = interrupted is not None
    summary["backend"] = backend
    summary["world"] = described
    summary["scenario_file"] = str(Path(model.source).resolve()) if model.source and Path(model.source).is_file() else None
    summary["scenario_digest"] = scenario_digest(model)
    summary["assets"] = {e.name: {"file": e.shape.asset.file, "path": e.shape.asset.path}
                         for e in world_model.entities if e.shape.asset}
    summary["jitter_seed"] = jitter_seed
    if knowledge:
        summary["knowledge"] = str(knowledge)
    write_outputs(trace, model, world_model, agent.kb, initial, summary, emit)
    if interrupted is not None:
        raise interrupted  # the same one: the CLI's exit code tells SIGTERM from Ctrl-C
    return summary


def parallel_rollouts(options: Options, backend: str, world_model: Model, world_options: dict, record):
    """The worker pool of `--jobs N` (N > 1), or None: rollouts run here.  A recording films the
    run's own world, and a window shows it, so both keep every rollout in this process."""
    if options.jobs == 1 or record is not None or world_options.get("gui"):
        return None
    from .pool import Rollouts

    return Rollouts(options.jobs, backend, world_model, world_options)


def run_campaign(steps, options: Options, out_dir: Path, backend: str = DEFAULT_BACKEND,
                 world_options: dict | None = None, knowledge: Path | None = None) -> list[dict]:
    """Worlds one after another, each from the knowledge the previous one left (issue 22): `steps`
    are (model, novelty) pairs of one domain; step i runs into out_dir/NN-SCENARIO-WORLD, which is
    the knowledge after it.  Lessons are recomputed on all the cases so far (lessons.json), so one
    that a later world contradicts is revised.  Returns (and writes as campaign.json) one row a step."""
    rows = []
    for i, (model, novelty) in enumerate(steps, 1):
        run_dir = out_dir / f"{i:02d}-{model.name}-{novelty or 'original'}"
        summary = run_scenario(model, novelty, options, run_dir, knowledge=knowledge, backend=backend,
                               world_options=world_options)
        taught = lessons.read_evidence(run_dir / LESSONS)[0] if (run_dir / LESSONS).is_file() else ()
        rows.append({"step": i, "run_dir": run_dir.name, "scenario": model.name, "novelty": novelty,
                     "knowledge": knowledge.name if knowledge else None, "solved": summary["solved"],
                     "noe": summary["noe"], "success_actions": summary["success_actions"],
                     "lessons": [f"{a}: {literal_text(lit)}" for a, lit in taught]})
        knowledge = run_dir
    write_atomic(out_dir / CAMPAIGN, json.dumps({"steps": rows}, indent=2, sort_keys=True) + "\n")
    return rows


def filming(recorder, view=None):
    """The agent's events for `view`, cutting `recorder`'s clips on the way: an episode from
    its plan (the world just reset) to its failure or the run's end, a variant from the
    restored failure context (`babble`) to its verdict."""
    def on_event(e: events.Event) -> None:
        if isinstance(e, events.Episode) and e.plan is not None:
            recorder.start("episode", e.episode)
        elif isinstance(e, events.Babble):
            recorder.start("variant", e.episode, e.action)
        elif isinstance(e, events.Variant):
            recorder.stop(e.verdict)
        elif isinstance(e, events.Failure):
            recorder.stop()
        if view is not None:
            view(e)
    return on_event


def scenario_digest(model: Model) -> str:
    """SHA-256 of what the scenario says, not of its text or where it lies (comments, layout, the
    file's path and the source spans leave it alone): `cpsdsl replay` refuses a scenario that
    changed since the run."""
    def meaning(x):
        if is_dataclass(x):
            return type(x).__name__, tuple((f.name, meaning(getattr(x, f.name))) for f in fields(x)
                                           if f.name not in ("span", "source") and f.compare)  # not the text
        return tuple(map(meaning, x)) if isinstance(x, (tuple, list)) else x

    return hashlib.sha256(repr(meaning(model)).encode("utf-8")).hexdigest()


def write_outputs(trace: Trace, model: Model, world_model: Model, kb: KnowledgeBase, initial, summary: dict,
                  emit: str = "informative") -> None:
    d0 = domain_ir(model)
    trace.write(DOMAIN, render_domain(d0))
    facts = initial | frozenset(model.problem.init)
    module = lessons.module_text(kb)
    if module is not None:
        trace.write(LEARNED_MODULE, module)
    if kb.cases or kb.lessons:
        trace.write_json(LESSONS, lessons.evidence_json(kb))
    trace.write(PROBLEM, render_problem(problem_ir(world_model, facts, constants=d0.constants)))
    learned = kb.domain(costs=True, objects=world_model.objects(), emit=emit)
    learned = replace(learned, comment=learned.comment + kb.learned_header(emit))
    trace.write(LEARNED_DOMAIN, render_domain(learned))
    trace.write(LEARNED_PROBLEM, render_problem(problem_ir(
        world_model, facts | kb.facts, constants=learned.constants, metric="minimize (total-cost)",
        init_extra=(ir.InitNum(TOTAL_COST, 0.0),))))
    summary["learned_emitted"] = sum(1 for a in learned.actions if a.comment)
    summary["format"] = FORMAT
    trace.write(CONTROLLERS, kb.controllers_yaml())
    trace.write_json(SUMMARY, summary)


def load_knowledge(model: Model, run_dir: Path) -> KnowledgeBase:
    """K from a finished run: Σ' from its domain.learned.pddl, M' from controllers.yaml.

    Both files are checked against this scenario's domain before anything is used
    (InputError, one line naming the file and what is wrong): knowledge from another
    domain, a hand-edited file or a tampered one never runs as if it were sound."""
    from ..pddl.read import PDDLError, read_file

    domain_file, ctrl_file = run_dir / LEARNED_DOMAIN, run_dir / CONTROLLERS
    for f in (domain_file, ctrl_file):
        if not f.is_file():
            raise InputError(f"{f}: not a file (a --knowledge directory holds a finished run's outputs)")
    try:
        domain = read_file(domain_file)
    except PDDLError as e:
        raise InputError(e.render()) from None
    if not isinstance(domain, ir.DomainIR):
        raise InputError(f"{domain_file}: a problem (`{domain.name}`), not a domain")
    if domain.name != model.domain:
        raise InputError(f"{domain_file}: knowledge of domain `{getattr(domain, 'name', '?')}`, "
                         f"but this scenario's domain is `{model.domain}`")
    ctrl = read_controllers(ctrl_file)
    types = {t.name for t in model.types} | {LOCATION_TYPE, ROOT_TYPE}
    objects = {o for n in (None, *(x.name for x in model.novelties)) for o in model.world(n).objects()}  # any world's
    kb = KnowledgeBase(model)
    for pred in read_learned_predicates(run_dir, domain, model, types):
        kb.learn_predicate(pred)
    bases = {x.name for x in model.actions}
    for a in domain.actions:
        where = f"{domain_file}: action `{a.name}`"
        entry = ctrl.get(a.name)
        if not isinstance(entry, dict):  # the files disagree: blame the one whose name is out of place
            if a.name in bases or any(named_after(a.name, b) for b in bases):
                raise InputError(f"{ctrl_file}: no controller entry for action `{a.name}` of {domain_file.name}")
            raise InputError(f"{where}: neither an action of domain `{model.domain}` nor a variant of one, "
                             f"and {ctrl_file.name} has no entry for it")
        base = entry.get("base")
        if not isinstance(base, str) or base not in bases:
            raise InputError(f"{ctrl_file}: `{a.name}` runs base action `{base}`, which the domain does not have")
        params = tuple(Param(n.lstrip("?"), t) for n, t in a.params)
        for prm in params:
            if prm.type not in types:
                raise InputError(f"{where}: unknown type `{prm.type}`")
        pre = tuple(_literal(f, where) for f in ir.conjuncts(a.pre))
        eff = tuple(_literal(f, where) for f in ir.conjuncts(a.eff) if not isinstance(f, ir.Increase))
        kb.actions[a.name] = KAction(a.name, base, params, pre, eff, _settings(model.action(base), entry, ctrl_file, a.name),
                                     _words(entry.get("bound", {}), ctrl_file, a.name, "bound"),
                                     _provenance(entry, ctrl_file, a.name),
                                     _cost(entry.get("cost"), ctrl_file, a.name))
        if kb.actions[a.name].bound and {p for p, _ in kb.actions[a.name].bound} | {p.name for p in params} \
                != {p.name for p in model.action(base).params}:
            raise InputError(f"{ctrl_file}: `{a.name}` does not bind every parameter of `{base}`")
        strangers = [o for _, o in kb.actions[a.name].bound if o not in objects]
        if strangers:
            raise InputError(f"{ctrl_file}: `{a.name}` binds `{strangers[0]}`, which is no object of this scenario")
    if (run_dir / LESSONS).exists():  # a FIFO or folder there is an error, not knowledge silently left out
        try:
            kb.lessons, kb.cases, facts = lessons.read_evidence(run_dir / LESSONS)
        except (ValueError, OSError) as e:  # json's own errors are ValueErrors
            raise InputError(f"{run_dir / LESSONS}: {getattr(e, 'strerror', None) or ' '.join(str(e).split())}") from None
        strangers = sorted({a for a, _ in kb.lessons if a not in kb.actions} | (kb.cases.keys() - kb.actions.keys()))
        if strangers:
            raise InputError(f"{run_dir / LESSONS}: lessons of `{strangers[0]}`, which {domain_file.name} does not have")
        for name, cases in sorted(kb.cases.items()):  # a case is of the action's entity arguments, one each
            want = sum(p.type != LOCATION_TYPE for p in kb[name].params)
            odd = next((c for c in cases if len(c.entities) != want), None)
            if odd is not None:
                raise InputError(f"{run_dir / LESSONS}: a case of `{name}` on {len(odd.entities)} entities; "
                                 f"`{name}` takes {want}")
        for name, known in facts.items():  # every object's, not only those of the world problem.learned.pddl was of
            if name in kb.predicates:
                kb.learn_predicate(replace(kb.predicates[name], facts=known))
    missing = [x.name for x in model.actions if x.name not in kb.actions]
    if missing:
        raise InputError(f"{domain_file}: the domain's own action(s) {', '.join(missing)} are missing")
    try:
        kb.domain(costs=True)  # every literal of a declared predicate, of admissible types, over bound terms
    except InvalidPDDL as e:  # the first problem, and how many more (another scenario's knowledge has dozens)
        more = f" (and {len(e.problems) - 1} more)" if len(e.problems) > 1 else ""
        raise InputError(f"{domain_file}: not this domain's knowledge: {' '.join(e.problems[0].split())}{more}") from None
    except KeyError as e:
        raise InputError(f"{domain_file}: not this domain's knowledge: {' '.join(str(e).split())}") from None
    return kb


def read_learned_predicates(run_dir: Path, domain: ir.DomainIR, model: Model, types: set[str]):
    """The learned predicates a learned domain declares: an invented one with its grounding
    from learned.cpsd (read by the scenario language's checker), an object-level one with its
    facts from problem.learned.pddl (InputError naming the file if either is missing or wrong)."""
    from ..lang import LangError
    from ..pddl.read import PDDLError, read_file

    own = {p.name for p in model.predicates}
    declared = [(n, ps) for n, ps in domain.predicates if n not in own and n.startswith(lessons.PREFIX)]
    if not declared:  # any other predicate is no declared one: the domain's check says so
        return []
    module, problem_file = run_dir / LEARNED_MODULE, run_dir / LEARNED_PROBLEM
    try:
        groundings = lessons.read_module(module, model) if module.is_file() else {}
        problem = read_file(problem_file)
    except LangError as e:
        raise InputError(f"{module}: not a learned module of this domain ({' '.join(str(e).split())})") from None
    except (PDDLError, OSError) as e:
        raise InputError(e.render() if isinstance(e, PDDLError) else f"{problem_file}: {e}") from None
    out = []
    for name, params in declared:
        if not all(t in types for _, t in params):
            raise InputError(f"{run_dir / LEARNED_DOMAIN}: learned predicate `{name}` is over a type domain "
                             f"`{model.domain}` does not have")
        ps = tuple(Param(n.lstrip("?"), t) for n, t in params)
        if name in groundings:
            out.append(lessons.LearnedPredicate(name, ps, groundings[name]))
        else:
            facts = frozenset(f.args for f in getattr(problem, "init", ()) if isinstance(f, ir.Atom) and f.predicate == name)
            out.append(lessons.LearnedPredicate(name, ps, facts=facts))
    return out


def _settings(base, entry: dict, path: Path, name: str) -> tuple:
    settings = entry.get("settings")
    if not isinstance(settings, dict):
        raise InputError(f"{path}: `{name}` has no `settings` mapping")
    known = {sp.name: sp for sp in base.controller.params}
    if set(settings) != set(known):  # keys YAML read as numbers or bytes are no parameter names either
        raise InputError(f"{path}: `{name}` sets {sorted(map(str, settings))}, but `{base.name}` has {sorted(known)}")
    for key, value in settings.items():
        sp = known[key]
        if sp.kind == "discrete":
            ok = value in sp.choices
        else:
            ok = isinstance(value, (int, float)) and not isinstance(value, bool) and sp.lower <= value <= sp.upper
        if not ok:
            raise InputError(f"{path}: `{name}`'s {key} = {value!r} is not a value of `{base.name}.{key}`")
    return tuple((k, float(v) if known[k].kind != "discrete" else v) for k, v in settings.items())


def _words(mapping, path: Path, name: str, what: str) -> tuple:
    if not isinstance(mapping, dict) or not all(isinstance(k, str) and isinstance(v, (str, int, float))
                                                and "\n" not in str(v) and "\r" not in str(v)
                                                for k, v in mapping.items()):
        raise InputError(f"{path}: `{name}`'s {what} must map names to one-line words")
    return tuple((k, str(v)) for k, v in mapping.items())


def _provenance(entry: dict, path: Path, name: str) -> Provenance | None:
    if "provenance" not in entry:
        return None
    try:
        return Provenance.from_pairs(dict(_words(entry["provenance"], path, name, "provenance")))
    except ValueError as e:
        raise InputError(f"{path}: `{name}`'s {e}") from None


MAX_COST = 1_000_000  # cpsdsl writes 1 and 10; Fast Downward refuses costs beyond a 32-bit int


def _cost(value, path: Path, name: str) -> int:
    if not isinstance(value, int) or isinstance(value, bool) or not 0 <= value <= MAX_COST:
        raise InputError(f"{path}: `{name}`'s cost must be a whole number in [0, {MAX_COST:,}], not {value!r}")
    return value


def _literal(f, where: str) -> Literal:
    positive = not isinstance(f, ir.Not)
    atom = f if positive else f.body
    if not isinstance(atom, ir.Atom):
        raise InputError(f"{where}: only conjunctions of literals can be learned, not {type(atom).__name__.lower()}")
    return Literal(atom.predicate, tuple(a.lstrip("?") for a in atom.args), positive)
