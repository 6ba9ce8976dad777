"""The strategy interface and the informed strategy (issue 11), on the symbolic backend.

The paper strategy is pinned: its traces for a few seeds are digested and must
not change (they are the traces of the commit before the interface existed).
The informed strategy's parts are each checked where they act: credit
assignment orders the AEPs, pruning and look-ahead decide Ψ, bisection finds a
narrow window, and the whole solves the paper's scenarios with fewer failed
episodes than the paper strategy on the same seeds.  One slow test runs PyBullet:
the heavy tenth push, which only the joint search solves.
"""

import hashlib
import json
import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from cpsdsl.cps import incubate
from cpsdsl.cps.agent import Options
from cpsdsl.cps.informed import (JOINT_BUDGET, REFINE_BUDGET, InformedStrategy, bisect, blame, densify, joint_search,
                                 latent_types)
from cpsdsl.cps.kb import KnowledgeBase
from cpsdsl.cps.replay import plan_clip
from cpsdsl.cps.run import run_scenario
from cpsdsl.lang import load
from cpsdsl.model import Fact, Literal, ParamSpec
from cpsdsl.rundir import read_run
from cpsdsl.symbolic.rules import load_rules
from conftest import ROOT, records, shared_run, strict_domain

pytestmark = pytest.mark.physics

RULES = ROOT / "scenarios" / "kitchen.rules.yaml"


def run(name: str, out: Path, strategy: str = "paper", seed: int = 0, novelty: str | None = None) -> dict:
    """A symbolic run into `out`: the pinned digests and the comparisons read the same runs, made
    once (conftest.shared_run)."""
    scenario = ROOT / "scenarios" / f"{name}.cps"
    return shared_run(scenario, novelty or load(scenario).novelties[0].name, Options(seed=seed, strategy=strategy),
                      backend="symbolic", rules=RULES, into=out)[0]


ADDED = {"context_episode", "context_step", "margins"}  # record fields added since (issues 15, 23): not the strategy's doing


@pytest.mark.parametrize("name, seed, digest", [
    ("heavy_cover", 0, "55add42bdf64d366"),
    ("heavy_cover", 1, "eb59f54d04816fb1"),
    ("light_cover", 2, "d0bce6c6f3a4c74a"),
    ("burner", 0, "d476091b849ae0aa"),
])
def test_the_paper_strategy_is_pinned(name, seed, digest, tmp_path):
    run(name, tmp_path, seed=seed)
    text = "\n".join(json.dumps({k: v for k, v in r.items() if "wall" not in k and k not in ADDED}, sort_keys=True)
                     for r in records(tmp_path))
    assert hashlib.sha256(text.encode()).hexdigest()[:16] == digest


def test_every_registered_strategy_runs_and_ablations_switch_one_part_off():
    for name in incubate.STRATEGIES:
        s = incubate.strategy(Options(strategy=name))
        assert s.name == name
    full = incubate.strategy(Options(strategy="informed"))
    assert isinstance(full, InformedStrategy) and full.parts == frozenset(incubate.INFORMED_PARTS)
    for part in incubate.INFORMED_PARTS:
        s = incubate.strategy(Options(strategy=f"informed-no-{part}"))
        assert s.parts == full.parts - {part}
    assert not incubate.strategy(Options(strategy="informed-no-explore")).keep_exploring


@pytest.mark.parametrize("name", ["heavy_cover", "light_cover", "burner"])
def test_informed_needs_fewer_failed_episodes_than_the_paper_on_the_same_seeds(name, tmp_path):
    for seed in (0, 1):
        paper = run(name, tmp_path / f"p{seed}", "paper", seed)
        informed = run(name, tmp_path / f"i{seed}", "informed", seed)
        assert paper["solved"] and informed["solved"]
        assert informed["noe"] <= min(paper["noe"], 2), (seed, paper["noe"], informed["noe"])


def test_credit_assignment_blames_the_push_that_lost_the_cover(tmp_path):
    """Light cover: cover_obj fails five steps after the push that threw the cover off the table."""
    run("light_cover", tmp_path, "informed")
    first = records(tmp_path, "aep_list")[0]
    assert first["mode"] == "focused" and first["aeps"][0].startswith("push(cover")
    inc = next(r for r in records(tmp_path, "incubation"))
    assert inc["action"] == "cover_obj"


def test_blame_and_latent_types_directly():
    model = load(ROOT / "scenarios" / "light_cover.cps")
    kb = KnowledgeBase.from_model(model)
    from cpsdsl.model import Fact
    from cpsdsl.pddl.planner import Step

    plan = [Step("push", ("cover", "loc_a")), Step("shake", ("cup",)), Step("cover_obj", ("cup", "cover", "burner"))]
    reach = Fact("reachable", ("cover",))
    s0 = frozenset({reach, Fact("at", ("cover", "loc_a"))})
    s1 = frozenset()  # the push lost `reachable(cover)`
    inc = incubate.Incubation(1, incubate.Failure("cover_obj", ("cup", "cover", "burner"), ("covered(cup)",)),
                              plan=plan, failed_at=2, trail=[(s0, s1), (s1, s1), (s1, s1)])
    assert blame(inc, kb) == [0]
    burner = KnowledgeBase.from_model(load(ROOT / "scenarios" / "burner.cps"))
    assert latent_types(burner) == {"button"}  # `pressed` changes under no action, and no action takes a button


def test_pruning_keeps_symbolically_idle_variants_out_of_psi(tmp_path):
    run("light_cover", tmp_path, "informed-no-probe")  # with probes the orientation's bound solves first
    learned = {r["action"] for r in records(tmp_path, "learned")}
    forced = {r["forced"] for r in records(tmp_path, "episode") if r.get("forced")}
    assert forced < learned  # some accepted variants stayed in M only
    assert all(r["action"] in learned for r in records(tmp_path, "look_ahead"))


def test_look_ahead_time_is_counted_as_exploration(tmp_path):
    s = run("light_cover", tmp_path, "informed-no-prune")
    variants = sum(r["sim_s"] for r in records(tmp_path, "variant"))
    assert records(tmp_path, "look_ahead") and s["explore_sim_s"] > variants + 1e-9


def test_one_failed_episode_babbles_aep_after_aep_only_when_exploring(tmp_path):
    run("burner", tmp_path / "a", "informed")
    run("burner", tmp_path / "b", "informed-no-explore")
    per_episode = lambda out: max(  # noqa: E731
        sum(1 for r in records(out, "aep") if r["episode"] == e) for e in {r["episode"] for r in records(out, "aep")})
    assert per_episode(tmp_path / "a") > 1 and per_episode(tmp_path / "b") == 1


def test_bisection_finds_a_window_the_grid_misses():
    """A synthetic outcome: too little below 0.05, success in [0.05, 0.06], too much above."""
    spec = ParamSpec("movement_magnitude", "continuous", 0.13, 0.01, 0.3, "m")

    def outcome(v):
        return "low" if v < 0.05 else ("ok" if v <= 0.06 else "high")

    grid = incubate.variant_values(spec, 3, "paper", 0.13, None)
    tried = [(v, outcome(v), outcome(v) == "ok") for v in grid]
    assert not any(ok for _, _, ok in tried)  # the Δn = 3 grid misses it
    while not any(ok for _, _, ok in tried) and len(tried) < REFINE_BUDGET:
        more = bisect(spec, 0.13, tried, REFINE_BUDGET - len(tried))
        assert more, tried
        tried += [(v, outcome(v), outcome(v) == "ok") for v in more]
    assert any(ok for _, _, ok in tried) and len(tried) <= REFINE_BUDGET
    # where every value behaves alike there is no boundary to bisect: nothing more is tried
    assert bisect(spec, 0.13, [(v, "same", False) for v in grid], 8) == []


def test_finer_passes_find_a_window_whose_neighbours_behave_alike():
    """Success only in [0.14, 0.16]: the Δn grid and everything around it say `falls`."""
    spec = ParamSpec("movement_magnitude", "continuous", 0.13, 0.01, 0.3, "m")

    def outcome(v):
        return "ok" if 0.14 <= v <= 0.16 else "falls"

    tried = [(v, outcome(v), outcome(v) == "ok") for v in incubate.variant_values(spec, 3, "paper", 0.13, None)]
    assert bisect(spec, 0.13, tried, 8) == []  # no boundary on the grid
    for _ in range(3):  # DENSE_PASSES
        if any(ok for _, _, ok in tried):
            break
        tried += [(v, outcome(v), outcome(v) == "ok") for v in densify(spec, 0.13, tried, REFINE_BUDGET - len(tried))]
    assert any(ok for _, _, ok in tried) and len(tried) <= REFINE_BUDGET


def test_a_narrow_window_scenario_is_solved_by_informed_and_not_by_the_paper(tmp_path):
    rules = load_rules(ROOT / "scenarios" / "narrow_window.rules.yaml")
    model = load(ROOT / "scenarios" / "narrow_window.cps")
    out = {}
    for strategy in ("paper", "informed"):
        out[strategy] = run_scenario(model, model.novelties[0].name, Options(seed=0, strategy=strategy),
                                     tmp_path / strategy, backend="symbolic", world_options={"rules": rules})
    assert not out["paper"]["solved"] and out["informed"]["solved"] and out["informed"]["noe"] <= 2


def test_informed_on_the_worlds_beyond_the_paper(tmp_path):
    """The scenarios of issue 9, none tuned for this strategy: two novelties in one world
    (two incubations, the lesson on cook), distractor lids (never in a plan), and the
    unsolvable control (it ends, with a valid run directory).  conftest.py parses, validates
    and plans every learned domain these runs leave."""
    two = run("two_novelties", tmp_path / "two", "informed")
    assert two["solved"] and two["noe"] <= 2
    served = [r["action"] for r in records(tmp_path / "two", "incubation") if not r["resumed"]]
    assert served[:2] == ["cover_obj", "cook"]
    assert [(r["action"], r["precondition"]) for r in records(tmp_path / "two", "revised")] == [("cook", "powered(h)")]
    lids = run("two_lids", tmp_path / "lids", "informed")
    assert lids["solved"] and lids["noe"] <= 1
    planned = {a for r in records(tmp_path / "lids", "episode") for step in r["plan"]
               for a in re.findall(r"\w+", step.split("(", 1)[1])}
    assert planned and not planned & {"mug", "mug_lid", "cap"}
    dead = run("dead_burner", tmp_path / "dead", "informed")
    assert not dead["solved"] and dead["end"].startswith("no candidates left to explore (incubation 1: margins flat")


# ---- two parameters jointly, contextual preconditions (issue 11 parts 5 and 6) -----------------

def test_the_joint_search_finds_every_quarter_window_and_is_deterministic():
    """Nothing but failures to learn from until the window is hit: the worst case of the
    guarantee stated in `joint_search`."""
    a, b = ParamSpec("a", "continuous", 0.0, 0.0, 1.0), ParamSpec("b", "continuous", 0.4, 0.0, 1.0)

    def search(x0, y0, w):
        tried = []
        while values := joint_search((a, b), (0.0, 0.4), tried):
            (x, y), = values
            hit = x0 <= x <= x0 + w and y0 <= y <= y0 + w
            tried.append(((x, y), "free" if hit else "stuck", hit))
        return tried

    for x0 in np.linspace(0, 0.75, 21):
        for y0 in np.linspace(0, 0.75, 21):
            tried = search(x0, y0, 0.25)
            assert tried[-1][2] and len(tried) <= JOINT_BUDGET, (x0, y0)
    assert search(0.3, 0.6, 0.1) == search(0.3, 0.6, 0.1)  # no random draw
    assert len(search(2, 2, 0.1)) == JOINT_BUDGET  # bounded when there is nothing to find


def test_a_success_that_needs_two_parameters_at_once_is_found_by_the_joint_search(tmp_path):
    """Without the `flat` part's orthogonal array (which finds it first: tests/test_early_stop.py)."""
    rules = load_rules(ROOT / "scenarios" / "wedged_cover.rules.yaml")
    model = load(ROOT / "scenarios" / "wedged_cover.cps")
    out = {s: run_scenario(model, "wedged", Options(seed=0, strategy=s), tmp_path / s, backend="symbolic",
                           world_options={"rules": rules}) for s in ("paper", "informed-no-flat")}
    assert not out["paper"]["solved"]
    assert out["informed-no-flat"]["solved"] and out["informed-no-flat"]["noe"] == 1
    learned = records(tmp_path / "informed-no-flat", "learned")
    assert [set(r["settings"]) for r in learned][-1] >= {"orientation", "movement_magnitude"}
    (winner,) = out["informed-no-flat"]["success_actions"]
    settings = next(r["settings"] for r in learned if r["action"] == winner)
    assert 100 <= settings["orientation"] <= 140 and 0.2 <= settings["movement_magnitude"] <= 0.27
    joint = [r for r in records(tmp_path / "informed-no-flat", "variant") if isinstance(r["param"], list)]
    assert joint and len(joint) <= 3 * JOINT_BUDGET and all(len(r["value"]) == 2 for r in joint)
    # `cpsdsl replay --variant` finds where a joint variant and a probe ran, with their settings
    trail = read_run(tmp_path / "informed-no-flat")
    (step,) = plan_clip(trail, variant=winner).steps
    assert step.settings == settings
    variants = records(tmp_path / "informed-no-flat", "variant")
    k = next(i for i, r in enumerate(variants, 1) if r["aep"].endswith("#probe"))
    (step,) = plan_clip(trail, variant=str(k)).steps
    assert step.settings[variants[k - 1]["param"]] == variants[k - 1]["value"]


def test_contexts_are_lifted_and_told_apart():
    kb = KnowledgeBase.from_model(load(ROOT / "scenarios" / "tall_block.cps"))
    push = kb["push"]
    state = frozenset({Fact("at", ("tower", "loc_b")), Fact("tall", ("tower",)), Fact("at", ("short", "loc_a")),
                       Fact("is_visible", ("tower",))})
    ctx = incubate.context_of(state, push, ("tower", "loc_b"), kb.model)
    assert ctx == {Literal("at", ("o", "from")), Literal("tall", ("o",)), Literal("is_visible", ("o",))}
    short = incubate.context_of(state | {Fact("is_visible", ("short",))}, push, ("short", "loc_a"), kb.model)
    assert incubate.distinguishing([ctx], [short]) == (Literal("tall", ("o",)),)
    assert incubate.distinguishing([short], [ctx]) == (Literal("tall", ("o",), False),)
    assert incubate.distinguishing([ctx], []) == ()  # the parent never worked: nothing to tell apart
    assert incubate.context_of(state, push, ("tower", "tower"), kb.model) == frozenset()


def test_a_variant_is_tried_where_it_was_found_and_learns_where_it_applies(tmp_path):
    """tall_block: the long push found on the tall, heavy block would throw the short one
    off the table.  Every strategy tries it on the tall block (not on whichever block the
    planner likes); informed also learns `tall(?o)`, so knowledge reused in a new run keeps
    the parent for the short block, where knowledge without it fails."""
    rules = load_rules(ROOT / "scenarios" / "tall_block.rules.yaml")
    model = load(ROOT / "scenarios" / "tall_block.cps")

    def go(strategy, out, knowledge=None, form="context"):
        return run_scenario(model, "sand", Options(seed=0, strategy=strategy, knowledge_form=form), out,
                            backend="symbolic", world_options={"rules": rules}, knowledge=knowledge)

    for s in ("paper", "informed-no-context", "informed"):
        assert go(s, tmp_path / s)["solved"]
        forced = [r for r in records(tmp_path / s, "episode") if r["forced"]]
        assert forced and all(f"{r['forced']}(tower, loc_b)" in r["plan"] for r in forced)
    assert [(r["action"], r["precondition"]) for r in records(tmp_path / "informed", "conditioned")] == \
        [("push_movement_magnitude_0_2033", "tall(o)")]
    assert "(tall ?o)" in (tmp_path / "informed" / "domain.learned.pddl").read_text()
    assert not records(tmp_path / "informed-no-context", "conditioned")
    reused = go("informed", tmp_path / "reuse", tmp_path / "informed")
    assert reused["solved"] and reused["noe"] == 0
    # the paper's cost-only knowledge cannot say where the variant applies (issue 22: the lessons
    # of cps/lessons.py, written for every strategy by default, can; tests/test_knowledge_meaning.py)
    # it throws the short block off once; the failure then limits the kept variant there (a learned
    # action that fails in a later world, cps/lessons.limit) and the parent pushes the short block
    go("informed-no-context", tmp_path / "costs-only", form="costs")
    blind = go("informed", tmp_path / "reuse-blind", tmp_path / "costs-only")
    assert blind["solved"] and blind["noe"] == 1 and blind["failures"] == ["push_movement_magnitude_0_2033"]
    assert [r["because"] for r in records(tmp_path / "reuse-blind", "revised")] == \
        ["failed here: push_movement_magnitude_0_2033(short, loc_a)"]


def test_a_probe_tries_the_furthest_grid_value_and_the_grid_does_not_repeat_it():
    s = incubate.strategy(Options(strategy="informed"))
    spec = ParamSpec("orientation", "continuous", 0.0, 0.0, 180.0, "deg")
    aep = incubate.AEP("push", ("cover", "loc_a"), ("orientation",), "focused", 0)
    grid = s.variants(aep, spec, 0.0, [], None)
    probe = s.variants(replace(aep, probe=True), spec, 0.0, [], None)
    assert probe == [180.0] and 180.0 in grid
    rest = s.variants(aep, spec, 0.0, [(180.0, (True, frozenset()), False)], None)
    assert sorted(rest + probe) == sorted(grid)  # a reordering: nothing added, nothing dropped
    assert s.refine(replace(aep, probe=True), spec, 0.0, [(180.0, (True, frozenset()), False)], None) == []
    mid = ParamSpec("orientation", "continuous", 90.0, 0.0, 180.0, "deg")
    assert s.variants(replace(aep, probe=True), mid, 90.0, [], None) == [0.0]  # a tie: the grid's first


def test_probes_come_before_every_grid_and_find_successes_sooner(tmp_path):
    probed, unprobed = [], []
    for seed in range(6):
        a = run("heavy_cover", tmp_path / f"a{seed}", "informed", seed=seed)
        b = run("heavy_cover", tmp_path / f"b{seed}", "informed-no-probe", seed=seed)
        probed.append(a["variant_executions_to_success"])
        unprobed.append(b["variant_executions_to_success"])
        lists = [r["aeps"] for r in records(tmp_path / f"a{seed}", "aep_list") if r["aeps"]]
        first = lists[0]
        n = sum(x.endswith("#probe") for x in first)
        assert n and all(x.endswith("#probe") for x in first[:n]) and first[n:] == [x[:-6] for x in first[:n]]
    assert a["solved"] and sum(probed) < sum(unprobed), (probed, unprobed)


@pytest.mark.slow
def test_in_physics_only_the_joint_search_solves_the_heavy_tenth_push(tmp_path):
    """PyBullet (about two minutes): the heavy cover and a push that travels a tenth.  Neither
    parameter alone moves the cover; the far side and the longest travel together do."""
    model = load(ROOT / "scenarios" / "heavy_tenth_push.cps")
    out = {s: run_scenario(model, "heavier_short", Options(seed=0, strategy=s), tmp_path / s)
           for s in ("informed-no-joint", "informed")}
    assert not out["informed-no-joint"]["solved"]
    assert out["informed"]["solved"] and out["informed"]["noe"] == 1
    (winner,) = out["informed"]["success_actions"]
    settings = next(r["settings"] for r in records(tmp_path / "informed", "learned") if r["action"] == winner)
    assert settings["orientation"] != 0 and settings["movement_magnitude"] != 0.13  # both moved from the default
    original = run_scenario(model, None, Options(seed=0, strategy="informed"), tmp_path / "original")
    assert original["solved"] and original["noe"] == 0  # the full travel takes the light cover off
    strict_domain(tmp_path / "informed" / "domain.learned.pddl")


def test_in_physics_a_probe_finds_the_wedge_push_sooner(tmp_path):
    """PyBullet, a world nobody tuned the strategy for (an OBJ wedge, 8 kg): the push toward the
    robot over its slope moves it, and the probes try that bound before any grid."""
    model = load(ROOT / "scenarios" / "wedge_push.cps")
    counts = {}
    for s in ("informed", "informed-no-probe"):
        for seed in (0, 1):
            out = tmp_path / f"{s}-{seed}"
            summary = run_scenario(model, model.novelties[0].name, Options(seed=seed, strategy=s), out)
            assert summary["solved"] and summary["noe"] == 1
            strict_domain(out / "domain.learned.pddl")
            counts[s, seed] = summary["variant_executions_to_success"]
    assert all(counts["informed", seed] <= 3 for seed in (0, 1))  # a bound of one of push's three parameters
    assert sum(counts["informed", seed] for seed in (0, 1)) < sum(counts["informed-no-probe", seed] for seed in (0, 1))
