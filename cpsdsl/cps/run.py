"""One run of a scenario: world, agent and run directory wired together.

Used by `cpsdsl run` and by the benchmark's trials.  Whatever happens (solved,
budget spent, Ctrl-C), the run directory ends consistent: the original and
learned domains, the problems, controllers.yaml, trace.jsonl, summary.json.
"""

from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import yaml

from ..ground import WorldDiverged
from ..lang.diagnostics import InputError
from ..model import Literal, Model, Param
from ..pddl import ir
from ..pddl.emit import domain_ir, problem_ir, render_domain, render_problem
from ..sim.jitter import apply_jitter
from .agent import Agent, Options
from .kb import TOTAL_COST, KAction, KnowledgeBase
from .trace import Trace


def run_scenario(model: Model, novelty: str | None, options: Options, out_dir: Path | None,
                 view=None, knowledge: Path | None = None, gui: bool = False, jitter_seed: int | None = None,
                 emit: str = "informative") -> dict:
    """Run the CPS loop in the world of `novelty`; returns the summary (also written).

    `jitter_seed` draws the scenario's declared `jitter` into the world (bench trials); None keeps it nominal.
    `emit` is which learned actions domain.learned.pddl carries: "informative" or "all" (see `KnowledgeBase.domain`)."""
    World = import_world()
    start = time.perf_counter()
    trace = Trace(out_dir)
    kb = load_knowledge(model, knowledge) if knowledge else KnowledgeBase.from_model(model)
    world_model = model.world(novelty)
    if jitter_seed is not None:
        world_model = apply_jitter(world_model, np.random.default_rng(jitter_seed))
    try:
        world = World(world_model, gui=gui)
    except WorldDiverged as e:
        raise InputError(f"{model.source or model.name}: the world is not physical before any action ({e}); "
                         f"check the masses, sizes and positions of the scenario and its novelty") from None
    agent = Agent(model, world, options, trace, kb=kb, view=view)
    initial = world.observe()
    interrupted = False
    try:
        summary = agent.run()
    except KeyboardInterrupt:
        interrupted = True
        summary = agent.summary()
    finally:
        world.close()
    summary["wall_s"] = time.perf_counter() - start
    summary["interrupted"] = interrupted
    if knowledge:
        summary["knowledge"] = str(knowledge)
    write_outputs(trace, model, world.model, agent.kb, initial, summary, emit)
    if interrupted:
        raise KeyboardInterrupt
    return summary


def import_world():
    """The simulator class, imported only when a world is needed, and without
    pybullet's build banner (stdout must carry exactly the summary under --json)."""
    import ctypes
    import os
    import sys

    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 1)
            os.dup2(null.fileno(), 2)
            from ..sim.world import World

            ctypes.CDLL(None).fflush(None)  # the banner sits in C's stdio buffer until flushed
    finally:
        for fd, copy in zip((1, 2), saved):
            os.dup2(copy, fd)
            os.close(copy)
    return World


def write_outputs(trace: Trace, model: Model, world_model: Model, kb: KnowledgeBase, initial, summary: dict,
                  emit: str = "informative") -> None:
    d0 = domain_ir(model)
    trace.write("domain.pddl", render_domain(d0))
    facts = initial | frozenset(model.problem.init)
    trace.write("problem.pddl", render_problem(problem_ir(world_model, facts, constants=d0.constants)))
    learned = kb.domain(costs=True, objects=world_model.objects(), emit=emit)
    learned = replace(learned, comment=learned.comment + kb.learned_header(emit))
    trace.write("domain.learned.pddl", render_domain(learned))
    trace.write("problem.learned.pddl", render_problem(problem_ir(
        world_model, facts, constants=learned.constants, metric="minimize (total-cost)",
        init_extra=(ir.InitNum(TOTAL_COST, 0.0),))))
    summary["learned_emitted"] = sum(1 for a in learned.actions if a.comment)
    trace.write("controllers.yaml", kb.controllers_yaml())
    trace.write_json("summary.json", summary)


def load_knowledge(model: Model, run_dir: Path) -> KnowledgeBase:
    """K from a finished run: Σ' from its domain.learned.pddl, M' from controllers.yaml."""
    from ..pddl.read import read_file

    domain = read_file(run_dir / "domain.learned.pddl")
    ctrl = yaml.safe_load((run_dir / "controllers.yaml").read_text())["controllers"]
    kb = KnowledgeBase(model)
    for a in domain.actions:
        entry = ctrl[a.name]
        params = tuple(Param(n.lstrip("?"), t) for n, t in a.params)
        pre = tuple(_literal(f) for f in ir.conjuncts(a.pre))
        eff = tuple(_literal(f) for f in ir.conjuncts(a.eff) if not isinstance(f, ir.Increase))
        prov = tuple((k, str(v)) for k, v in entry.get("provenance", {}).items())
        kb.actions[a.name] = KAction(a.name, entry["base"], params, pre, eff, tuple(entry["settings"].items()),
                                     tuple(entry.get("bound", {}).items()), prov, int(entry["cost"]))
    return kb


def _literal(f) -> Literal:
    positive = not isinstance(f, ir.Not)
    atom = f if positive else f.body
    return Literal(atom.predicate, tuple(a.lstrip("?") for a in atom.args), positive)

