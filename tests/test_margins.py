"""Margins: how far a relation, a grounding, a missing effect is from true (issue 23).

The one promise: a margin is >= 0 exactly when the boolean holds.  It is held
here for every relation on drawn snapshots, for every predicate of every shipped
scenario on perturbed worlds (quantifiers, negation, latched memory and
comparisons included), and end to end: a failed step's trace record, a
variant's record and `cpsdsl sweep` report each missing effect's margin."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cpsdsl import catalog, load
from cpsdsl.cps.executor import margin_text
from cpsdsl.ground import Body, Look, Observer, Snapshot, nominal_snapshot
from cpsdsl.model import Fact
from cpsdsl.relations import RELATIONS

from conftest import ROOT, records

pytestmark = pytest.mark.unit

NAMES = ("a", "b", "c")
def grid_or_float(lo: float, hi: float):
    """Numbers on a 1/64 grid (exact in binary: ties, where a boolean and its margin part ways
    if anywhere) or anywhere in [lo, hi]."""
    return st.one_of(st.integers(int(lo * 64), int(hi * 64)).map(lambda i: i / 64), st.floats(lo, hi))


coord = grid_or_float(-1.0, 1.0)
size = grid_or_float(1 / 64, 0.3)
height = grid_or_float(0.0, 1.5)


@st.composite
def bodies(draw):
    x, y, z = draw(coord), draw(coord), draw(height)
    sx, sy, sz = draw(size), draw(size), draw(size)
    return Body((x, y, z), (x - sx / 2, y - sy / 2, z - sz / 2), (x + sx / 2, y + sy / 2, z + sz / 2))


# The strategies a snapshot draws from, built once (one built anew at every draw was most of the
# property's time: hypothesis validates each new strategy).
_BODY = bodies()
_NAME = st.sampled_from(NAMES)
_OTHERS = list(NAMES) + ["table", "floor", "robot"]
_PAIR = st.tuples(_NAME, st.sampled_from(_OTHERS))
_PRESENT, _VISIBLE = st.lists(_NAME, min_size=1, unique=True), st.lists(_NAME, unique=True)
_GAP = st.sampled_from((-0.006, -0.005, -0.004, 0.0, 0.004))
_CONTACTS, _SUPPORTS = st.lists(_PAIR, max_size=6), st.lists(_PAIR, max_size=4)
_START = st.tuples(coord, coord, height)
_TABLE_TOP = grid_or_float(0.0, 1.0)
_SHAPE, _COLOR = st.sampled_from(sorted(catalog.SHAPES)), st.sampled_from(sorted(catalog.COLORS))
_TYPE = st.sampled_from(("item", "lid"))
_FLIP = st.booleans()


@st.composite
def snapshots(draw):
    present = draw(_PRESENT)
    bs = {n: draw(_BODY) for n in present}
    if len(present) > 1 and draw(_FLIP):  # a stack: one body's bottom at the other's top, give or take
        a, b = present[:2]
        d = (bs[b].pos[0] - bs[a].pos[0], bs[b].pos[1] - bs[a].pos[1],
             bs[b].hi[2] - bs[a].lo[2] + draw(_GAP))
        bs[a] = Body(*(tuple(v + dv for v, dv in zip(p, d)) for p in (bs[a].pos, bs[a].lo, bs[a].hi)))
    pairs = draw(_CONTACTS)
    return Snapshot(
        bodies=bs,
        contacts=frozenset(frozenset(p) for p in pairs),
        supports=frozenset(draw(_SUPPORTS)),
        joints={},
        visible=frozenset(draw(_VISIBLE)),
        start={n: draw(_START) for n in present if draw(_FLIP)},
        robot_base=(draw(coord), draw(coord)),
        table_top=draw(_TABLE_TOP),
        locations={"l1": (draw(coord), draw(coord))},
        regions={"r1": tuple(sorted((draw(coord), draw(coord)))) + tuple(sorted((draw(coord), draw(coord))))},
        looks={n: Look(draw(_SHAPE), draw(_COLOR), draw(_TYPE)) for n in present if draw(_FLIP)},
    )


KIND_VALUES = {
    "entity": st.sampled_from(NAMES),
    "place": st.sampled_from(NAMES + ("l1", "nowhere")),
    "region": st.sampled_from(NAMES + ("r1",)),
    "support": st.sampled_from(NAMES + ("table", "floor")),
    "other": st.sampled_from(NAMES + ("robot",)),
    "number": grid_or_float(0.0, 0.5),
    "color": st.sampled_from(sorted(catalog.COLORS)),
    "shape": st.sampled_from(sorted(catalog.SHAPES)),
    "type": st.sampled_from(("item", "lid")),
}


_SNAPSHOT = snapshots()


@settings(max_examples=400, deadline=None)
@given(data=st.data())
def test_every_relation_margin_is_non_negative_exactly_when_it_holds(data):
    snap = data.draw(_SNAPSHOT)
    for name, r in sorted(RELATIONS.items()):
        args = [data.draw(KIND_VALUES[k]) for k in r.args]
        if len(snap.bodies) > 1 and r.args[:2] == ("entity", "entity") and data.draw(_FLIP):
            args[:2] = sorted(snap.bodies)[:2]  # the stacked pair, in its order
        body = snap.bodies.get(args[0])
        if body is None:
            continue  # the evaluator answers for a gone entity before any relation is asked
        holds, margin = r.holds(body, args, snap), r.margin(body, args, snap)
        assert not math.isnan(margin)
        assert (margin >= 0) == holds, (name, args, margin)


def test_a_margin_is_a_distance_where_there_is_one():
    """Not just a sign: near's margin is the shortfall in metres."""
    b = Body((0.5, 0.0, 0.7), (0.45, -0.05, 0.69), (0.55, 0.05, 0.71))
    snap = Snapshot({"a": b}, frozenset(), frozenset(), {}, frozenset(), {"a": (0.5, 0.0, 0.7)}, (0.0, 0.0), 0.6,
                    {"l1": (0.5, 0.2)}, {})
    assert RELATIONS["near"].margin(b, ["a", "l1", 0.05], snap) == pytest.approx(-0.15)
    assert RELATIONS["moved"].margin(b, ["a", 0.02], snap) == pytest.approx(-0.02)


SCENARIOS = sorted(p for p in (ROOT / "scenarios").glob("*.cps"))


def _perturbed(snap: Snapshot, rng) -> Snapshot:
    """The snapshot with every body moved a few centimetres (some far) and every joint set anywhere in its range."""
    bodies = {}
    for n, b in snap.bodies.items():
        d = rng.normal(0.0, 0.05 if rng.random() < 0.8 else 0.3, 3)
        bodies[n] = Body(tuple(p + x for p, x in zip(b.pos, d)), tuple(p + x for p, x in zip(b.lo, d)),
                         tuple(p + x for p, x in zip(b.hi, d)))
    joints = {k: float(rng.uniform(lo - 0.01, hi + 0.01)) for k, (lo, hi) in snap.joint_ranges.items()}
    names = sorted(bodies)
    drop = {names[i] for i in rng.choice(len(names), size=min(1, len(names)), replace=False)} if rng.random() < 0.2 else set()
    return replace(snap, bodies={n: b for n, b in bodies.items() if n not in drop}, joints=joints,
                   visible=frozenset(n for n in snap.visible if rng.random() < 0.7 and n not in drop))


@pytest.mark.integration
@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_every_predicate_margin_agrees_with_its_atoms_in_every_shipped_world(path):
    import numpy as np

    model = load(path)
    rng = np.random.default_rng(0)
    for novelty in (None, *(n.name for n in model.novelties)):
        world = model.world(novelty)
        observer = Observer(world)
        snap = nominal_snapshot(world)
        for i in range(12):
            s = snap if i == 0 else _perturbed(snap, rng)
            atoms = observer.observe(s)  # feeds the latch memory, which score reads
            names = {n: t for n, t in world.objects().items() if n in s.bodies or n in s.locations}
            for p in world.predicates:
                for args in _bindings(world, p, names):
                    fact = Fact(p.name, args)
                    score = observer.score(s, fact)
                    assert (score.margin >= 0) == (fact in atoms), (path.stem, novelty, fact, score)


def _bindings(model, p, names):
    import itertools

    domains = [[n for n, t in names.items() if model.is_subtype(t, par.type)] for par in p.params]
    return list(itertools.product(*domains))


@pytest.mark.parametrize("op, value, holds", [(">", 0.25, False), (">=", 0.25, True), ("<", 0.25, False),
                                                ("<=", 0.25, True), (">", 0.125, True), ("<", 0.125, False)])
def test_a_comparison_met_exactly_scores_by_its_strictness(op, value, holds):
    from cpsdsl.ground import _score
    from cpsdsl.model import GCompare, GNot, Var

    b = Body((0.5, 0.0, 0.75), (0.45, -0.05, 0.7), (0.55, 0.05, 0.8))
    snap = Snapshot({"a": b}, frozenset(), frozenset(), {}, frozenset(), {}, (0.0, 0.0), 0.5, {}, {})
    g = GCompare("height", (Var("o"),), op, value)  # height(a) is exactly 0.25
    score = _score(g, {"o": "a"}, snap, {}, {}, set())
    assert (score.margin >= 0) == holds and score.value == 0.25
    assert (_score(GNot(g), {"o": "a"}, snap, {}, {}, set()).margin >= 0) == (not holds)


def test_scores_are_negated_for_a_negative_effect_and_read_as_text():
    m = {"effect": "open(d)", "margin": -0.02, "at": "joint(d, slide) >= 0.15", "value": 0.13}
    assert margin_text(m) == "open(d) (joint(d, slide) >= 0.15 at 0.13, margin -0.02)"
    assert "nothing to measure" in margin_text({**m, "margin": None})


RULES = ROOT / "scenarios" / "kitchen.rules.yaml"


def _run(tmp_path: Path, scenario: str, *extra: str) -> Path:
    from cpsdsl.cli import main

    out = tmp_path / "run"
    code = main(["run", str(ROOT / "scenarios" / scenario), "--backend", "symbolic", "--rules", str(RULES),
                 "--out", str(out), "--seed", "0", *extra])
    assert code in (0, 1)
    return out


@pytest.mark.integration
def test_a_failed_step_and_every_variant_carry_the_missing_effects_margins(tmp_path):
    out = _run(tmp_path, "burner.cps", "--strategy", "informed")
    failed = [r for r in records(out, "action") if r["verdict"] == "fail"]
    assert failed
    for r in failed:
        assert [m["effect"] for m in r["margins"]] == r["missing"]
        assert all(m["margin"] is None or m["margin"] < 0 for m in r["margins"])
    cook = next(r for r in failed if r["name"] == "cook")
    (m,) = cook["margins"]
    assert m["at"] == "joint(r_btn, plunger) >= 0.004" and m["value"] == 0.0 and m["margin"] == -0.004
    variants = records(out, "variant")
    assert variants and all("margins" in v for v in variants)
    assert all(m["effect"] == "cooking(cup)" for v in variants for m in v["margins"])


@pytest.mark.integration
def test_sweep_reports_each_missing_effects_margin(tmp_path):
    from cpsdsl.cps.sweep import sweep
    from cpsdsl.symbolic.rules import load_rules
    from cpsdsl.world import open_world

    model = load(ROOT / "scenarios" / "heavy_cover.cps")
    world = open_world("symbolic", model.world("heavier"), rules=load_rules(RULES))
    try:
        result = sweep(model, "heavier", "push", "orientation", 5, world)
    finally:
        world.close()
    assert any(r.effects_met for r in result.rows) and any(not r.effects_met for r in result.rows)
    for r in result.rows:
        assert bool(r.margins) != r.effects_met
        for m in r.margins:
            assert m["effect"] == "not at(cover, loc_a)" and m["at"].startswith("not near(cover, loc_a")
            assert m["margin"] < 0


@pytest.mark.integration
def test_the_trace_stays_json_without_infinities(tmp_path):
    out = _run(tmp_path, "heavy_cover.cps")
    for line in (out / "trace.jsonl").read_text().splitlines():
        json.loads(line, parse_constant=lambda c: pytest.fail(f"non-finite number {c} in the trace"))
