"""The World's interface: observation, skills, units, controller changes, save/restore, clock."""

from __future__ import annotations

from dataclasses import replace

import pytest

from cpsdsl.lang import load
from cpsdsl.model import ControllerChange, Fact
from cpsdsl.sim.render import render
from cpsdsl.sim.world import PyBulletWorld as World
from conftest import ROOT

pytestmark = pytest.mark.physics


def scenario(name: str):
    return load(str(ROOT / "scenarios" / f"{name}.cps"))


@pytest.fixture(scope="module")
def burner():
    model = scenario("burner")
    world = World(model.world("needs_button"))
    yield model, world
    world.close()


def test_time_zero_observation(burner):
    model, world = burner
    world.reset()
    facts = world.observe()
    for f in [
        Fact("at", ("cup", "loc_a")),
        Fact("at", ("cover", "loc_a")),
        Fact("covered", ("cup",)),
        Fact("reachable", ("cover",)),
        Fact("is_visible", ("r_btn",)),
    ]:
        assert f in facts
    assert not any(f.predicate in ("pressed", "shaken", "powered", "cooking") for f in facts)


def test_snapshot_reports_supports_contacts_and_joints(burner):
    _, world = burner
    world.reset()
    snap = world.snapshot()
    assert ("cover", "cup") in snap.supports
    assert ("cup", "table") in snap.supports
    assert ("burner", "table") in snap.supports  # two static bodies: nominal support
    assert frozenset(("cover", "cup")) in snap.contacts
    assert snap.joints[("r_btn", "plunger")] == pytest.approx(0.0, abs=5e-4)
    assert snap.visible == frozenset(snap.bodies)


def test_latched_press_survives_the_plunger_springing_back(burner):
    model, world = burner
    world.reset()
    t0 = world.sim_time
    result = world.execute(model.action("push"), ("r_btn", "loc_a"), {"orientation": 90.0})
    assert result.ok and result.sim_s > 0
    assert world.sim_time == pytest.approx(t0 + result.sim_s)
    snap = world.snapshot()
    assert snap.joints[("r_btn", "plunger")] < 0.002  # released
    assert Fact("pressed", ("r_btn",)) in world.observe()
    assert Fact("powered", ("burner",)) in world.observe()


def test_restore_is_exact_and_carries_latch_memory(burner):
    model, world = burner
    world.reset()
    for action, args in [("push", ("cover", "loc_a")), ("uncover_obj", ("cup", "cover", "loc_a"))]:
        world.execute(model.action(action), args, {})
    before_shake = world.save()
    world.execute(model.action("shake"), ("cup",), {})
    after_shake = world.save()
    shaken = world.observe()
    assert Fact("shaken", ("cup",)) in shaken and Fact("prepped", ("cup",)) in shaken

    world.restore(before_shake)
    assert Fact("shaken", ("cup",)) not in world.observe()
    clock = world.sim_time
    world.execute(model.action("shake"), ("cup",), {})
    assert world.sim_time > clock  # restoring never rewinds the clock
    assert world.observe() == shaken
    replay = world.perception.bodies()

    world.restore(after_shake)
    assert world.perception.bodies() == replay
    assert Fact("shaken", ("cup",)) in world.observe()  # the cup is down again, the latch remembers


def test_reset_starts_a_new_episode(burner):
    model, world = burner
    world.reset()
    initial = world.observe()
    world.execute(model.action("push"), ("r_btn", "loc_a"), {"orientation": 90.0})
    assert Fact("pressed", ("r_btn",)) in world.observe()
    clock = world.sim_time
    world.reset()
    assert world.observe() == initial
    assert world.sim_time == clock


def test_unreachable_target_is_a_controller_failure():
    model = scenario("light_cover")
    world = World(model.world("lighter"))
    try:
        world.execute(model.action("push"), ("cover", "loc_a"), {})
        result = world.execute(model.action("cover_obj"), ("cup", "cover", "burner"), {})
    finally:
        world.close()
    assert not result.ok
    assert "unreachable" in result.message


def test_world_side_controller_change_pins_a_parameter():
    """A pinned orientation of 180 deg makes the commanded default push succeed on the heavy cover."""
    model = scenario("heavy_cover")
    pinned = replace(model.world("heavier"), controller_changes=(ControllerChange("push", "orientation", 180.0),))
    world = World(pinned)
    try:
        world.execute(model.action("push"), ("cover", "loc_a"), {"orientation": 0.0})
        facts = world.observe()
    finally:
        world.close()
    assert Fact("at", ("cover", "loc_a")) not in facts


def test_render_writes_a_png(tmp_path):
    path = render(scenario("heavy_cover"), tmp_path / "scene.png", 64, 48)
    data = path.read_bytes()
    assert data.startswith(b"\x89PNG\r\n\x1a\n") and len(data) > 100
    from PIL import Image

    with Image.open(path) as im:  # Pillow's encoder: a real PNG of the asked size, and the same bytes again
        assert im.size == (64, 48) and im.mode == "RGB"
    assert render(scenario("heavy_cover"), tmp_path / "again.png", 64, 48).read_bytes() == data
    webp = render(scenario("heavy_cover"), tmp_path / "scene.webp", 64, 48).read_bytes()
    assert webp[:4] == b"RIFF" and webp[8:12] == b"WEBP"


def test_uncover_sets_the_lid_down_beside_the_container(burner):
    model, world = burner
    world.reset()
    result = world.execute(model.action("uncover_obj"), ("cup", "cover", "loc_a"), {})
    facts = world.observe()
    assert result.ok
    assert Fact("covered", ("cup",)) not in facts and Fact("at", ("cup", "loc_a")) in facts
    assert Fact("reachable", ("cover",)) in facts and Fact("at", ("cover", "loc_a")) not in facts
    again = world.execute(model.action("uncover_obj"), ("cup", "cover", "loc_a"), {})
    assert again.ok and world.observe() == facts  # nothing rests on the cup: nothing to do


def test_novelties_add_and_remove_bodies_and_scale_properties(tmp_path):
    """Entities a novelty adds or removes exist, or not, in the world; the agent's model keeps the original."""
    text = (ROOT / "scenarios" / "burner.cps").read_text().replace(
        "novelty needs_button", """novelty rearranged "a third button appears, the left one is gone, the cover is heavier" {
  add entity m_btn : button button(0.06) static at (0.32, 0.12) color yellow
  remove l_btn
  cover.mass *= 3
}

novelty needs_button""")
    path = tmp_path / "rearranged.cps"
    path.write_text(text)
    model = load(str(path), (str(ROOT / "domains"),))
    world_model = model.world("rearranged")
    assert world_model.entity("cover").mass == pytest.approx(3 * model.entity("cover").mass)
    world = World(world_model)
    try:
        atoms = world.observe()
        names = {a for f in atoms for a in f.args}
        assert "m_btn" in names and "l_btn" not in names
        assert Fact("is_visible", ("m_btn",)) in atoms and Fact("reachable", ("m_btn",)) in atoms
        assert p_mass(world, "cover") == pytest.approx(world_model.entity("cover").mass)
    finally:
        world.close()
    assert {e.name for e in model.entities} >= {"l_btn"} and "m_btn" not in {e.name for e in model.entities}


def p_mass(world, name):
    import pybullet as p

    return p.getDynamicsInfo(world.scene.bodies[name], -1, physicsClientId=world.client)[0]
