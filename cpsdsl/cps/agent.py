"""Algorithm 1 of Gizzi et al.: plan, execute, detect a_f, incubate, grow K, replan.

The agent knows the original model (its Σ and M) and sees the world only
through the `cpsdsl.world.World` interface: ground atoms from `observe`, the
objects it shows from `objects`; it acts only through `execute`.  Every random
choice comes from one seeded generator.
"""

from __future__ import annotations

import copy
import itertools
import time
from dataclasses import dataclass, field, replace

import numpy as np

from .. import events
from ..rundir.layout import plan_file
from ..model import LOCATION_TYPE, Fact, Literal, Model
from ..pddl import ir
from ..pddl.compile import problem_ir
from ..pddl.planner import Plan, PlannerError, resolve
from . import incubate, lessons, motion_search
from .pool import Call, Rollout, rollout
from .options import Options  # noqa: F401  (re-exported: `cps.agent.Options` is where callers have found it)
from .executor import fact_text, ground_literals, judge, literal_text, parse_literal, scored
from ..provenance import Provenance, format_value, variant_name
from .kb import COST_BASE, HERE, TOTAL_COST, TRIED, KAction, KnowledgeBase
from ..rundir.write import Trace


FORESIGHT = 3  # how far `_foresee` looks: refinements of one AEP, and AEPs of the queue


class BudgetSpent(Exception):
    """A budget of the run is spent: the run ends, with the message as its reason."""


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
    incubation_wall_s: float = 0.0  # babbling: what --jobs runs in parallel


class Agent:
    def __init__(self, model: Model, world, options: Options, trace: Trace, kb: KnowledgeBase | None = None,
                 view=None, rollouts=None):
        self.model = model  # the agent's knowledge: the original model
        self.world = world
        self.objects = world.objects()  # the objects it observes, with their types
        self.opt = options
        self.trace = trace
        self.kb = kb or KnowledgeBase.from_model(model)
        self.rng = np.random.default_rng(options.seed)
        self.strategy = incubate.strategy(options)
        self.planner = resolve(options.planner, costs=True)
        self.view = view
        self.rollouts = rollouts  # a `pool.Rollouts` of worker worlds (--jobs N), or None: every rollout here
        self._sim_elsewhere = 0.0  # simulated seconds of the rollouts the workers ran, as if run here
        self.t = Tally()
        self.incubations: dict[incubate.Failure, incubate.Incubation] = {}  # one per diagnosed failure
        self.current: incubate.Incubation | None = None  # the incubation being served
        self.found_in: dict[str, incubate.Incubation] = {}  # learned action -> the incubation that found it
        self.found_at: dict[str, int] = {}  # learned action -> variant executions when found
        self.found_on: dict[str, tuple[str, ...]] = {}  # learned action -> the arguments it was found on
        self.found_by: dict[str, incubate.AEP] = {}  # learned action -> the AEP whose variant it is
        self.contexts: dict[tuple[str, bool], list] = {}  # (action, it worked) -> contexts of its plan steps
        self.seen: list[lessons.Seen] = []  # every execution, the evidence of the lessons (cps/lessons.py)
        self.resolutions: list[tuple[str, ...]] = []  # the learned actions that resolved each failure
        self.blamed: set[tuple[incubate.Failure, str]] = set()  # (later failure, earlier discovery) judged once
        self.end_reason = ""
        self.diverged = False  # the world stopped being physical in this episode (or babbling step)
        self.solved = False
        self.success_actions: list[str] = []
        self._saved: list = []  # world tokens not yet discarded
        self._started = time.monotonic()  # for --max-wall-s; again as `run` starts

    # ---- helpers ---------------------------------------------------------------------
    def _event(self, event: events.Event) -> None:
        """Emit one event of the loop: to the trace if its kind is traced, and to the view
        (the live view, the recorder, the API's `on_event`)."""
        if event.TRACED:
            self.trace.add(event)
        if self.view is not None:
            self.view(event)

    def _sim_spent(self) -> float:
        return self.t.exec_sim_s + self.t.final_exec_sim_s + self.t.explore_sim_s

    def _check_budgets(self) -> None:
        """BudgetSpent once any budget is spent.  Checked before each episode, AEP and variant,
        so no budget is overrun by more than one plan's execution or one variant."""
        o, t = self.opt, self.t
        if t.episodes >= o.max_episodes:  # after the last episode: no episode could use what babbling finds
            raise BudgetSpent(f"episode budget ({o.max_episodes}) spent")
        if self._sim_spent() >= o.max_sim_s:
            raise BudgetSpent(f"simulated-time budget ({o.max_sim_s:g} s) spent")
        if o.max_variants is not None and t.variant_executions >= o.max_variants:
            raise BudgetSpent(f"variant budget ({o.max_variants}) spent")
        if o.max_wall_s is not None and time.monotonic() - self._started >= o.max_wall_s:
            raise BudgetSpent(f"wall-clock budget ({o.max_wall_s:g} s) spent")

    def _progress(self) -> None:
        """The whole run so far against its budgets, for a live view's run line."""
        self._event(events.Progress(episode=self.t.episodes, max_episodes=self.opt.max_episodes, noe=self.t.noe,
                                    learned=len(self.kb.learned()), sim_s=self._sim_spent(),
                                    max_sim_s=self.opt.max_sim_s))

    def reset_world(self) -> frozenset[Fact]:
        start = time.perf_counter()
        self.diverged = False
        self.world.reset()
        self.t.reset_wall_s += time.perf_counter() - start
        return self.world.observe()

    def restore_world(self, token) -> frozenset[Fact]:
        start = time.perf_counter()
        self.diverged = False
        self.world.restore(token)
        self.t.reset_wall_s += time.perf_counter() - start
        return self.world.observe()

    def unmet_goal(self, state: frozenset[Fact]) -> tuple[str, ...]:
        return tuple(literal_text(g) for g in self.model.problem.goal
                     if (Fact(g.predicate, g.args) in state) != g.positive)

    def run_action(self, k: KAction, args: tuple[str, ...], before: frozenset[Fact], done: Rollout | None = None):
        """Execute one action in the world: (skill result, atoms after, the executor's verdict);
        `done`: its rollout, run already by a worker."""
        base = self.kb.base_action(k)
        done = done or rollout(self.world, base, k.base_args(base, args), k.setting())
        self.diverged = self.diverged or done.diverged
        result, after = done.result, done.after
        looked = {a: v for a, v in done.looks.items() if a in args}  # a lesson's evidence: its arguments before
        later = {a: v for a, v in done.looks_after.items() if a in args}  # and after
        effects = ground_literals(k.eff, tuple(p.name for p in k.params), args)
        # its effects on learned fluents are judged on what was perceived of its arguments before and after
        verdict = judge(effects, before | lessons.fluent_facts(self.kb, k, args, looked),
                        after | lessons.fluent_facts(self.kb, k, args, later), result.ok, result.message)
        undone = any(set(f.args) & set(args) for f in verdict.unexpected.deleted)
        self.seen.append(lessons.Seen(k, args, before, verdict.ok and not undone, looked, later))
        return result, after, verdict

    def margins(self, literals, done: Rollout | None = None) -> list[dict]:
        """How far each of `literals` (texts; a goal's or an effect's) is from holding now (or after
        the worker's rollout `done`), as the trace writes it; nothing for a diverged world or a text
        that is no atom."""
        lits = self._atoms(literals)
        if self.diverged or not lits:
            return []
        return scored(lits, done.scores if done else self.world.scores({Fact(x.predicate, x.args) for x in lits}))

    def _atoms(self, literals) -> tuple[Literal, ...]:
        known = {p.name for p in self.model.predicates}
        return tuple(lit for lit in map(parse_literal, literals) if lit.predicate in known)

    # ---- planning ----------------------------------------------------------------------
    def make_plan(self, state: frozenset[Fact], forced: str | None, lessons: bool = True) -> Plan:
        domain = self.kb.domain(forced=forced, costs=True, objects=self.objects, lessons=lessons)
        facts = state | frozenset(self.model.problem.init) | self.kb.facts
        goal_extra = (ir.Atom(TRIED),) if forced else ()
        here = (ir.Atom(HERE, self.found_on[forced]),) if forced and self.kb[forced].params else ()
        problem = problem_ir(self.model, facts, constants=domain.constants, goal_extra=goal_extra,
                             metric="minimize (total-cost)", init_extra=(ir.InitNum(TOTAL_COST, 0.0), *here),
                             objects=self.objects)
        return self.planner.solve(domain, problem, timeout_s=self.opt.planner_timeout_s, validate=self.opt.validate)

    def plan_episode(self, state):
        """A plan, forcing the first untried learned action of the served incubation that fits into one (Ψ)."""
        untried = self.current.untried if self.current else []
        while untried:
            forced = untried.pop(0)
            try:
                return self._timed_plan(state, forced), forced
            except PlannerError as e:
                if e.kind != "unsolvable":
                    raise
                self._event(events.Unplannable(episode=self.t.episodes, action=forced))
        try:
            return self._timed_plan(state, None), None
        except PlannerError as e:
            if e.kind != "unsolvable" or not self.kb.lessons:
                raise
        return self._timed_plan(state, None, lessons=False), None  # the lessons left no plan (cps/lessons.py)

    def _timed_plan(self, state, forced: str | None, lessons: bool = True) -> Plan:
        start = time.perf_counter()
        try:
            return self.make_plan(state, forced, lessons)
        finally:
            self.t.planning_wall_s += time.perf_counter() - start

    # ---- the loop ----------------------------------------------------------------------
    def run(self) -> dict:
        self._started = time.monotonic()
        try:
            self._loop()
        except BudgetSpent as e:
            self.end_reason = str(e)
        except KeyboardInterrupt:
            self.end_reason = "interrupted"
            raise
        finally:
            self._event(events.End(solved=self.solved, reason=self.end_reason, episodes=self.t.episodes,
                                   noe=self.t.noe))
        return self.summary()

    def _loop(self) -> None:
        while True:
            self._check_budgets()
            self.t.episodes += 1
            ep = self.t.episodes
            state = self.reset_world()
            try:
                plan, forced = self.plan_episode(state)
            except PlannerError as e:
                self.end_reason = f"planner: {e}"
                self._event(events.Episode(episode=ep, plan=None, error=str(e)))
                return
            steps = [str(s) for s in plan.steps]
            self.trace.write(plan_file(ep), plan.text())
            self._progress()
            self._event(events.Episode(episode=ep, plan=steps, forced=forced))
            run = self.execute_plan(plan, state, ep)
            failed_at, missing, state, sim = run.failed_at, run.missing, run.state, run.sim_s
            unmet = self.unmet_goal(state)
            if not unmet and not self.diverged:
                self.t.final_exec_sim_s += sim
                self._learn_from_success(plan, ep)
                self.solved = True
                self.end_reason = "solved"
                return
            self.t.exec_sim_s += sim
            self.t.noe += 1
            if not plan.steps:  # nothing to do, says the planner; the world disagrees: no action to incubate
                self.end_reason = (f"the plan is empty but the goal does not hold ({', '.join(unmet)}): the agent "
                                   f"believes what the world does not show (an `init` fact?)")
                return
            if failed_at is None:  # every action did its part, yet the goal does not hold (or was not observed)
                failed_at, missing = len(plan.steps) - 1, unmet
            self.t.failures.append(plan.steps[failed_at].name)
            self._progress()
            self._event(events.Failure(episode=ep, step=str(plan.steps[failed_at])))
            if not self.opt.incubate:
                self.end_reason = "stopped after the first failed episode (incubation off)"
                return
            self._resolve(plan.steps, failed_at, ep)
            inc = self._diagnose(plan.steps, failed_at, missing, run, ep)
            self._limit(plan.steps[failed_at], inc, ep)
            self.current = self._serve(self._blame(inc, ep) if self.strategy.judges_rest else inc)
            if self.current is None:
                stopped = [f"incubation {i.id}: {i.stopped}" for i in self.incubations.values() if i.stopped]
                self.end_reason = "no candidates left to explore" + (f" ({'; '.join(stopped)})" if stopped else "")
                return
            start = time.perf_counter()
            try:
                self._incubate(self.current, ep)
            finally:
                self.t.incubation_wall_s += time.perf_counter() - start
            self._discard_unreachable()

    def _incubate(self, inc: incubate.Incubation, ep: int) -> None:
        """Babble in the failure context until Ψ ≠ ∅ (the next episode tries the next new action):
        one AEP per failed episode, as Algorithm 1 does, or AEP after AEP if the strategy keeps
        exploring (within the budgets)."""
        while not inc.untried:
            self._check_budgets()
            self._explore(inc, inc.queue.pop(0), ep)
            if not self.strategy.keep_exploring:
                return
            if not inc.untried and not inc.queue and not self._next_candidates(inc):
                return

    def _discard_unreachable(self) -> None:
        """Free the saved world states no incubation can restore any more (the contexts
        of its latest failed plan and of its queued AEPs are kept), so a long run does not
        hold every state of every episode."""
        live = {id(t) for inc in self.incubations.values() for t in (*inc.tokens, *inc.contexts)}
        keep = []
        for token in self._saved:
            if id(token) in live:
                keep.append(token)
            else:
                if self.rollouts is not None:
                    self.rollouts.forget(token)
                self.world.discard(token)
        self._saved = keep

    def execute_plan(self, plan: Plan, state, ep: int) -> "Execution":
        """Run the plan from `state`, stopping at the first failure unless --run-through."""
        failed_at, missing, tokens, trail, sim = None, (), [], [], 0.0
        for i, step in enumerate(plan.steps):
            tokens.append(self.world.save())
            self._saved.append(tokens[-1])
            k = self.kb[step.name]
            result, after, verdict = self.run_action(k, step.args, state)
            sim += result.sim_s
            margins = self.margins(verdict.missing)
            self._event(events.Action(
                episode=ep, index=i, name=step.name, args=list(step.args), params=k.setting(),
                sim_s=result.sim_s, observed_adds=sorted(map(fact_text, after - state)),
                observed_deletes=sorted(map(fact_text, state - after)), missing=list(verdict.missing),
                margins=margins, unexpected_adds=sorted(map(fact_text, verdict.unexpected.added)),
                unexpected_deletes=sorted(map(fact_text, verdict.unexpected.deleted)),
                verdict="ok" if verdict.ok else "fail", message=verdict.message))
            self._progress()
            trail.append((state, after))
            self.contexts.setdefault((step.name, verdict.ok), []).append(
                incubate.context_of(state, k, step.args, self.model))
            state = after
            if not verdict.ok:
                failed_at, missing = i, verdict.missing or ("controller failure",)
                if not self.opt.run_through or self.diverged:
                    break
        return Execution(failed_at, missing, tokens, trail, state, sim)

    # ---- incubation ----------------------------------------------------------------------
    def _diagnose(self, plan, failed_at: int, missing, run: "Execution", ep: int) -> incubate.Incubation:
        """The incubation this failed episode belongs to: a new one for a new failure."""
        step = plan[failed_at]
        failure = incubate.diagnose(self.kb, step, tuple(missing))
        if failure is None and self.current is not None:
            self._unreproduced(self.current, step, missing, ep)
            return self.current  # a variant that did not reproduce its discovery: same failure as before
        if failure is None:  # ... and nothing incubated yet (a run from --knowledge): a failure all the same
            failure = incubate.Failure(*self.kb.base_call(step), tuple(missing))
        inc = self.incubations.get(failure)
        if inc is None:
            inc = incubate.Incubation(len(self.incubations) + 1, failure)
            self.incubations[failure] = inc
        inc.resolved = False
        if inc is not self.current:
            self._event(events.Incubation(episode=ep, incubation=inc.id, failure=str(failure), action=step.name,
                                          args=list(step.args), missing=list(failure.missing),
                                          resumed=bool(inc.plan)))
        inc.plan, inc.failed_at, inc.tokens, inc.trail, inc.episode = list(plan), failed_at, run.tokens, run.trail, ep
        return inc

    def _unreproduced(self, inc: incubate.Incubation, step, missing, ep: int) -> None:
        """A motion that met the missing effects in its rollout but not in the episode that ran it: its
        search resumes, from the same failure context, with that candidate no longer accepted and scored
        by what it did in the episode (`motion_search.unreproduced`), so the search goes on past it.
        Physics can leave a motion found at the edge of success (a plunger latched at its threshold)
        on the other side of it from another history of the same state."""
        c = self.found_by.get(step.name)
        if c is None or not c.motion or self.found_in.get(step.name) is not inc or c.target not in inc.tried:
            return
        margins = self.margins(c.goal)
        after = self.world.observe()
        seen = incubate.Outcome("controller failure" not in missing, after, motion_search.score(margins, after),
                                0.0, tuple(m["margin"] for m in margins))
        value = tuple(self.kb[step.name].setting()[p] for p in c.focus)
        inc.tried[c.target] = motion_search.unreproduced(inc.tried[c.target], value, seen)
        inc.explored.discard(c.key)
        inc.queue.insert(0, c)
        self._event(events.SearchEnd(episode=ep, incubation=inc.id, aep=str(c), tried=len(inc.tried[c.target]),
                                     reason=f"{step.name} did not reproduce in episode {ep}: the search resumes"))

    def _blame(self, inc: incubate.Incubation, ep: int) -> incubate.Incubation:
        """The incubation to serve after `inc`'s failure: that of an earlier discovery of its plan the
        failure is blamed on (resumed, its new discoveries judged by the rest of its plan; the discovery
        no longer preferred), else `inc`.
        A discovery is blamed when the failing step works once the discovery's step is left out
        (`_without`); each pair of failure and discovery is judged once, latest step first."""
        for j in range(inc.failed_at - 1, -1, -1):
            name = inc.plan[j].name
            found = self.found_in.get(name)
            if found is None or found is inc or (inc.failure, name) in self.blamed:
                continue
            self.blamed.add((inc.failure, name))
            worked, reason = self._without(inc, j)
            self._event(events.Blame(episode=ep, incubation=inc.id, failure=str(inc.failure), discovery=name,
                                     step=j, found_by=found.id, blamed=worked, reason=reason))
            if worked:
                failing = (inc.failure.action, inc.failure.args)
                later = [i for i, s in enumerate(found.plan) if i > found.failed_at and self.kb.base_call(s) == failing]
                found.beyond = max(later, default=len(found.plan) - 1)  # the whole rest, if it never ran there
                found.resolved = False  # ... and what it was resolved by is no fix
                self.kb.demote(name)
                self.resolutions = [r for r in self.resolutions if name not in r]
                return found
        return inc

    def _without(self, inc: incubate.Incubation, j: int) -> tuple[bool, str]:
        """Run `inc`'s failed plan again from the world before step `j` to its failing step, with step
        `j` left out (in simulation, counted as exploration): did the failing step work, and what happened."""
        state = self.restore_world(inc.tokens[j])
        for i in range(j + 1, inc.failed_at + 1):
            step = inc.plan[i]
            result, state, verdict = self.run_action(self.kb[step.name], step.args, state)
            self.t.explore_sim_s += result.sim_s
            if self.diverged:
                return False, f"without step {j}, the world diverged at {step}"
            if not verdict.ok:
                return False, (f"without step {j}, {step} fails too" if i == inc.failed_at
                               else f"without step {j}, {step} fails first")
        return True, f"without step {j} ({inc.plan[j]}), {inc.plan[inc.failed_at]} works"

    def _limit(self, step, inc: incubate.Incubation, ep: int) -> None:
        """A learned action of the knowledge (an earlier world's) that failed here gets a limit: it is
        not planned on these arguments again (cps/lessons.py; the run's own discoveries are the search's)."""
        if self.opt.knowledge_form != "context" or step.name in self.found_in or not self.kb[step.name].learned:
            return
        lit = lessons.limit(self.kb, step.name, step.args)
        if lit is not None:
            self._event(events.Revised(episode=ep, incubation=inc.id, action=step.name,
                                       precondition=literal_text(lit), because=f"failed here: {step}"))

    def _serve(self, inc: incubate.Incubation) -> incubate.Incubation | None:
        """`inc` if it has work left (Ψ or AEPs), else the latest other incubation that has."""
        others = sorted((i for i in self.incubations.values() if i is not inc and not i.resolved), key=lambda i: -i.id)
        for candidate in (inc, *others):
            if candidate.untried or self._next_candidates(candidate):
                return candidate
        return None

    def _next_candidates(self, inc: incubate.Incubation) -> bool:
        """Fill the incubation's AEP queue from the strategy's schedule."""
        if inc.queue:
            return True
        failure_state = lambda: self.restore_world(inc.tokens[inc.failed_at])  # noqa: E731
        stopped = inc.stopped
        for aeps in self.strategy.schedule(inc, self.kb, failure_state, self.objects, self.rng):
            if inc.stopped != stopped:  # the strategy ended part of its search early: why, once
                stopped = inc.stopped
                tried = sum(len(t) for t in inc.tried.values())
                self._event(events.SearchEnd(episode=self.t.episodes, incubation=inc.id, aep=str(inc.failure),
                                             tried=tried, reason=inc.stopped))
            aeps = [a for a in aeps if a.key not in inc.explored]
            assert inc.mode is not None, "a strategy schedules AEPs for a mode"
            self._event(events.AEPList(episode=self.t.episodes, incubation=inc.id, mode=inc.mode, round=inc.round,
                                       aeps=[str(a) for a in aeps]))
            if aeps:
                inc.queue, inc.contexts, inc.context_episode = aeps, inc.tokens, inc.episode
                return True
        return False

    def _explore(self, inc: incubate.Incubation, c: incubate.AEP, ep: int) -> None:
        """Active incubation of one AEP: each variant from the failure context, the strategy's
        first values and then any it asks for on seeing their outcomes."""
        inc.explored.add(c.key)
        k, focus, spec, current = self._focus(c)
        tried = inc.tried.setdefault(c.target, [])
        values = self.strategy.variants(c, spec, current, list(tried), self.rng)
        self._event(events.AEP(episode=ep, incubation=inc.id, aep=str(c), mode=c.mode, values=values,
                               context_episode=inc.context_episode, context_step=c.position))
        while values:
            for i, value in enumerate(values):
                self._foresee(inc, c, values[i:], tried)
                tried.append((value, *self._variant(inc, k, c, focus, value, ep)))
            values = self.strategy.refine(c, spec, current, list(tried), self.rng)
            if values:
                self._event(events.Refine(episode=ep, incubation=inc.id, aep=str(c), values=values))
        reason = self.strategy.ended(c, spec, list(tried))
        if reason:
            self._event(events.SearchEnd(episode=ep, incubation=inc.id, aep=str(c), tried=len(tried), reason=reason))

    def _focus(self, c: incubate.AEP):
        """The AEP's action, its focus, the focus's spec (a tuple of them, for a joint or motion AEP)
        and its current setting."""
        k = self.kb[c.action]
        specs = tuple(self.kb.base_action(k).controller.spec(p) for p in c.focus)
        if c.many:
            return k, c.focus, specs, tuple(k.setting()[p] for p in c.focus)
        return k, c.focus, specs[0], k.setting()[c.focus[0]]

    def _call(self, inc: incubate.Incubation, k: KAction, c: incubate.AEP, value) -> Call:
        """The rollout of one variant, as the pool runs it."""
        base = self.kb.base_action(k)
        facts = frozenset(Fact(x.predicate, x.args) for x in self._atoms(inc.failure.missing))
        return Call(base, k.base_args(base, c.args), self._setting(k, c, c.focus, value), facts)

    def _foresee(self, inc: incubate.Incubation, c: incubate.AEP, values: list, tried: list) -> None:
        """Start on the workers the rollouts the loop is likely to ask for next, while some are
        free: `values` (the AEP's next ones), then what the strategy would ask for if each turned
        out as the commonest outcome so far (a space-filling search while nothing changes, a
        grid that fails throughout), then the first values of the AEPs queued after this one.
        The strategy is asked with a copy of the run's generator, so the run's own draws are
        untouched; a guess that proves wrong costs only the rollouts no one reads.  Never more
        than the variant budget leaves."""
        pool = self.rollouts
        if pool is None:
            return
        left = None if self.opt.max_variants is None else max(0, self.opt.max_variants - self.t.variant_executions)
        for token, call in itertools.islice(self._expected(inc, c, values, tried), left):
            if pool.free() <= 0:
                return
            pool.want(self.world, token, call)

    def _expected(self, inc: incubate.Incubation, c: incubate.AEP, values: list, tried: list):
        """(context, call) of the rollouts `_foresee` starts, most likely first."""
        rng = copy.deepcopy(self.rng)
        k, _, spec, current = self._focus(c)
        token = inc.contexts[c.position]
        yield from ((token, self._call(inc, k, c, v)) for v in values)
        guessed = list(tried)
        outcomes = [o for _, o, _ in tried]
        guess = max(outcomes, key=outcomes.count) if outcomes else None
        for _ in range(FORESIGHT):
            if guess is None or not values:
                break
            guessed += [(v, guess, False) for v in values]
            values = self.strategy.refine(c, spec, current, list(guessed), rng)
            yield from ((token, self._call(inc, k, c, v)) for v in values)
        for nxt in inc.queue[:FORESIGHT]:
            k2, _, spec2, current2 = self._focus(nxt)
            token2 = inc.contexts[nxt.position]
            for v in self.strategy.variants(nxt, spec2, current2, list(inc.tried.get(nxt.target, [])), rng):
                yield token2, self._call(inc, k2, nxt, v)

    @staticmethod
    def _setting(k: KAction, c: incubate.AEP, focus: tuple[str, ...], value) -> dict:
        return {**k.setting(), **dict(zip(focus, value if c.many else (value,)))}

    def _variant(self, inc: incubate.Incubation, k: KAction, c: incubate.AEP, focus: tuple[str, ...], value, ep: int):
        """Run one variant from the failure context: (its outcome, accepted).  A joint AEP's
        value is a pair, a motion search's a tuple: one per parameter of its focus.  With
        workers, its rollout is theirs (read only now, after the budgets, in the serial order)."""
        self._check_budgets()
        settings = self._setting(k, c, focus, value)
        done = None
        if self.rollouts is None:
            before = self.restore_world(inc.contexts[c.position])
        else:
            done = self.rollouts.get(self.world, inc.contexts[c.position], self._call(inc, k, c, value))
            self.diverged, before = False, done.before
            self._sim_elsewhere += done.result.sim_s
        self._event(events.Babble(episode=ep, aep=str(c), action=c.action, param=focus, value=value))
        variant = replace(k, settings=tuple(settings.items()))
        result, after, verdict = self.run_action(variant, c.args, before, done)
        self.t.explore_sim_s += result.sim_s
        self.t.variant_executions += 1
        accepted = self.strategy.accept(c, verdict)
        margins = self.margins(inc.failure.missing, done)
        self._event(events.Variant(
            episode=ep, incubation=inc.id, aep=str(c), param=list(focus) if c.many else focus[0],
            value=list(value) if c.many else value, sim_s=result.sim_s,
            missing=list(verdict.missing), margins=margins,
            novel_adds=sorted(map(fact_text, verdict.unexpected.added)),
            novel_deletes=sorted(map(fact_text, verdict.unexpected.deleted)), controller=verdict.message,
            verdict="accepted" if accepted else "rejected"))
        if accepted:
            parent_eff = ground_literals(k.eff, tuple(p.name for p in k.params), c.args)
            self._grow(inc, k, c, settings, parent_eff, after, verdict, ep,
                       None if done is None else (lambda: self._replay(inc, variant, c)))
        self._progress()
        return incubate.Outcome(verdict.controller_ok, after, motion_search.score(margins, after), result.sim_s,
                                tuple(m["margin"] for m in margins)), accepted

    def _replay(self, inc: incubate.Incubation, variant: KAction, c: incubate.AEP) -> None:
        """A worker's variant run again here, so this world is where it left its own (exact): a
        look-ahead goes on from there.  Its simulated time was counted once already."""
        base = self.kb.base_action(variant)
        self.restore_world(inc.contexts[c.position])
        self._sim_elsewhere -= rollout(self.world, base, variant.base_args(base, c.args), variant.setting()).result.sim_s

    def _grow(self, inc, k: KAction, c: incubate.AEP, settings, parent_eff, after, verdict, ep, arrive=None) -> None:
        """Add the accepted variant to Σ and M, with exactly the effects observed; `arrive()` first
        brings this world to the variant's outcome when a worker ran it."""
        k = self.kb.without_lessons(k)
        varied = c.params
        parent = k.parent
        prov = Provenance(parent, varied, tuple(format_value(settings[p]) for p in varied), c.mode, ep, self.opt.seed)
        base_params = self.kb.base_action(k).params
        suffix: tuple[str, ...] = tuple(obj for p, obj in k.bound if _type_of(base_params, p) != LOCATION_TYPE)
        if c.mode == "focused":
            new = replace(k, settings=tuple(settings.items()), provenance=prov, cost=COST_BASE)
        else:
            params, effects, specialise = incubate.lift_effects(k, c.args, parent_eff, after, verdict.unexpected,
                                                                self.model, self.objects)
            new = replace(k, params=params, eff=effects, settings=tuple(settings.items()), provenance=prov,
                          cost=COST_BASE)
            if specialise:  # effects on other entities hold for this binding only
                binding = dict(zip((p.name for p in k.params), c.args))
                names, values = tuple(binding), tuple(binding.values())
                new = replace(new, params=(), pre=ground_literals(k.pre, names, values),
                              eff=ground_literals(effects, names, values), bound=tuple(binding.items()) + k.bound)
                suffix = tuple(obj for p, obj in new.bound if _type_of(base_params, p) != LOCATION_TYPE)
            else:  # named after the types of the entities it was observed on
                suffix += tuple(p.type for p in params if p.type != LOCATION_TYPE)
        entities = tuple(a for a, p in zip(c.args, k.params) if p.type != LOCATION_TYPE)
        new = self.kb.named(new, variant_name(parent, settings, varied, suffix),
                            variant_name(parent, settings, varied, suffix + entities))
        if self.kb.add(new):
            found = incubate.Discovery(c, new.name, after, lambda: self._look_ahead(inc, c, new, after, ep, arrive))
            if self.strategy.promote(inc, found):
                inc.untried.append(new.name)
            self.found_in[new.name] = inc
            self.found_on[new.name] = c.args
            self.found_by[new.name] = c
            self.found_at[new.name] = self.t.variant_executions
            self._event(events.Learned(episode=ep, incubation=inc.id, action=new.name, mode=c.mode,
                                       params=[f"{p.name}: {p.type}" for p in new.params],
                                       pre=[literal_text(x) for x in new.pre], eff=[literal_text(x) for x in new.eff],
                                       settings=dict(new.settings)))

    def _look_ahead(self, inc: incubate.Incubation, c: incubate.AEP, new: KAction, after, ep: int,
                    arrive=None) -> incubate.LookAhead:
        """Run the rest of the failed plan on from a discovery's outcome (the world as its variant
        left it): after the step it replaced (focused) or from the step before which it ran
        (defocused; a motion, after the failing step it stands in for).  Simulated time counts as exploration."""
        if arrive is not None:
            arrive()
        start = c.position if c.mode == "defocused" else c.position + 1  # a motion replaces a_f
        state, failed_at, missing = after, None, ()
        for i in range(start, len(inc.plan)):
            step = inc.plan[i]
            result, state_after, verdict = self.run_action(self.kb[step.name], step.args, state)
            self.t.explore_sim_s += result.sim_s
            state = state_after
            if not verdict.ok:
                failed_at, missing = i, verdict.missing or ("controller failure",)
                break
        self._event(events.LookAhead(episode=ep, incubation=inc.id, action=new.name, failed_at=failed_at,
                                     missing=list(missing), margins=self.margins(missing)))
        return incubate.LookAhead(failed_at, tuple(missing))

    # ---- after success -----------------------------------------------------------------
    def _learn_from_success(self, plan: Plan, ep: int) -> None:
        """Make the lesson stick in Σ: prefer every learned action of the plan that worked,
        and resolve the incubations whose failing action it carried out."""
        self.success_actions = sorted({s.name for s in plan.steps if self.kb[s.name].learned})
        for name in self.success_actions:
            self.kb.prefer(name)
            found = self.found_at.get(name)
            if found is not None:
                t = self.t.variant_executions_to_success
                self.t.variant_executions_to_success = found if t is None else max(t, found)
        self._resolve(plan.steps, len(plan.steps), ep)

    def _resolve(self, steps, done: int, ep: int) -> None:
        """Incubations whose failing action succeeded among the first `done` steps are resolved.

        What they learned and used before that step is preferred from now on (a fix
        is kept while a later failure is incubated), and each defocused discovery
        among it teaches the failing action a precondition, grounded through the
        discovery's step and lifted to the failing step's arguments."""
        for inc in self.incubations.values():
            failing = (inc.failure.action, inc.failure.args)
            at = next((j for j in range(done) if self.kb.base_call(steps[j]) == failing), None)
            if inc.resolved or at is None:
                continue
            inc.resolved = True
            fixes = [(i, s) for i, s in enumerate(steps[:at + 1]) if self.found_in.get(s.name) is inc]
            for _, s in fixes:
                self.kb.prefer(s.name)
            self.resolutions.append(tuple(dict.fromkeys(s.name for _, s in fixes)))
            self._event(events.Resolved(episode=ep, incubation=inc.id, failure=str(inc.failure),
                                        by=sorted({s.name for _, s in fixes})))
            for i, s in fixes:
                k = self.kb[s.name]
                if k.provenance.mode == "focused":
                    self._condition(k, inc, ep)
                if k.provenance.mode != "defocused" or i == at:
                    continue
                for lit in precondition_lessons(novel_effects(self.kb, k, s.args), self.kb[steps[at].name],
                                                steps[at].args):
                    if self.kb.add_precondition(steps[at].name, lit):
                        self._event(events.Revised(episode=ep, incubation=inc.id, action=steps[at].name,
                                                   precondition=literal_text(lit), because=s.name))

    def _condition(self, k: KAction, inc: incubate.Incubation, ep: int) -> None:
        """Tell the planner where a focused variant applies: the preconditions the strategy
        draws from the contexts where it and its parent worked or failed."""
        c = self.contexts
        for lit in self.strategy.conditions(k, c.get((k.name, True), []), c.get((k.parent, True), []),
                                            c.get((k.parent, False), [])):
            if self.kb.add_precondition(k.name, lit):
                self._event(events.Conditioned(episode=ep, incubation=inc.id, action=k.name,
                                               precondition=literal_text(lit), parent=k.parent))

    def teach(self, snapshot) -> dict[str, str | None]:
        """Write what this run learned into K as preconditions and facts (cps/lessons.py), unless
        the paper's cost-only knowledge is asked for (`knowledge_form`); the discoveries kept once
        (merged name -> kept name) and the credited variants that are no discovery (-> None)."""
        if self.opt.knowledge_form == "context":
            return lessons.teach(self.kb, self.seen, self.resolutions, snapshot)
        return {}

    def summary(self) -> dict:
        t = self.t
        return {
            "scenario": self.model.name,
            "seed": self.opt.seed,
            "strategy": self.opt.strategy,
            "delta": self.opt.delta,
            "grid": self.opt.grid,
            "accept": self.opt.accept,
            "planner": self.opt.planner,
            "solved": self.solved,
            "end": self.end_reason,
            "noe": t.noe,
            "episodes": t.episodes,
            "failures": t.failures,
            "tac_sim_s": t.exec_sim_s + t.explore_sim_s,
            "exec_sim_s": t.exec_sim_s,
            "final_exec_sim_s": t.final_exec_sim_s,
            "explore_sim_s": t.explore_sim_s,
            "sim_s_total": self.world.sim_time + self._sim_elsewhere,
            "variant_executions": t.variant_executions,
            "variant_executions_to_success": t.variant_executions_to_success,
            "success_actions": self.success_actions,
            "learned_actions": sorted(a.name for a in self.kb.learned()),
            "planning_wall_s": t.planning_wall_s,
            "reset_wall_s": t.reset_wall_s,
            "incubation_wall_s": t.incubation_wall_s,
            "jobs": self.opt.jobs,
            "rollouts_unread": 0 if self.rollouts is None else self.rollouts.started - self.rollouts.read,
        }


@dataclass(frozen=True)
class Execution:
    """One execution of a plan."""

    failed_at: int | None  # a_f, or None if every action did what it says
    missing: tuple[str, ...]  # a_f's missing effects
    tokens: list  # the world saved before each executed step
    trail: list  # (atoms before, atoms after) of each executed step
    state: frozenset  # the atoms at the end
    sim_s: float


def _type_of(params, name: str) -> str:
    return next(p.type for p in params if p.name == name)


def novel_effects(kb: KnowledgeBase, k: KAction, args: tuple[str, ...]) -> tuple[Literal, ...]:
    """What the learned action `k`, as the plan step `k(args)`, achieves beyond its
    parent, grounded on the step's actual arguments."""
    base = kb.base_action(k)
    base_args = k.base_args(base, args)
    own = ground_literals(k.eff, tuple(p.name for p in k.params), args)
    parent = set(ground_literals(base.eff, tuple(p.name for p in base.params), base_args))
    return tuple(e for e in own if e not in parent)


def precondition_lessons(novel: tuple[Literal, ...], failed: KAction, failed_args: tuple[str, ...]) -> list[Literal]:
    """Ground novel effects of a discovery that a_f, as the step `failed(failed_args)`,
    should require from now on.

    Those that mention a_f's arguments are lifted to a_f's parameters (e.g.
    `powered(?h)` for cook); if none does, all positive novel effects, grounded
    (constants of the domain, never a bare parameter name).  An atom naming an
    entity that is spelt like one of a_f's parameters cannot be written apart
    from that parameter, so it teaches nothing."""
    to_param = {a: p.name for p, a in zip(failed.params, failed_args)}
    names = {p.name for p in failed.params}
    gained = [e for e in novel if e.positive and not any(a in names and a not in to_param for a in e.args)]
    lifted = [Literal(e.predicate, tuple(to_param.get(a, a) for a in e.args)) for e in gained
              if any(a in to_param for a in e.args)]
    lifted = [lit for lit in lifted if lit not in failed.pre]
    return lifted or [e for e in gained if e not in failed.pre]
