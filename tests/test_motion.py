"""Issue 23: the motion skill, the motion search from the failure state, and what it learns.

scenarios/sideways_crate.cps: a crate must be slid onto a place across the line from the
arm's base, which no push (the one known controller) can do; crate_short_push.cps, a
control a push variant solves; anchored_crate.cps, a control no motion solves.  The agent runs are
symbolic (milliseconds a rollout); the one PyBullet test shows that contact physics,
not the symbolic rule, lets a sideways stroke do it, and that the default is a no-op.
"""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from cpsdsl.cps import motion_search
from cpsdsl.cps.agent import Options
from cpsdsl.cps.run import run_scenario
from cpsdsl.lang import load
from cpsdsl.symbolic.rules import load_rules
from conftest import ROOT, records

pytestmark = pytest.mark.physics

SCENARIO = ROOT / "scenarios" / "sideways_crate.cps"
RULES = load_rules(ROOT / "scenarios" / "crates.rules.yaml")
SIDEWAYS = {"y_from": -0.11, "z_from": -0.02, "y_to": 0.05, "z_to": -0.02}  # a stroke across the line, at the crate's side


def run(out, scenario: str = "sideways_crate", strategy: str = "informed", seed: int = 0, **kw) -> dict:
    model = load(ROOT / "scenarios" / f"{scenario}.cps")
    return run_scenario(model, model.default_novelty(), Options(seed=seed, strategy=strategy), out,
                        backend="symbolic", world_options={"rules": RULES}, **kw)


def of_type(out, kind: str) -> list[dict]:
    return [r for r in records(out) if r["type"] == kind]


def rollouts(out) -> list[dict]:
    """The motion search's variant records (a value for every parameter of the stroke)."""
    return [r for r in of_type(out, "variant") if isinstance(r["param"], list) and "x_from" in r["param"]]


def test_no_variant_slides_the_crate_aside_but_a_motion_does(tmp_path):
    without = run(tmp_path / "a", strategy="informed-no-motion")
    assert not without["solved"] and without["end"] == "no candidates left to explore"
    assert not rollouts(tmp_path / "a")
    found = run(tmp_path / "b")
    assert found["solved"], found["end"]
    motion = [a for a in found["success_actions"] if a.startswith("stroke_")]
    assert motion, found["success_actions"]
    ends = of_type(tmp_path / "b", "search_end")
    assert len(ends) == 1 and ends[0]["reason"].startswith("a motion met every missing effect")
    # the search began only after every other stage: the variants tried before it are the same
    first = of_type(tmp_path / "b", "variant").index(rollouts(tmp_path / "b")[0])
    assert first == without["variant_executions"]
    learned = next(r for r in of_type(tmp_path / "b", "learned") if r["action"] == motion[0])
    assert learned["mode"] == "motion" and "at(crate, loc_b)" in learned["eff"]
    assert "mode=motion" in (tmp_path / "b" / "domain.learned.pddl").read_text()


def test_the_motion_search_does_not_start_where_a_variant_suffices(tmp_path):
    summary = run(tmp_path, scenario="crate_short_push")
    assert summary["solved"] and not of_type(tmp_path, "search_end")
    assert all("stroke" not in a for a in summary["learned_actions"])


def test_a_world_no_motion_solves_ends_unsolved_within_the_budget_saying_why(tmp_path):
    """Without the `flat` part, which ends this search after one generation (tests/test_early_stop.py)."""
    summary = run(tmp_path, scenario="anchored_crate", strategy="informed-no-flat")
    assert not summary["solved"] and summary["end"] == "no candidates left to explore"
    (end,) = of_type(tmp_path, "search_end")
    assert end["tried"] == motion_search.MOTION_ROLLOUTS
    assert end["reason"].startswith(f"rollout budget ({motion_search.MOTION_ROLLOUTS}) spent; best score")
    tried = rollouts(tmp_path)
    assert len(tried) == motion_search.MOTION_ROLLOUTS and all(r["margins"] for r in tried)


def test_the_same_seed_gives_the_same_trace_and_learned_domain_and_another_seed_another_search(tmp_path):
    run(tmp_path / "a")
    run(tmp_path / "b")
    run(tmp_path / "c", seed=1)
    strip = lambda out: [json.dumps({k: v for k, v in r.items() if "wall" not in k}, sort_keys=True)  # noqa: E731
                         for r in records(out)]
    assert strip(tmp_path / "a") == strip(tmp_path / "b")
    for f in ("domain.learned.pddl", "controllers.yaml"):
        assert (tmp_path / "a" / f).read_bytes() == (tmp_path / "b" / f).read_bytes()
    values = lambda out: [r["value"] for r in rollouts(out)][:motion_search.MOTION_POPSIZE]  # noqa: E731
    assert values(tmp_path / "a") != values(tmp_path / "c")


def test_random_search_is_the_other_optimiser_within_the_same_bounds_and_budget(tmp_path):
    run(tmp_path / "cma", scenario="sideways_crate")  # margins move here: no `flat` probe first
    run(tmp_path / "random", scenario="sideways_crate", strategy="informed-motion-random")
    stroke = load(SCENARIO).action("stroke").controller
    cma, rnd = rollouts(tmp_path / "cma"), rollouts(tmp_path / "random")
    assert cma and rnd and max(len(rnd), len(cma)) <= motion_search.MOTION_ROLLOUTS
    assert [r["value"] for r in rnd] != [r["value"] for r in cma]
    for r in rnd + cma:
        for name, v in zip(r["param"], r["value"]):
            spec = stroke.spec(name)
            assert spec.lower <= v <= spec.upper


def test_a_learned_motion_is_reused_from_knowledge_at_noe_0(tmp_path):
    run(tmp_path / "first")
    again = run(tmp_path / "again", knowledge=tmp_path / "first")
    assert again["solved"] and again["noe"] == 0 and any(a.startswith("stroke_") for a in again["success_actions"])


def test_the_default_motion_is_a_no_op_and_a_sideways_stroke_slides_the_crate_in_pybullet():
    pytest.importorskip("pybullet")
    import cpsdsl

    model = load(SCENARIO)
    world = cpsdsl.open_world(model, "aside", backend="pybullet")
    try:
        stroke, start = model.action("stroke"), world.save()
        before = world.observe()
        assert world.execute(stroke, ("crate",), {}).ok
        assert world.observe() == before
        world.restore(start)
        result = world.execute(stroke, ("crate",), SIDEWAYS)
        after = {(f.predicate, f.args) for f in world.observe()}
        assert result.ok and ("at", ("crate", "loc_b")) in after and ("at", ("crate", "loc_c")) not in after
        world.restore(start)
        world.execute(model.action("slide"), ("crate", "loc_c", "loc_b"), {"orientation": 180})
        assert ("at", ("crate", "loc_b")) not in {(f.predicate, f.args) for f in world.observe()}
    finally:
        world.close()


def test_the_score_is_the_smallest_margin_and_an_unmeasured_effect_counts_by_whether_it_holds():
    from cpsdsl.model import Fact

    held = frozenset({Fact("at", ("crate", "loc_b"))})
    margins = [{"effect": "at(crate, loc_b)", "margin": None}, {"effect": "not at(crate, loc_c)", "margin": -0.02}]
    assert motion_search.score(margins, held) == -0.02
    assert motion_search.score(margins[:1], held) == 0.0
    assert motion_search.score(margins[:1], frozenset()) == motion_search.NO_SCORE


def test_a_generation_is_a_pure_function_of_the_rollouts_tried_and_the_budgets_end_it():
    from cpsdsl.cps.incubate import AEP, Outcome

    stroke = load(SCENARIO).action("stroke").controller
    specs = tuple(stroke.params)
    aep = AEP("stroke", ("crate",), tuple(s.name for s in specs), "motion", 0, motion=5, goal=("at(crate, loc_b)",))
    first = motion_search.generation(aep, specs, [], "cma")
    assert len(first) == motion_search.MOTION_POPSIZE and first == motion_search.generation(aep, specs, [], "cma")
    assert all(s.lower <= v <= s.upper for row in first for s, v in zip(specs, row))
    tried = [(v, Outcome(True, frozenset(), -0.05 + 0.001 * i, 1.0), False) for i, v in enumerate(first)]
    second = motion_search.generation(aep, specs, tried, "cma")
    assert second != first and second == motion_search.generation(aep, specs, list(tried), "cma")
    spent = [(v, Outcome(True, frozenset(), -0.05, 1.0), False) for v in first] * (motion_search.MOTION_ROLLOUTS // 8)
    assert motion_search.generation(aep, specs, spent, "cma") == []
    assert motion_search.ended(aep, specs, spent, "cma").startswith("rollout budget")
    slow = [(v, Outcome(True, frozenset(), -0.05, motion_search.MOTION_SIM_S), False) for v in first[:1]]
    assert motion_search.ended(aep, specs, slow, "random").startswith("simulated-time budget")
    done = [(first[0], Outcome(True, frozenset(), 0.01, 1.0), True)]
    assert motion_search.generation(aep, specs, done, "random") == []


def test_the_gp_optimiser_is_seeded_in_bounds_spreads_a_generation_and_climbs_toward_the_best():
    from cpsdsl.cps.incubate import AEP, Outcome

    specs = tuple(load(SCENARIO).action("stroke").controller.params)
    aep = AEP("stroke", ("crate",), tuple(s.name for s in specs), "motion", 0, motion=5, goal=("at(crate, loc_b)",))
    first = motion_search.generation(aep, specs, [], "gp")
    assert len(first) == motion_search.MOTION_POPSIZE == len(set(first))
    assert first == motion_search.generation(aep, specs, [], "gp")
    assert first != motion_search.generation(replace(aep, motion=6), specs, [], "gp")
    # a score that rises toward one corner of the box: the next generation's mean setting moves toward it
    corner = np.array([s.upper for s in specs])
    spans = np.array([s.upper - s.lower for s in specs])
    tried = [(v, Outcome(True, frozenset(), -float(np.abs((np.array(v) - corner) / spans).sum()), 1.0), False)
             for v in first]
    second = motion_search.generation(aep, specs, tried, "gp")
    assert second == motion_search.generation(aep, specs, list(tried), "gp")
    assert all(s.lower <= v <= s.upper for row in second for s, v in zip(specs, row))
    gap = lambda rows: float(np.abs((np.array(rows) - corner) / spans).sum(1).mean())  # noqa: E731
    assert gap(second) < gap(first)


def test_the_gp_strategy_solves_the_sideways_crate_by_a_motion(tmp_path):
    summary = run(tmp_path, strategy="informed-motion-gp")
    assert summary["solved"] and any(a.startswith("stroke_") for a in summary["success_actions"])
    (end,) = of_type(tmp_path, "search_end")
    assert end["reason"].startswith("a motion met every missing effect")


def test_a_discovery_that_did_not_reproduce_is_rejected_and_the_search_resumes_where_it_was():
    from cpsdsl.cps.incubate import AEP, Outcome

    specs = tuple(load(SCENARIO).action("stroke").controller.params)
    aep = AEP("stroke", ("crate",), tuple(s.name for s in specs), "motion", 0, motion=5, goal=("at(crate, loc_b)",))
    first = motion_search.generation(aep, specs, [], "cma")
    tried = [(v, Outcome(True, frozenset(), -0.05 + 0.001 * i, 1.0), False) for i, v in enumerate(first[:3])]
    tried[2] = (first[2], Outcome(True, frozenset(), 0.0, 1.0), True)
    assert motion_search.generation(aep, specs, tried, "cma") == []  # accepted: the search is over
    seen = Outcome(True, frozenset(), -0.003, 0.0)
    again = motion_search.unreproduced(tried, first[2], seen)
    assert again[:2] == tried[:2] and again[2] == (first[2], seen, False) and again[2][1].score == -0.003
    assert motion_search.unreproduced(tried, first[0], seen) == tried  # only an accepted rollout is rejected
    assert not motion_search.ended(aep, specs, again, "cma")
    assert motion_search.generation(aep, specs, again, "cma") == first[3:]  # the generation's untried rest


FAR_SWITCH_TRIAL_0 = 2160805565  # trial 0's seed of `cpsdsl bench scenarios/far_switch.cps --seed 0`


def test_in_pybullet_a_poke_that_does_not_press_from_the_episodes_start_is_searched_past(tmp_path):
    """far_switch, the seed whose first poke pressed the switch from the failure state and not in the
    next episode (docs/results.md): the search resumes and a later poke solves it."""
    pytest.importorskip("pybullet")
    model = load(ROOT / "scenarios" / "far_switch.cps")
    summary = run_scenario(model, model.default_novelty(), Options(seed=FAR_SWITCH_TRIAL_0, strategy="informed"),
                           tmp_path, backend="pybullet")
    assert summary["solved"], summary["end"]
    learned = [r["action"] for r in records(tmp_path, "learned")]
    (resumed,) = [r for r in records(tmp_path, "search_end") if "did not reproduce" in r["reason"]]
    assert resumed["reason"].startswith(learned[0]) and resumed["episode"] == 2
    assert summary["noe"] == 2 and learned[0] not in summary["success_actions"]
    assert any(a.startswith("poke_") for a in summary["success_actions"])
