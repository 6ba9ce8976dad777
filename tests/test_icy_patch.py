"""A patch of the table with its own friction (issue 27, an authoring gap): `region R = (x0, y0) ..
(x1, y1) friction mu`.  The language reads it into `Region.friction`; PyBullet lays a fixed slab
of that friction into the table top, and contact physics decides the slide; the symbolic
backend lets a pushed body coast v^2 / (2 mu g) on it.  scenarios/icy_patch.cps: the default
push slides the crate past its mark on the ice, and a slower one stops on it."""

from __future__ import annotations

import math

import pytest

import cpsdsl
from conftest import ROOT

pytestmark = pytest.mark.physics

ICY = ROOT / "scenarios" / "icy_patch.cps"
RULES = ROOT / "scenarios" / "crates.rules.yaml"
AT_B = ("at", "crate", "loc_b")


def text(region: str) -> str:
    return ICY.read_text().replace("region ice = (0.52, -0.10) .. (0.64, 0.10) friction 0.005", region)


def test_a_region_with_friction_is_a_surface_and_one_without_is_not():
    model = cpsdsl.load(ICY)
    assert model.regions == () and model.world(None).regions == ()
    (ice,) = model.world("icy").regions
    assert (ice.name, ice.x0, ice.y1, ice.friction) == ("ice", 0.52, 0.10, 0.005)
    plain = cpsdsl.loads(text("region ice = (0.52, -0.10) .. (0.64, 0.10)"), name=str(ICY))
    assert plain.world("icy").regions[0].friction is None


def test_a_friction_beyond_physics_is_a_located_error():
    with pytest.raises(cpsdsl.LangError) as e:
        cpsdsl.loads(text("region ice = (0.52, -0.10) .. (0.64, 0.10) friction 500"), name=str(ICY))
    (d,) = e.value.diagnostics
    assert (d.line, d.message, d.expected) == (21, "friction of 500 of region `ice` is not physical", "a value in [0, 100]")
    assert d.col == text("region ice = (0.52, -0.10) .. (0.64, 0.10) friction 500").splitlines()[20].index("500") + 1


def slide(backend: str, novelty: str | None, rate_cm_s: float = 5.0) -> tuple[float, frozenset]:
    """Push the crate toward loc_b once; the crate's x afterwards, and what holds."""
    model = cpsdsl.load(ICY)
    world = cpsdsl.open_world(model, novelty, backend, **({"rules": RULES} if backend == "symbolic" else {}))
    try:
        result = world.execute(model.action("slide"), ("crate", "loc_a", "loc_b"), {"rate": rate_cm_s})
        assert result.ok, result.message
        return world.snapshot().bodies["crate"].pos[0], frozenset((f.predicate, *f.args) for f in world.observe())
    finally:
        world.close()


def test_symbolic_the_crate_coasts_on_the_ice_by_v_squared_over_two_mu_g():
    x0, atoms = slide("symbolic", None)
    assert x0 == pytest.approx(0.55) and AT_B in atoms  # the table: no coast
    x, atoms = slide("symbolic", "icy")
    assert x - x0 == pytest.approx(0.05 ** 2 / (2 * 0.005 * 0.3 * 9.81)) and AT_B not in atoms
    slow, atoms = slide("symbolic", "icy", rate_cm_s=1.0)
    assert slow - x0 == pytest.approx(0.01 ** 2 / (2 * 0.005 * 0.3 * 9.81)) and AT_B in atoms


def test_symbolic_a_coast_ends_where_the_patch_does_or_off_the_table():
    model = cpsdsl.loads(text("region ice = (0.52, -0.10) .. (0.58, 0.10) friction 0.005"), name=str(ICY))
    world = cpsdsl.open_world(model, "icy", "symbolic", rules=RULES)
    world.execute(model.action("slide"), ("crate", "loc_a", "loc_b"), {})
    assert world.snapshot().bodies["crate"].pos[0] == pytest.approx(0.58)  # the table's friction stops it there
    world.close()
    model = cpsdsl.loads(text("region ice = (0.52, -0.10) .. (0.70, 0.10) friction 0"), name=str(ICY))
    world = cpsdsl.open_world(model, "icy", "symbolic", rules=RULES)
    world.execute(model.action("slide"), ("crate", "loc_a", "loc_b"), {})
    assert not any(f.predicate == "at" for f in world.observe())  # at no location
    assert world.snapshot().bodies["crate"].pos[2] < model.table.height  # frictionless: off the far edge
    world.close()


def test_symbolic_the_agent_learns_a_slower_push(tmp_path):
    summary = cpsdsl.run(cpsdsl.load(ICY), "icy", options=cpsdsl.Options(seed=0), out=tmp_path / "icy",
                         backend="symbolic", rules=RULES)
    assert summary["solved"] and summary["noe"] >= 1
    (learned,) = summary["success_actions"]
    run = cpsdsl.read_run(tmp_path / "icy")
    assert run.controllers[learned]["provenance"]["param"] == "rate"
    assert run.controllers[learned]["settings"]["rate"] < 5.0


def test_pybullet_a_body_on_the_ice_meets_the_table_with_the_ice_s_friction():
    """Bullet multiplies the frictions of a contact's two bodies: on the patch, the crate's own is
    scaled by patch / table, off it its own; the slab that shows the
    ice collides with nothing."""
    pybullet = pytest.importorskip("pybullet")
    model = cpsdsl.load(ICY)
    world = cpsdsl.open_world(model, "icy")
    try:
        client, crate = world.scene.client, world.scene.bodies["crate"]
        friction = lambda: pybullet.getDynamicsInfo(crate, -1, physicsClientId=client)[1]
        assert friction() == pytest.approx(0.3)
        (slab,) = [b for b in range(pybullet.getNumBodies(physicsClientId=client))
                   if pybullet.getBodyInfo(b, physicsClientId=client)[1] == b"patch_ice"]
        assert not pybullet.getContactPoints(bodyA=slab, physicsClientId=client)
        world.execute(model.action("slide"), ("crate", "loc_a", "loc_b"), {})
        assert world.snapshot().bodies["crate"].pos[0] > 0.52 and friction() == pytest.approx(0.3 * 0.005 / 0.5)
    finally:
        world.close()


def test_pybullet_the_same_push_slides_the_crate_farther_on_the_ice():
    x0, atoms = slide("pybullet", None)
    assert AT_B in atoms
    x, atoms = slide("pybullet", "icy")
    assert x - x0 > 0.04 and AT_B not in atoms
    assert math.isfinite(x)
