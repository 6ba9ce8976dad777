"""Algorithm 1 of Gizzi et al.: plan, execute, detect a_f, incubate, grow K, replan.

The agent knows the original model (its Σ and M) and sees the world only as
ground atoms through `World.observe`; it acts only through `World.execute`.
Every random choice comes from one seeded generator.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np

from ..model import Fact, Literal, Model
from ..pddl import ir
from ..pddl.emit import problem_ir, render_domain, render_problem
from ..pddl.planner import Plan, PlannerError, plan as fast_downward
from . import incubate
from .executor import fact_text, ground_literals, judge, literal_text
from .kb import COST_BASE, TOTAL_COST, TRIED, KAction, KnowledgeBase, format_value, variant_name
from .trace import Trace


@dataclass
class Options:
    seed: int = 0
    strategy: str = "paper"
    delta: int = 3
    grid: str = "paper"
    accept: str = "novel"
    sigma: float = incubate.IPS_SIGMA
    max_episodes: int = 60
    max_sim_s: float = 20000.0
    run_through: bool = False
    incubate: bool = True  # False: stop after the first failed episode
    planner_timeout_s: float = 60.0


@dataclass
class Tally:
    episodes: int = 0
    noe: int = 0
    failures: list[str] = field(default_factory=list)
    exec_sim_s: float = 0.0  # plan execution in failed episodes (counted in TAC)
    final_exec_sim_s: float = 0.0  # the successful episode (not in TAC, as in the paper's logs)
    explore_sim_s: float = 0.0
    variant_executions: int = 0
    variant_executions_to_success: int | None = None
    planning_wall_s: float = 0.0
    reset_wall_s: float = 0.0


class Agent:
    def __init__(self, model: Model, world, options: Options, trace: Trace, kb: KnowledgeBase | None = None,
                 view=None):
        self.model = model  # the agent's knowledge: the original model
        self.world = world
        self.opt = options
        self.trace = trace
        self.kb = kb or KnowledgeBase.from_model(model)
        self.rng = np.random.default_rng(options.seed)
        self.strategy = incubate.STRATEGIES[options.strategy](options.sigma, options.delta, options.grid)
        self.view = view
        self.t = Tally()
        self.untried: list[str] = []  # Ψ: learned actions not yet executed in a plan
        self.found_at: dict[str, int] = {}  # learned action -> variant executions when found
        self.queue: list[incubate.AEP] = []
        self.explored: set[tuple] = set()  # (action, args, params) already babbled
        self.contexts: list = []
        self.mode: str | None = None
        self.round = 1
        self.last_failed_step = None
        self.end_reason = ""
        self.solved = False
        self.success_actions: list[str] = []

    # ---- helpers ---------------------------------------------------------------------
    def _emit(self, event: str, **data) -> None:
        if self.view is not None:
            self.view(event, **data)

    def _sim_spent(self) -> float:
        return self.t.exec_sim_s + self.t.final_exec_sim_s + self.t.explore_sim_s

    def reset_world(self) -> frozenset[Fact]:
        start = time.perf_counter()
        self.world.reset()
        self.t.reset_wall_s += time.perf_counter() - start
        return self.world.observe()

    def restore_world(self, token) -> frozenset[Fact]:
        start = time.perf_counter()
        self.world.restore(token)
        self.t.reset_wall_s += time.perf_counter() - start
        return self.world.observe()

    def goal_holds(self, state: frozenset[Fact]) -> bool:
        return all((Fact(g.predicate, g.args) in state) == g.positive for g in self.model.problem.goal)

    def run_action(self, k: KAction, args: tuple[str, ...], before: frozenset[Fact]):
        """Execute one action in the world: (skill result, atoms after, the executor's verdict)."""
        base = self.kb.base_action(k)
        result = self.world.execute(base, k.base_args(base, args), k.setting())
        after = self.world.observe()
        effects = ground_literals(k.eff, tuple(p.name for p in k.params), args)
        return result, after, judge(effects, before, after, result.ok, result.message)

    # ---- planning ----------------------------------------------------------------------
    def make_plan(self, state: frozenset[Fact], forced: str | None) -> Plan:
        domain = self.kb.domain(forced=forced, costs=True)
        facts = state | frozenset(self.model.problem.init)
        world_model = self.world.model
        goal_extra = (ir.Atom(TRIED),) if forced else ()
        problem = problem_ir(world_model, facts, constants=domain.constants, goal_extra=goal_extra,
                             metric="minimize (total-cost)", init_extra=(ir.InitNum(TOTAL_COST, 0.0),))
        return fast_downward(render_domain(domain), render_problem(problem), timeout_s=self.opt.planner_timeout_s)

    def plan_episode(self, state):
        """A plan, forcing the first untried learned action that fits into one (Ψ)."""
        while self.untried:
            forced = self.untried.pop(0)
            try:
                return self._timed_plan(state, forced), forced
            except PlannerError as e:
                if e.kind != "unsolvable":
                    raise
                self.trace.add("unplannable", episode=self.t.episodes, action=forced)
        return self._timed_plan(state, None), None

    def _timed_plan(self, state, forced: str | None) -> Plan:
        start = time.perf_counter()
        try:
            return self.make_plan(state, forced)
        finally:
            self.t.planning_wall_s += time.perf_counter() - start

    # ---- the loop ----------------------------------------------------------------------
    def run(self) -> dict:
        try:
            self._loop()
        except KeyboardInterrupt:
            self.end_reason = "interrupted"
            raise
        finally:
            self.trace.add("end", solved=self.solved, reason=self.end_reason, episodes=self.t.episodes, noe=self.t.noe)
        return self.summary()

    def _loop(self) -> None:
        while True:
            if self.t.episodes >= self.opt.max_episodes:
                self.end_reason = f"episode budget ({self.opt.max_episodes}) spent"
                return
            if self._sim_spent() >= self.opt.max_sim_s:
                self.end_reason = f"simulated-time budget ({self.opt.max_sim_s:g} s) spent"
                return
            self.t.episodes += 1
            ep = self.t.episodes
            state = self.reset_world()
            try:
                plan, forced = self.plan_episode(state)
            except PlannerError as e:
                self.end_reason = f"planner: {e}"
                self.trace.add("episode", episode=ep, plan=None, error=str(e))
                return
            steps = [str(s) for s in plan.steps]
            self.trace.add("episode", episode=ep, plan=steps, forced=forced)
            self._emit("plan", episode=ep, steps=steps, forced=forced)
            failed_at, tokens, state, sim = self.execute_plan(plan, state, ep)
            solved = self.goal_holds(state)
            if solved:
                self.t.final_exec_sim_s += sim
                self._learn_from_success(plan, ep)
                self.solved = True
                self.end_reason = "solved"
                return
            self.t.exec_sim_s += sim
            self.t.noe += 1
            if failed_at is None:  # every action did its part, yet the goal does not hold
                failed_at = len(plan.steps) - 1
            self.t.failures.append(plan.steps[failed_at].name)
            self.last_failed_step = plan.steps[failed_at]
            self._emit("failure", episode=ep, step=str(plan.steps[failed_at]))
            if not self.opt.incubate:
                self.end_reason = "stopped after the first failed episode (incubation off)"
                return
            if self.untried:
                continue  # Ψ ≠ ∅: the next episode tries the next new action
            if not self._next_candidates(plan, failed_at, tokens):
                self.end_reason = "no candidates left to explore"
                return
            self._explore(self.queue.pop(0), ep)

    def execute_plan(self, plan: Plan, state, ep: int):
        failed_at, tokens, sim = None, [], 0.0
        for i, step in enumerate(plan.steps):
            tokens.append(self.world.save())
            k = self.kb[step.name]
            result, after, verdict = self.run_action(k, step.args, state)
            sim += result.sim_s
            self.trace.add(
                "action", episode=ep, index=i, name=step.name, args=list(step.args), params=k.setting(),
                sim_s=result.sim_s, observed_adds=sorted(map(fact_text, after - state)),
                observed_deletes=sorted(map(fact_text, state - after)), missing=list(verdict.missing),
                unexpected_adds=sorted(map(fact_text, verdict.unexpected.added)),
                unexpected_deletes=sorted(map(fact_text, verdict.unexpected.deleted)),
                verdict="ok" if verdict.ok else "fail", message=verdict.message)
            self._emit("action", episode=ep, index=i, step=str(step), ok=verdict.ok, missing=verdict.missing,
                       message=verdict.message)
            state = after
            if not verdict.ok:
                failed_at = i
                if not self.opt.run_through:
                    break
        return failed_at, tokens, state, sim

    # ---- incubation ----------------------------------------------------------------------
    def _next_candidates(self, plan, failed_at, tokens) -> bool:
        """Fill the AEP queue: focused first, then defocused, then further rounds."""
        if self.queue:
            return True
        for _ in range(3):  # focused, defocused, one further round: a non-empty list, or none exists
            if self.mode is None:
                self.mode = "focused"
                aeps = self.strategy.focused(plan.steps, failed_at, self.kb, self.rng, self.round)
            elif self.mode == "focused" and self.round == 1:
                self.mode = "defocused"
                state = self.restore_world(tokens[failed_at])
                aeps = self.strategy.defocused(plan.steps, failed_at, self.kb, state, self.rng)
            else:
                self.mode, self.round = "focused", self.round + 1
                aeps = self.strategy.focused(plan.steps, failed_at, self.kb, self.rng, self.round)
            aeps = [a for a in aeps if (a.action, a.args, a.params) not in self.explored]
            self.trace.add("aep_list", episode=self.t.episodes, mode=self.mode, round=self.round,
                           aeps=[str(a) for a in aeps])
            self._emit("aeps", mode=self.mode, round=self.round, aeps=[str(a) for a in aeps])
            if aeps:
                self.queue, self.contexts = aeps, tokens
                return True
        return False

    def _explore(self, c: incubate.AEP, ep: int) -> None:
        """Active incubation of one AEP: each variant from the failure context."""
        self.explored.add((c.action, c.args, c.params))
        k = self.kb[c.action]
        base = self.kb.base_action(k)
        focus = c.params[-1]
        spec = base.controller.spec(focus)
        values = self.strategy.variants(spec, k.setting()[focus], self.rng)
        self.trace.add("aep", episode=ep, aep=str(c), mode=c.mode, values=values)
        self._emit("aep", aep=str(c), mode=c.mode, n=len(values))
        parent_eff = ground_literals(k.eff, tuple(p.name for p in k.params), c.args)
        for value in values:
            settings = {**k.setting(), focus: value}
            before = self.restore_world(self.contexts[c.position])
            variant = replace(k, settings=tuple(settings.items()))
            result, after, verdict = self.run_action(variant, c.args, before)
            self.t.explore_sim_s += result.sim_s
            self.t.variant_executions += 1
            if c.mode == "focused":
                accepted = verdict.controller_ok and incubate.inheritance(verdict.missing, verdict.unexpected, c.args)
            else:
                accepted = verdict.controller_ok and incubate.novelty(self.opt.accept, verdict.missing, verdict.unexpected)
            self.trace.add(
                "variant", episode=ep, aep=str(c), param=focus, value=value, sim_s=result.sim_s,
                missing=list(verdict.missing), novel_adds=sorted(map(fact_text, verdict.unexpected.added)),
                novel_deletes=sorted(map(fact_text, verdict.unexpected.deleted)), controller=verdict.message,
                verdict="accepted" if accepted else "rejected")
            self._emit("variant", aep=str(c), param=focus, value=value, accepted=accepted)
            if accepted:
                self._grow(k, c, settings, parent_eff, after, verdict, ep)

    def _grow(self, k: KAction, c: incubate.AEP, settings, parent_eff, after, verdict, ep) -> None:
        """Add the accepted variant to Σ and M, with exactly the effects observed."""
        varied = c.params
        parent = k.parent
        prov = (("parent", parent), ("param", "+".join(varied)),
                ("value", "+".join(format_value(settings[p]) for p in varied)),
                ("mode", c.mode), ("episode", str(ep)), ("seed", str(self.opt.seed)))
        if c.mode == "focused":
            new = replace(k, settings=tuple(settings.items()), provenance=prov, cost=COST_BASE)
        else:
            effects, specialise = incubate.lift_effects(k, c.args, parent_eff, after, verdict.unexpected)
            new = replace(k, eff=effects, settings=tuple(settings.items()), provenance=prov, cost=COST_BASE)
            if specialise:  # effects on other entities hold for this binding only
                binding = dict(zip((p.name for p in k.params), c.args))
                names, values = tuple(binding), tuple(binding.values())
                new = replace(new, params=(), pre=ground_literals(k.pre, names, values),
                              eff=ground_literals(effects, names, values), bound=tuple(binding.items()) + k.bound)
        types = {p.name: p.type for p in self.kb.base_action(k).params}
        fixed = tuple(obj for p, obj in new.bound if types[p] != "location")  # named after the entities it is bound to
        new = replace(new, name=variant_name(parent, settings, varied, fixed))
        if self.kb.add(new):
            self.untried.append(new.name)
            self.found_at[new.name] = self.t.variant_executions
            self.trace.add("learned", episode=ep, action=new.name, mode=c.mode,
                           pre=[literal_text(x) for x in new.pre], eff=[literal_text(x) for x in new.eff],
                           settings=dict(new.settings))
            self._emit("learned", action=new.name, mode=c.mode)

    # ---- after success -----------------------------------------------------------------
    def _learn_from_success(self, plan: Plan, ep: int) -> None:
        """Make the lesson stick in Σ: prefer what worked, and revise a_f's preconditions."""
        used = [s.name for s in plan.steps if self.kb[s.name].learned]
        self.success_actions = sorted(set(used))
        for name in self.success_actions:
            self.kb.prefer(name)
            found = self.found_at.get(name)
            if found is not None:
                t = self.t.variant_executions_to_success
                self.t.variant_executions_to_success = found if t is None else max(t, found)
        if self.last_failed_step is None:
            return
        failed = self.last_failed_step
        for name in self.success_actions:
            k = self.kb[name]
            if dict(k.provenance).get("mode") != "defocused":
                continue
            for lit in precondition_lessons(k, self.kb[failed.name], failed.args):
                if self.kb.add_precondition(failed.name, lit):
                    self.trace.add("revised", episode=ep, action=failed.name, precondition=literal_text(lit),
                                   because=name)
                    self._emit("revised", action=failed.name, precondition=literal_text(lit))

    def summary(self) -> dict:
        t = self.t
        return {
            "scenario": self.model.name,
            "novelty": self.world.model.novelty,
            "seed": self.opt.seed,
            "strategy": self.opt.strategy,
            "delta": self.opt.delta,
            "grid": self.opt.grid,
            "accept": self.opt.accept,
            "solved": self.solved,
            "end": self.end_reason,
            "noe": t.noe,
            "episodes": t.episodes,
            "failures": t.failures,
            "tac_sim_s": t.exec_sim_s + t.explore_sim_s,
            "exec_sim_s": t.exec_sim_s,
            "final_exec_sim_s": t.final_exec_sim_s,
            "explore_sim_s": t.explore_sim_s,
            "sim_s_total": self.world.sim_time,
            "variant_executions": t.variant_executions,
            "variant_executions_to_success": t.variant_executions_to_success,
            "success_actions": self.success_actions,
            "learned_actions": sorted(a.name for a in self.kb.learned()),
            "planning_wall_s": t.planning_wall_s,
            "reset_wall_s": t.reset_wall_s,
        }


def precondition_lessons(discovery: KAction, failed: KAction, failed_args: tuple[str, ...]) -> list[Literal]:
    """Novel effects of a defocused discovery that a_f should require from now on.

    Those that involve a_f's arguments are lifted to a_f's parameters (e.g.
    `powered(?h)` for cook); if none does, all positive novel effects, grounded."""
    to_param = {a: p.name for p, a in zip(failed.params, failed_args)}
    gained = [e for e in discovery.eff if e.positive]
    lifted = [Literal(e.predicate, tuple(to_param.get(a, a) for a in e.args)) for e in gained
              if any(a in to_param for a in e.args)]
    lifted = [lit for lit in lifted if lit not in failed.pre]
    return lifted or [e for e in gained if e not in failed.pre]

