"""The skills' latch feed (`Observer.feed`, issue 25): the latch memory it leaves is the memory
a full observation leaves, snapshot after snapshot, in every world of every shipped scenario,
while it evaluates only the predicates that can feed a latch."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from cpsdsl import load
from cpsdsl.ground import Body, Observer, nominal_snapshot

from conftest import ROOT

pytestmark = pytest.mark.unit

SCENARIOS = sorted((ROOT / "scenarios").glob("*.cps"))


def _moved(snap, rng):
    """`snap` with every body lifted or lowered a few centimetres and shifted sideways, and
    every joint anywhere in its range: enough for `lifted`, `pressed`, `door_open` to come and go."""
    bodies = {}
    for name, b in snap.bodies.items():
        d = (rng.normal(0, 0.03), rng.normal(0, 0.03), abs(rng.normal(0, 0.03)) * rng.choice((-0.2, 1.0)))
        bodies[name] = Body(*(tuple(v + dv for v, dv in zip(vec, d)) for vec in (b.pos, b.lo, b.hi)))
    joints = {k: float(rng.uniform(*snap.joint_ranges.get(k, (0.0, 0.01)))) for k in snap.joints}
    return replace(snap, bodies=bodies, joints=joints)


@pytest.mark.integration  # a scenario with a mesh starts a process to load it
@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_the_feed_leaves_the_latch_memory_a_full_observation_leaves(path):
    model = load(path)
    rng = np.random.default_rng(0)
    for novelty in (None, *(n.name for n in model.novelties)):
        world = model.world(novelty)
        observed, fed = Observer(world), Observer(world)
        snap = nominal_snapshot(world)
        for i in range(16):
            s = snap if i == 0 else _moved(snap, rng)
            observed.observe(s)
            fed.feed(s)
            assert fed.latched == observed.latched, (path.stem, novelty, i)


def test_the_feed_skips_what_remembers_nothing():
    """The burner's world: `covered` is used by `prepped` (a latch) but holds no latch and reaches
    none, so the feed leaves it to be evaluated where `prepped` uses it; `cooking` reaches the
    latched `powered` but no latched predicate uses it, so no latch needs it either."""
    model = load(ROOT / "scenarios" / "burner.cps")
    world = model.world("needs_button")
    names = [p.name for p in Observer(world).feeding]
    assert names == ["shaken", "prepped", "pressed", "powered", "lid_of"]
    assert "covered" in {p.name for p in world.predicates} and "cooking" in {p.name for p in world.predicates}
