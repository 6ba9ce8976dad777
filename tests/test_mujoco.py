"""The MuJoCo backend (`cpsdsl.mujoco`) beyond the world contract (tests/test_world_contract.py runs
that on it too): its scene, exact save/restore, the physical-sanity invariant, a mechanism's
joint as the model declares it, a whole run, and a clear error where mujoco is not installed.
Skipped where `mujoco`, an extra (pip install '.[mujoco]'), is missing."""

import math
import subprocess
import sys

import numpy as np
import pytest

pytestmark = pytest.mark.physics

pytest.importorskip("mujoco", reason="the mujoco backend is an extra: pip install '.[mujoco]'")

import mujoco  # noqa: E402

import cpsdsl  # noqa: E402
from cpsdsl.ground import WorldDiverged  # noqa: E402
from cpsdsl.lang import load  # noqa: E402
from cpsdsl.model import Fact  # noqa: E402
from cpsdsl.world import open_world  # noqa: E402
from conftest import ROOT  # noqa: E402

LIGHT = load(ROOT / "scenarios/light_cover.cps")


@pytest.fixture(scope="module")
def light():
    w = open_world("mujoco", LIGHT.world("lighter"))
    yield w
    w.close()


def _pair_friction(world, a: str, b: str) -> set[float]:
    m, owner = world.scene.model, world.scene.owner
    return {round(float(m.pair_friction[i][0]), 9) for i in range(m.npair)
            if {owner[m.pair_geom1[i]], owner[m.pair_geom2[i]]} == {a, b}}


def test_the_scene_is_the_models_with_bullets_friction_product(light):
    m = light.scene.model
    assert m.njnt == 9 + 2 + 0  # the Panda's 9, a free joint for the cup and for the cover
    assert _pair_friction(light, "cover", "cup") == {0.05}  # 0.05 x 1.0; MuJoCo's own rule would give 1.0
    assert _pair_friction(light, "cover", "table") == {0.025}
    assert not _pair_friction(light, "burner", "table")  # two static bodies never touch (as in Bullet)
    snap = light.snapshot()
    assert ("cover", "cup") in snap.supports and ("cup", "table") in snap.supports
    assert snap.bodies["cover"].hi[2] == pytest.approx(0.625 + 0.08 + 0.02, abs=0.002)


def test_save_and_restore_are_exact(light):
    light.reset()
    push = LIGHT.action("push")
    token = light.save()
    light.execute(push, ("cover", "loc_a"), {})
    first = light.snapshot()
    light.restore(token)
    light.execute(push, ("cover", "loc_a"), {})
    again = light.snapshot()
    assert again.bodies == first.bodies and again.contacts == first.contacts  # bit for bit
    light.reset()
    assert Fact("covered", ("cup",)) in light.observe()


def test_the_light_cover_falls_where_pybullet_says_it_does(light):
    """The paper's second fact decided by MuJoCo's contacts: the default push sends the
    light, slippery cover off the cup and the table."""
    light.reset()
    light.execute(LIGHT.action("push"), ("cover", "loc_a"), {})
    facts = light.observe()
    assert Fact("covered", ("cup",)) not in facts
    assert light.snapshot().bodies["cover"].pos[2] < LIGHT.table.height  # on the floor


def test_a_diverged_world_is_an_error_never_an_observation(light, tmp_path, monkeypatch):
    """A NaN speed stepped: MuJoCo would reset the whole world to its model's pose and carry on
    (its automatic reset, turned off here), the world would then look physical and wrong; nor
    does its warning leave a MUJOCO_LOG.TXT in the current folder."""
    monkeypatch.chdir(tmp_path)
    light.reset()
    m = light.scene.model
    light.data.qvel[m.jnt_dofadr[m.body_jntadr[light.scene.bodies["cover"]]]] = np.nan
    light._step()
    with pytest.raises(WorldDiverged, match="diverged"):
        light.observe()
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
    light.reset()  # the saved time-zero state is whole again
    assert Fact("covered", ("cup",)) in light.observe()


def _pulled_open(world, model) -> float:
    """How far the default pull opens the drawer (m)."""
    world.reset()
    world.execute(model.action("open_drawer"), ("drawer1",), {})
    return world.snapshot().joints[("drawer1", "slide")]


def test_a_mechanisms_joint_is_the_models():
    """Its friction, damping, spring and detent; and the friction holds: the default pull opens
    the drawer, but not the jammed one (MuJoCo's default soft friction loss let it creep open)."""
    model = load(ROOT / "scenarios/workshop_jammed_drawer.cps")
    original = open_world("mujoco", model.world(None))
    try:
        assert _pulled_open(original, model) > 0.05
    finally:
        original.close()
    world = open_world("mujoco", model.world(model.novelties[0].name))
    try:
        assert _pulled_open(world, model) < 0.01
        m = world.scene.model
        for e in model.world(model.novelties[0].name).entities:
            for j in e.joints:
                jid = m.joint(f"{e.name}/{j.name}").id
                assert m.dof_frictionloss[m.jnt_dofadr[jid]] == pytest.approx(j.friction)
                assert m.dof_damping[m.jnt_dofadr[jid]] == pytest.approx(j.damping)
                assert m.jnt_stiffness[jid] == pytest.approx(j.spring)
                assert (mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, f"{e.name}/{j.name}/detent") >= 0) == (j.detent > 0)
        assert set(world.snapshot().joints) == {(e.name, j.name) for e in model.entities for j in e.joints}
    finally:
        world.close()


def test_whole_runs_in_mujoco_are_the_papers_fact_and_deterministic(tmp_path):
    """The heavy cover: the original world solved at NOE 0, the novelty at NOE 1 by informed; the
    same file and seed give the same trace and byte-identical learned PDDL."""
    model = load(ROOT / "scenarios/heavy_cover.cps")
    summary = cpsdsl.run(model, None, backend="mujoco", out=tmp_path / "original")
    assert summary["solved"] and summary["noe"] == 0 and summary["backend"] == "mujoco"
    options = cpsdsl.Options(strategy="informed")
    runs = [tmp_path / "a", tmp_path / "b"]
    for out in runs:
        summary = cpsdsl.run(model, "heavier", options=options, backend="mujoco", out=out)
        assert summary["solved"] and summary["noe"] == 1
    for name in ("trace.jsonl", "domain.learned.pddl", "controllers.yaml"):
        assert (runs[0] / name).read_bytes() == (runs[1] / name).read_bytes(), name


def test_without_mujoco_the_backend_is_a_clear_error(tmp_path):
    code = ("import sys; sys.modules['mujoco'] = None\n"
            "from cpsdsl.cli import main\n"
            f"sys.exit(main(['run', {str(ROOT / 'scenarios/heavy_cover.cps')!r}, '--backend', 'mujoco', '--original',"
            f" '--out', {str(tmp_path / 'r')!r}]))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 2, done.stderr
    assert "pip install 'cpsdsl[mujoco]'" in done.stderr and "Traceback" not in done.stderr


BOUNCE = """scenario bounce
use kitchen
table at (0.375, 0.0) size (0.55, 0.9)
location loc_a = (0.50, 0.00)
entity cup   : container cylinder(r=0.05, h=0.08) static restitution {r} at loc_a
entity cover : lid       box(0.04, 0.04, 0.04)   mass 0.5 restitution {r} on cup
goal not at(cover, loc_a)
"""


def _rebound(tmp_path, restitution: float) -> float:
    """The cover dropped 10 cm onto the cup, both of `restitution`: its speed up after the first
    impact over its speed down before it."""
    (tmp_path / "b.cps").write_text(BOUNCE.format(r=restitution))
    world = open_world("mujoco", load(tmp_path / "b.cps").world(None))
    try:
        m, d = world.scene.model, world.data
        body = world.scene.bodies["cover"]
        z, vz = m.jnt_qposadr[m.body_jntadr[body]] + 2, m.body_dofadr[body] + 2
        d.qpos[z] += 0.10
        d.qvel[:] = 0
        speeds = []
        for _ in range(240):
            mujoco.mj_step(m, d)
            speeds.append(d.qvel[vz])
        down = int(np.argmin(speeds))
        return -max(speeds[down:]) / speeds[down]
    finally:
        world.close()


def test_restitution_is_bullets_product_as_a_contacts_damping(tmp_path):
    """Two bodies of restitution 0.9 bounce at 0.81 (Bullet's product), as the damping ratio of
    the pair's contact makes it; of restitution 0 (MuJoCo's critically damped contact) they do not."""
    from cpsdsl.mujoco.scene import damping_ratio

    assert damping_ratio(0.0) == 1.0 and damping_ratio(1.0) == 0.0
    assert math.exp(-damping_ratio(0.3) * math.pi / math.sqrt(1 - damping_ratio(0.3) ** 2)) == pytest.approx(0.3)
    assert _rebound(tmp_path, 0.9) == pytest.approx(0.81, abs=0.05)
    assert _rebound(tmp_path, 0.0) < 0.15


DUCK = """scenario ducks
use kitchen
table at (0.375, 0.0) size (0.55, 0.9)
location loc_a = (0.50, 0.00)
entity duck : item asset("duck_vhacd.urdf", scale=1.6) mass 0.7 at loc_a
entity b : item asset("bracket.urdf", scale=2) mass 2 yaw 90 deg at (0.35, -0.2)
goal not at(duck, loc_a)
"""


def test_a_scaled_urdf_asset_is_pybullets_in_size_place_and_mass(tmp_path):
    """MuJoCo's URDF parser scales nothing: the backend scales every length of the file, and
    spreads the entity's mass over its links as the file's masses (3 : 1 here) -- the bracket's
    box at twice its size, where PyBullet's `globalScaling` puts it; the duck's meshes scaled,
    its centre PyBullet's (its box is not: PyBullet's box of a mesh has Bullet's collision margin)."""
    from test_assets import OFF_CENTRE_URDF

    (tmp_path / "bracket.urdf").write_text(OFF_CENTRE_URDF)
    (tmp_path / "ducks.cps").write_text(DUCK)
    model = load(tmp_path / "ducks.cps").world(None)
    seen = {}
    for backend in ("pybullet", "mujoco"):
        world = open_world(backend, model)
        try:
            seen[backend] = {n: b for n, b in world.snapshot().bodies.items() if n in ("duck", "b")}
            if backend == "mujoco":
                m = world.scene.model
                masses = sorted(float(m.body_mass[i]) for i in range(m.nbody) if m.body(i).name.startswith("b/"))
                assert masses == pytest.approx([0.5, 1.5])
                assert float(m.body_mass[world.scene.bodies["duck"]]) == pytest.approx(0.7)  # the file: 0.1 kg
                assert m.mesh_scale[m.mesh("duck/duck_vhacd").id] == pytest.approx([0.05 * 1.6] * 3)  # the file's 0.05, times the scale
        finally:
            world.close()
    mine, theirs = seen["mujoco"], seen["pybullet"]
    assert mine["b"].lo == pytest.approx(theirs["b"].lo, abs=0.002) and mine["b"].hi == pytest.approx(theirs["b"].hi, abs=0.002)
    assert mine["b"].hi[2] - mine["b"].lo[2] == pytest.approx(2 * 0.03, abs=0.001)
    assert mine["duck"].pos == pytest.approx(theirs["duck"].pos, abs=0.005)
    assert mine["duck"].lo[2] == pytest.approx(model.table.height, abs=0.003)


def test_a_grip_pushes_with_its_force_whatever_the_handle_is_wide(monkeypatch):
    """A 50 or 70 N grip on the drawer's 2 cm tab: each finger joint gets that force, as
    Bullet's finger motor gives it (with one stiffness for all grips, 5 mm short of the target at
    20 N, a finger 1 cm from it pushed at most 43 N, whatever grip was asked; and the URDF's 20 N
    effort, MuJoCo's joint force range, cut every grip to 20 N)."""
    model = load(ROOT / "scenarios/workshop_jammed_drawer.cps")
    world = open_world("mujoco", model.world("jammed"))
    m = world.scene.model
    dofs = [m.jnt_dofadr[m.joint("robot/" + f).id] for f in ("panda_finger_joint1", "panda_finger_joint2")]
    try:
        drive, seen = world.arm.drive, []

        def recording() -> None:
            seen.append(np.abs(world.data.qfrc_actuator[dofs]).min())  # what reaches the joint
            drive()

        monkeypatch.setattr(world.arm, "drive", recording)
        for grip in (50.0, 70.0):
            world.reset()
            seen.clear()
            world.execute(model.action("open_drawer"), ("drawer1",), {"grip": grip})
            assert max(seen) == pytest.approx(grip, abs=0.5)
        assert world.snapshot().joints[("drawer1", "slide")] > 0.05  # the 70 N pull, PyBullet's fix, opens it here too
    finally:
        world.close()
