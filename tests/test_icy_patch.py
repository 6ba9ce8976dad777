"""A patch of the table with its own friction (issue 27, an authoring gap): `region R = (x0, y0) ..
(x1, y1) friction mu`.  The language reads it into `Region.friction`; PyBullet lays a fixed slab
of that friction into the table top, and contact physics decides the slide; MuJoCo tiles the
table top along the region's edges, the ice's tile with its friction; the symbolic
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


def slide(backend: str, novelty: str | None, rate_cm_s: float = 5.0, region: str | None = None) -> tuple[float, frozenset]:
    """Push the crate toward loc_b once (on the scenario's ice, or on `region` in its place); the
    crate's x afterwards, and what holds."""
    model = cpsdsl.loads(text(region), name=str(ICY)) if region else cpsdsl.load(ICY)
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


UNDER = "region ice = (0.47, -0.10) .. (0.65, 0.10) friction 0.01"  # under the whole crate where the push ends
ASIDE = "region ice = (0.47, 0.20) .. (0.65, 0.40) friction 0.01"  # the same patch off the crate's path


def test_mujoco_the_table_top_is_tiled_and_the_ice_tile_has_bullets_friction_product():
    """MuJoCo's table top is cut along the region's edges into flush tiles, the ice's own
    friction on its tile; a pair's friction is the product of its two geoms' (`mujoco.scene`)."""
    pytest.importorskip("mujoco")
    import mujoco

    model = cpsdsl.load(ICY)
    world = cpsdsl.open_world(model, "icy", "mujoco")
    try:
        m, owner = world.scene.model, world.scene.owner
        name = lambda g: mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g)
        on_crate = {name(m.pair_geom1[i]) if owner[m.pair_geom2[i]] == "crate" else name(m.pair_geom2[i]):
                    float(m.pair_friction[i][0]) for i in range(m.npair)
                    if {owner[m.pair_geom1[i]], owner[m.pair_geom2[i]]} == {"crate", "table"}}
        tiles = {n: f for n, f in on_crate.items() if n.startswith("table_top")}
        assert len(tiles) == 9 and tiles.pop("table_top4_ice") == pytest.approx(0.3 * 0.005)
        assert all(f == pytest.approx(0.3 * 0.5) for f in tiles.values())
        z = lambda g, side: round(float(world.data.geom_xpos[g][2] + side * m.geom_size[g][2]), 9)
        table = [g for g in range(m.ngeom) if m.geom_bodyid[g] == m.body("table").id]
        tile = [g for g in table if name(g).startswith("table_top")]
        (base,) = set(table) - set(tile)
        assert {z(g, 1) for g in tile} == {model.table.height}  # flush with each other, at the table's height
        assert {z(g, -1) for g in tile} == {z(base, 1)}  # on the table's box, lowered by their thickness
        plain = cpsdsl.open_world(model, None, "mujoco")
        assert plain.scene.model.ngeom == m.ngeom - 9  # no region: the table one box, as before
        plain.close()
    finally:
        world.close()


def test_mujoco_a_body_wholly_on_the_ice_coasts_v_squared_over_two_mu_g():
    """The tile's friction is Coulomb's, exactly: the crate set sliding at 5 cm/s on a patch under
    all of it stops v^2 / (2 mu g) on, mu the patch's times the crate's."""
    pytest.importorskip("mujoco")
    import mujoco

    for mu in (0.05, 0.005):
        model = cpsdsl.loads(text(f"region ice = (0.30, -0.10) .. (0.64, 0.10) friction {mu}"), name=str(ICY))
        world = cpsdsl.open_world(model, "icy", "mujoco")
        try:
            m, d, body = world.scene.model, world.data, world.scene.bodies["crate"]
            x0 = float(d.xpos[body][0])
            d.qvel[m.jnt_dofadr[m.body_jntadr[body]]] = 0.05
            for _ in range(round(10 / m.opt.timestep)):
                mujoco.mj_step(m, d)
            assert float(d.xpos[body][0]) - x0 == pytest.approx(0.05 ** 2 / (2 * mu * 0.3 * 9.81), rel=0.02)
        finally:
            world.close()


def test_both_engines_the_ice_under_the_crate_slides_it_past_the_mark_and_aside_it_does_not():
    """A patch under the whole crate where the push ends: the default push slides it past loc_b
    in MuJoCo as in PyBullet, to within 5 mm, and a slower one stops on the mark; the same patch
    beside the crate's path (the control) changes nothing."""
    pytest.importorskip("mujoco")
    table = {b: slide(b, None)[0] for b in ("mujoco", "pybullet")}
    on = {b: slide(b, "icy", region=UNDER) for b in ("mujoco", "pybullet")}
    for b, (x, atoms) in on.items():
        assert x - table[b] > 0.03 and AT_B not in atoms, b
        assert AT_B in slide(b, "icy", rate_cm_s=1.0, region=UNDER)[1], b
        aside, atoms = slide(b, "icy", region=ASIDE)
        assert aside == pytest.approx(table[b], abs=0.001) and AT_B in atoms, b
    assert on["mujoco"][0] == pytest.approx(on["pybullet"][0], abs=0.005)


def test_mujoco_a_crate_that_straddles_the_patch_s_edge_rests_on_the_table_too():
    """icy_patch's own ice begins 3 cm short of the crate's rear edge at loc_b.  PyBullet gives the
    whole crate the ice's friction once its centre is over it (`sim.scene.Scene.apply_surfaces`);
    MuJoCo's contacts are where the crate touches, and those on the table stop it on the mark."""
    pytest.importorskip("mujoco")
    x0, _ = slide("mujoco", None)
    x, atoms = slide("mujoco", "icy")
    assert x == pytest.approx(x0, abs=0.002) and AT_B in atoms
