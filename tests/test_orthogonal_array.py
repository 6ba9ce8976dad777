"""The `flat` part's pieces (issue 25): the orthogonal array that sets every parameter at once, the
relative test that tells "moved a little, then held" from "moved toward true", the motion
stage that ends after one flat generation; and `informed-ordered`'s order by margin progress."""

import itertools

import pytest

from cpsdsl.cps import incubate, motion_search
from cpsdsl.cps.incubate import FLAT_SHARE, FLAT_TOL, held_margins
from cpsdsl.cps.informed import ARRAY_LEVELS, array_values, orthogonal_array
from cpsdsl.model import ParamSpec

pytestmark = pytest.mark.unit


def outcome(*margins):
    return incubate.Outcome(True, frozenset(), margins=margins)


def test_the_array_has_strength_two_for_every_pair_of_columns():
    rows = orthogonal_array()
    assert len(rows) == ARRAY_LEVELS ** 2 and {len(r) for r in rows} == {ARRAY_LEVELS + 1}
    assert {v for r in rows for v in r} == set(range(ARRAY_LEVELS))
    for i, j in itertools.combinations(range(ARRAY_LEVELS + 1), 2):
        pairs = [(r[i], r[j]) for r in rows]
        assert sorted(pairs) == sorted(itertools.product(range(ARRAY_LEVELS), repeat=2)), (i, j)


def test_the_array_sets_the_grid_levels_and_skips_the_current_setting_and_what_was_tried():
    specs = (ParamSpec("orientation", "continuous", 0.0, 0.0, 180.0), ParamSpec("magnitude", "continuous", 0.01, 0.01, 0.3))
    rows = array_values(specs, (0.0, 0.01), [((60.0, 0.3), outcome(-0.05), False)])
    full = {(o, m) for o in (0.0, 60.0, 120.0, 180.0) for m in (0.01, 0.106667, 0.203333, 0.3)}
    assert set(rows) == full - {(0.0, 0.01), (60.0, 0.3)} and len(rows) == 14
    assert (120.0, 0.203333) in rows  # wedged_cover's window, which no single parameter reaches


def test_a_wiggle_held_and_a_push_toward_true_moved():
    # the chained door: a strong grip wiggles it 0.0145 rad of the 0.30 to open (under FLAT_SHARE)
    door = [outcome(-0.2998)] * 14 + [outcome(-0.2853)]
    assert held_margins(door, 1) == (-0.2998,)
    # the absolute test of the last round called that movement: the relative one must not be a no-op
    assert -0.2853 - -0.2998 > FLAT_TOL and -0.2853 - -0.2998 < FLAT_SHARE * 0.2998
    # a cover pushed 2 cm of the 5 it must go has moved
    assert held_margins([outcome(-0.05)] * 6 + [outcome(-0.03)], 1) is None
    # just over the share moves, just under holds
    assert held_margins([outcome(-0.3)] * 4 + [outcome(-0.3 + 0.031)], 1) is None
    assert held_margins([outcome(-0.3)] * 4 + [outcome(-0.3 + 0.029)], 1) == (-0.3,)
    # near true, FLAT_TOL is the floor
    assert held_margins([outcome(-0.002)] * 3 + [outcome(-0.002 + 0.0009)], 1) == (-0.002,)
    # moving away from true is no progress
    assert held_margins([outcome(-0.05)] * 3 + [outcome(-0.2)], 1) == (-0.05,)


def test_every_effect_of_every_outcome_is_read():
    assert held_margins([], 1) is None  # nothing tried: nothing to say
    two = [outcome(-0.05, None), outcome(-0.05, None)]
    assert held_margins(two, 2) == (-0.05, None)
    assert held_margins(two + [outcome(-0.05, -0.1)], 2) == (-0.05, -0.1)
    assert held_margins(two + [outcome(-0.01, None)], 2) is None
    assert held_margins([outcome(-0.05)], 2) is None  # margins of another failure
    # a controller that failed did not act: no evidence either way (far_switch's press, out of reach)
    unreached = incubate.Outcome(False, frozenset(), margins=(-0.004,))
    assert held_margins([unreached] * 12, 1) is None
    assert held_margins([unreached, incubate.Outcome(False, frozenset(), margins=(0.5,)), outcome(-0.004)], 1) == (-0.004,)
    # a fixed reference (the motion stage's: round 1's margins), not the outcomes' own median
    assert held_margins([outcome(-0.2)] * 8, 1, (-0.3,)) is None
    assert held_margins([outcome(-0.29)] * 8, 1, (-0.3,)) == (-0.3,)


def motion(held=()):
    return incubate.AEP("motion", ("door1",), ("x", "y"), "motion", 0, motion=7, goal=("door_open(door1)",), held=held)


def test_after_flat_margins_the_motion_stage_ends_at_its_first_flat_generation():
    specs = (ParamSpec("x", "continuous", 0.5, 0.0, 1.0), ParamSpec("y", "continuous", 0.5, 0.0, 1.0))
    flat = [((0.5, 0.5), outcome(-0.298), False)] * motion_search.MOTION_POPSIZE
    assert "margins flat" in motion_search.ended(motion((-0.3,)), specs, flat, "cma")
    assert motion_search.ended(motion((-0.3,)), specs, flat[:-1], "cma") == ""  # a generation not yet done
    assert motion_search.ended(motion(), specs, flat, "cma") == ""  # without flat margins: the budgets end it
    moved = flat[:-1] + [((0.5, 0.5), outcome(-0.1), False)]
    assert motion_search.ended(motion((-0.3,)), specs, moved, "cma") == ""
    assert motion_search.generation(motion((-0.3,)), specs, flat, "cma") == []


def test_after_flat_margins_the_first_generation_is_a_uniform_probe_and_cma_starts_at_its_best():
    """No CMA-ES for a probe that usually ends the search (its import alone costs seconds); the
    probe is the random search's first generation, and a moved probe hands CMA-ES its best setting."""
    specs = (ParamSpec("x", "continuous", 0.5, 0.0, 1.0), ParamSpec("y", "continuous", 0.5, 0.0, 1.0))
    probe = motion_search.generation(motion((-0.3,)), specs, [], "cma")
    assert probe == motion_search.generation(motion((-0.3,)), specs, [], "random")
    assert probe != motion_search.generation(motion(), specs, [], "cma")
    scored = lambda m: incubate.Outcome(True, frozenset(), score=m, margins=(m,))  # noqa: E731
    tried = [(v, scored(-0.1 if i == 3 else -0.3), False) for i, v in enumerate(probe)]
    assert motion_search._cma(motion((-0.3,)), specs, tried).x0.tolist() == pytest.approx(list(probe[3]), abs=1e-6)


def test_informed_ordered_takes_the_targets_that_came_closest_first():
    from cpsdsl.cps.informed import InformedStrategy, progress

    failure = incubate.Failure("push", ("cover", "loc_a"), ("not at(cover, loc_a)",))
    inc = incubate.Incubation(1, failure)
    scored = lambda m: (0.5, incubate.Outcome(True, frozenset(), score=m, margins=(m,)), False)  # noqa: E731
    inc.tried[("push", ("cover", "loc_a"), ("rate",))] = [scored(-0.05), scored(-0.05)]
    inc.tried[("push", ("cover", "loc_a"), ("magnitude",))] = [scored(-0.05), scored(-0.01)]
    aeps = [incubate.AEP("push", ("cover", "loc_a"), (p,), "focused", 0, sweep=1) for p in ("rate", "orientation", "magnitude")]
    assert [progress(a, inc) for a in aeps] == [-0.05, float("-inf"), -0.01]
    ordered = InformedStrategy(parts=frozenset({"order"}))._ordered(aeps, inc)
    assert [a.params for a in ordered] == [("magnitude",), ("rate",), ("orientation",)]
    assert InformedStrategy()._ordered(aeps, inc) == aeps  # informed keeps the list's order
    pair = incubate.AEP("push", ("cover", "loc_a"), ("rate", "magnitude"), "focused", 0, joint=True)
    assert progress(pair, inc) == -0.01
