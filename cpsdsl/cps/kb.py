"""The knowledge base K = (Σ, M): PDDL actions and their controller settings.

Σ starts as the model's actions; every accepted variant joins it as a new
PDDL action (e.g. `push_rate_76_5`) that runs its parent's skill with its own
setting (its entry of M).  The same object writes the learned domain
(`domain.learned.pddl`) and the controllers file (`controllers.yaml`).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import yaml

from ..model import Action, Literal, Model, Param
from ..provenance import Provenance
from ..pddl import ir
from ..pddl.compile import domain_ir, literal_formula
from ..pddl.validate import check_domain

COST_BASE = 10  # every action of the original domain
COST_PREFERRED = 1  # a variant that succeeded where its parent failed
TRIED = "cps_tried"  # nullary predicate forcing an untried action into the next plan
HERE = "cps_here"  # the arguments a forced action was discovered on: it is tried there, not elsewhere
TOTAL_COST = ir.Atom("total-cost")


@dataclass(frozen=True)
class KAction:
    """One action of Σ together with its controller setting in M."""

    name: str
    base: str  # the model action whose controller (skill and roles) runs it
    params: tuple[Param, ...]
    pre: tuple[Literal, ...]
    eff: tuple[Literal, ...]
    settings: tuple[tuple[str, float | str], ...]
    bound: tuple[tuple[str, str], ...] = ()  # base parameters fixed to constants (a specialised variant)
    provenance: Provenance | None = None  # None: an action of the original domain
    cost: int = COST_BASE

    @property
    def learned(self) -> bool:
        return self.provenance is not None

    @property
    def parent(self) -> str:
        return self.provenance.parent if self.provenance else self.name

    def setting(self) -> dict[str, float | str]:
        return dict(self.settings)

    def same_as(self, other: "KAction") -> bool:
        """The same PDDL action and controller, whatever its name, cost and provenance."""
        keys = ("base", "params", "pre", "eff", "settings", "bound")
        return all(getattr(self, key) == getattr(other, key) for key in keys)

    def base_args(self, base: Action, args: tuple[str, ...]) -> tuple[str, ...]:
        """Arguments for the base action, given this action's step arguments."""
        own = dict(zip((p.name for p in self.params), args))
        own.update(self.bound)
        return tuple(own[p.name] for p in base.params)


@dataclass
class KnowledgeBase:
    model: Model
    actions: dict[str, KAction] = field(default_factory=dict)
    predicates: dict[str, object] = field(default_factory=dict)  # name -> lessons.LearnedPredicate
    facts: frozenset = frozenset()  # the learned predicates' facts in this run's world (`ground`)
    lessons: tuple = ()  # (action, Literal): the preconditions cps/lessons.py wrote
    cases: dict = field(default_factory=dict)  # action -> [lessons.Case]: the evidence of the lessons

    @staticmethod
    def from_model(model: Model) -> "KnowledgeBase":
        kb = KnowledgeBase(model)
        for a in model.actions:
            kb.actions[a.name] = KAction(a.name, a.name, a.params, a.pre, a.eff, tuple(a.controller.defaults().items()))
        return kb

    def __getitem__(self, name: str) -> KAction:
        return self.actions[name]

    def base_action(self, k: KAction) -> Action:
        return self.model.action(k.base)

    def base_call(self, step) -> tuple[str, tuple[str, ...]]:
        """A plan step as its base action on its base arguments (bound constants included):
        how failures are named, and what a step does to which entities."""
        k = self.actions[step.name]
        base = self.base_action(k)
        return base.name, k.base_args(base, step.args)

    def learned(self) -> list[KAction]:
        return [a for a in self.actions.values() if a.learned]

    def add(self, k: KAction) -> bool:
        """Add a variant; False if an action of that name is already known."""
        if k.name in self.actions:
            return False
        self.actions[k.name] = k
        return True

    def named(self, k: KAction, name: str, distinct: str) -> KAction:
        """`k` named `name`, or `distinct` if another action (other effects, say, from
        another entity at the same setting) already has that name."""
        taken = name in self.actions and not self.actions[name].same_as(replace(k, name=name))
        return replace(k, name=distinct if taken else name)

    def prefer(self, name: str) -> None:
        """The variant solved what its parent could not: make it the cheaper choice."""
        self.actions[name] = replace(self.actions[name], cost=COST_PREFERRED)

    def demote(self, name: str) -> None:
        """The variant did its step but ruined a later one (a blamed discovery): no longer the cheaper choice."""
        self.actions[name] = replace(self.actions[name], cost=COST_BASE)

    def add_precondition(self, name: str, lit: Literal) -> bool:
        k = self.actions[name]
        if lit in k.pre:
            return False
        self.actions[name] = replace(k, pre=k.pre + (lit,))
        return True

    def set_effects(self, name: str, eff: tuple[Literal, ...]) -> None:
        """`name`'s effects (the original ones and those on learned fluents, `lessons.fluent_effects`)."""
        self.actions[name] = replace(self.actions[name], eff=eff)

    def without_lessons(self, k: KAction) -> KAction:
        """`k` without the preconditions lessons gave it or its parent, nor the effects on learned
        fluents its own controller was seen to have: what a variant babbled from it starts with (a
        lesson says where `k` works, not where its variants may be tried or what they do)."""
        taught = {lit for a, lit in self.lessons if a in (k.name, k.parent)}
        return replace(k, pre=tuple(x for x in k.pre if x not in taught),
                       eff=tuple(e for e in k.eff if e.predicate not in self.predicates))

    def remove_precondition(self, name: str, lit: Literal) -> None:
        k = self.actions[name]
        self.actions[name] = replace(k, pre=tuple(x for x in k.pre if x != lit))

    def drop_unused_predicates(self) -> None:
        """Forget the learned predicates no action requires any more (a revised lesson)."""
        used = {x.predicate for k in self.actions.values() for x in k.pre}
        self.predicates = {n: p for n, p in self.predicates.items() if n in used}

    def learn_predicate(self, pred) -> None:
        """Declare a learned predicate (lessons.LearnedPredicate); the same name again replaces it."""
        self.predicates[pred.name] = pred

    def free_name(self, name: str, params, grounding=None) -> str:
        """`name`, or `name_2`, `name_3`, ... if a predicate of another meaning has it."""
        taken = {p.name for p in self.model.predicates}
        n, out = 1, name
        while out in taken or (out in self.predicates and (self.predicates[out].params, self.predicates[out].grounding)
                               != (tuple(params), grounding)):
            n += 1
            out = f"{name}_{n}"
        return out

    def ground(self, snapshot, world: Model) -> None:
        """The learned predicates' facts in `world`, seen in `snapshot` (what plans rely on)."""
        self.facts = frozenset().union(*(p.holds(snapshot, world) for p in self.predicates.values()))

    def informative(self, k: KAction) -> bool:
        """Does the learned action `k` say something its parent does not: other effects,
        or a part in a plan that worked (its lower cost)?  Focused variants keep their
        parent's effects, so most of them are not."""
        if not k.learned:
            return True
        if k.cost == COST_PREFERRED:
            return True
        parent = self.actions[k.parent]
        names = {p.name: "?" + p.name for p in k.params}
        binding = {**names, **dict(k.bound)}
        own = {_ground(e, names) for e in k.eff if e.predicate not in self.predicates}  # a fluent's: observed, not said
        return own != {_ground(e, binding) for e in parent.eff if e.predicate not in self.predicates}

    # ---- PDDL ----------------------------------------------------------------------
    def domain(self, forced: str | None = None, costs: bool = False, objects: dict[str, str] | None = None,
               emit: str = "all", lessons: bool = True) -> ir.DomainIR:
        """Σ as PDDL, checked valid; `forced` gets a `cps_tried` effect the goal will ask for,
        and requires `cps_here` of its arguments (the problem says where it was discovered:
        a variant found on one block is tried on that block, not on another that its
        parent still handles).

        emit="informative" leaves out learned actions that change nothing (they stay in M);
        `objects` types the constants that learned actions name (default: the model's);
        lessons=False leaves out the preconditions lessons wrote (what the agent plans with
        when its beliefs leave no plan: they are evidence, not the world's laws)."""
        taught = set() if lessons else set(self.lessons)
        actions = []
        kept = [k for k in self.actions.values() if emit == "all" or self.informative(k)]
        for k in sorted(kept, key=lambda a: a.name):
            names = {p.name for p in k.params}
            eff = [literal_formula(e, names) for e in k.eff]
            pre = [literal_formula(lit, names) for lit in k.pre if (k.name, lit) not in taught]
            if k.name == forced:
                eff.append(ir.Atom(TRIED))
                if k.params:
                    pre.append(ir.Atom(HERE, tuple("?" + p.name for p in k.params)))
            if costs:
                eff.append(ir.Increase(TOTAL_COST, float(k.cost)))
            actions.append(ir.ActionIR(
                k.name,
                tuple(("?" + p.name, p.type) for p in k.params),
                ir.conjoin(pre),
                ir.conjoin(eff),
                comment=(k.provenance.comment(),) if k.learned else (),
            ))
        d = domain_ir(self.model, actions=actions, extra_functions=(("total-cost", ()),) if costs else (),
                      objects=objects)
        if self.predicates:
            d = replace(d, predicates=d.predicates + tuple(
                (p.name, tuple(("?" + x.name, x.type) for x in p.params)) for _, p in sorted(self.predicates.items())))
        if forced is not None:
            here = tuple((f"?x{i}", p.type) for i, p in enumerate(self.actions[forced].params))
            d = replace(d, predicates=d.predicates + ((TRIED, ()),) + (((HERE, here),) if here else ()))
        d = replace(d, requirements=ir.requirements(d))
        check_domain(d)
        return d

    def learned_header(self, emit: str) -> tuple[str, ...]:
        """The comment that opens domain.learned.pddl: how to plan it, and what it leaves out."""
        learned = self.learned()
        left_out = [k for k in learned if not self.informative(k)]
        lines = [f"learned by cpsdsl: {len(learned)} accepted variants of the original actions"]
        if self.lessons:
            facts = " (learned_* predicates: their facts in problem.learned.pddl)" if self.predicates else ""
            lines += [f"{len(self.lessons)} learned preconditions say where a failing action fails and where its "
                      f"discovery works{facts};",
                      f"any planner can plan it, costs only break ties (a variant that worked costs {COST_PREFERRED}, "
                      f"every other action {COST_BASE})"]
        else:
            lines += ["it relies on :action-costs to prefer what was discovered (a variant that worked costs "
                      f"{COST_PREFERRED}, every other action {COST_BASE}):",
                      "plan it cost-optimally with the metric of problem.learned.pddl, e.g. Fast Downward astar(lmcut())"]
        if emit != "all" and left_out:
            lines.append(f"{len(left_out)} variants whose effects equal their parent's are only in controllers.yaml "
                         "(`cpsdsl run --emit all` writes them here too)")
        return tuple(lines)

    def controllers_yaml(self) -> str:
        """M_Σ': every action's skill, roles and settings, learned variants included."""
        out = {}
        for k in sorted(self.actions.values(), key=lambda a: a.name):
            base = self.base_action(k)
            entry = {
                "skill": base.controller.skill,
                "base": k.base,
                "settings": {n: v for n, v in k.settings},
                "cost": k.cost,
            }
            if k.bound:
                entry["bound"] = dict(k.bound)
            if k.learned:
                entry["provenance"] = dict(k.provenance.pairs())
            out[k.name] = entry
        return yaml.safe_dump({"controllers": out}, sort_keys=False)


def _ground(lit: Literal, binding: dict[str, str]) -> Literal:
    return Literal(lit.predicate, tuple(binding.get(a, a) for a in lit.args), lit.positive)
