"""Model -> PDDL IR: the domain and problem of a scenario.

`domain_ir` / `problem_ir` translate the model into the plain PDDL data of
`pddl.ir`; `initial_facts` grounds what the agent observes at time zero in the
nominal layout (the one part that needs `cpsdsl.ground`); `compile_model`
prints both with `pddl.render`.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from ..ground import Observer, nominal_snapshot
from ..model import LOCATION_TYPE, ROOT_TYPE, Fact, Literal, Model
from . import ir
from .render import render_domain, render_problem


def _var(name: str) -> str:
    return "?" + name


def literal_formula(lit: Literal, params: set[str]) -> ir.Formula:
    """A model literal as PDDL; parameter names become variables, the rest constants."""
    atom = ir.Atom(lit.predicate, tuple(_var(a) if a in params else a for a in lit.args))
    return atom if lit.positive else ir.Not(atom)


def action_ir(action, comment: tuple[str, ...] = ()) -> ir.ActionIR:
    names = {p.name for p in action.params}
    return ir.ActionIR(
        name=action.name,
        params=tuple((_var(p.name), p.type) for p in action.params),
        pre=ir.conjoin(literal_formula(lit, names) for lit in action.pre),
        eff=ir.conjoin(literal_formula(lit, names) for lit in action.eff),
        comment=comment,
    )


def domain_ir(model: Model, actions=None, extra_functions=(), objects: dict[str, str] | None = None) -> ir.DomainIR:
    """The domain of `model` (or of `actions` if given, e.g. a grown knowledge base).

    Names the actions use that are `objects` (default: the model's) become typed constants."""
    action_irs = tuple(action_ir(a) for a in model.actions) if actions is None else tuple(actions)
    types = [(t.name, t.parent) for t in model.types] + [(LOCATION_TYPE, ROOT_TYPE)]
    objects = model.objects() if objects is None else objects
    used = {arg for a in action_irs for f in (a.pre, a.eff) for atom in ir.atoms(f) for arg in atom.args}
    constants = tuple((c, objects[c]) for c in sorted(used) if not c.startswith("?") and c in objects)
    d = ir.DomainIR(
        name=model.domain,
        requirements=(),
        types=tuple(types),
        constants=constants,
        predicates=tuple((p.name, tuple((_var(x.name), x.type) for x in p.params)) for p in model.predicates),
        functions=tuple(extra_functions),
        actions=action_irs,
        comment=(f"domain {model.domain}, compiled by cpsdsl from {Path(model.source).name or model.name}",),
    )
    return replace(d, requirements=ir.requirements(d))


def initial_facts(model: Model, novelty: str | None) -> frozenset[Fact]:
    """What the agent would observe at time zero in the nominal layout of the world."""
    world = model.world(novelty)
    observed = Observer(world).observe(nominal_snapshot(world))
    return observed | frozenset(model.problem.init)


def problem_ir(model: Model, facts: frozenset[Fact], constants=(), goal_extra=(), metric=None, init_extra=(),
               objects: dict[str, str] | None = None) -> ir.ProblemIR:
    """A problem over `facts`, the model's goal, and `objects` (default: the model's) minus domain constants."""
    const = {c for c, _ in constants}
    goal = [literal_formula(g, set()) for g in model.problem.goal] + list(goal_extra)
    init = tuple(ir.Atom(f.predicate, f.args) for f in facts) + tuple(init_extra)
    objects = dict(model.objects() if objects is None else objects)
    objects.update(_missing_objects(model, objects, const, [*init, *(n for g in goal for n in ir.walk(g))]))
    return ir.ProblemIR(
        name=f"{model.name}-{model.novelty or 'original'}" if model.novelty else model.name,
        domain=model.domain,
        objects=tuple((o, t) for o, t in objects.items() if o not in const),
        init=init,
        goal=ir.conjoin(goal) or ir.And(()),
        metric=metric,
        comment=(f"problem {model.name}, world: {model.novelty or 'original'}",),
    )


def _missing_objects(model: Model, objects: dict[str, str], const: set[str], formulas) -> dict[str, str]:
    """Objects the goal or `init` names but the world lacks (a novelty removed them).

    PDDL needs every object declared; the removed entity has no facts, so it is
    declared with the most specific type its atoms require."""
    params = {p.name: [x.type for x in p.params] for p in model.predicates}
    wanted: dict[str, list[str]] = {}
    for f in formulas:
        if isinstance(f, ir.Atom) and f.predicate in params:
            for arg, t in zip(f.args, params[f.predicate]):
                if arg not in objects and arg not in const and not arg.startswith("?"):
                    wanted.setdefault(arg, []).append(t)
    return {o: max(ts, key=lambda t: len(model.type_chain(t))) for o, ts in wanted.items()}


def compile_model(model: Model, novelty: str | None) -> tuple[str, str]:
    """The domain and problem texts for `model` in the world of `novelty` (None = original)."""
    d = domain_ir(model)
    p = problem_ir(model.world(novelty), initial_facts(model, novelty), constants=d.constants)
    return render_domain(d), render_problem(p)
