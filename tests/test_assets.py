"""Bodies read from files (`asset("FILE", scale=S)`): found only where assets are looked for,
loaded and measured by the checker, built by the PyBullet scene with the entity's overrides,
moved as a box by the symbolic backend, and replayable (docs/language.md, "Assets")."""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pybullet as p
import pytest

import cpsdsl
from cpsdsl import assets, layout
from cpsdsl.cps.run import scenario_digest
from cpsdsl.lang import LangError, load
from conftest import ROOT

pytestmark = pytest.mark.physics

WEDGE = ROOT / "scenarios" / "wedge.obj"


def cuboid(path: Path, sx: float, sy: float, sz: float) -> Path:
    """An OBJ box sx x sy x sz, its bottom at z = 0, centred in x and y."""
    x, y = sx / 2, sy / 2
    vs = [(-x, -y, 0), (x, -y, 0), (x, y, 0), (-x, y, 0), (-x, -y, sz), (x, -y, sz), (x, y, sz), (-x, y, sz)]
    faces = ["1 4 3 2", "5 6 7 8", "1 2 6 5", "2 3 7 6", "3 4 8 7", "4 1 5 8"]
    path.write_text("".join(f"v {a:g} {b:g} {c:g}\n" for a, b, c in vs) + "".join(f"f {f}\n" for f in faces))
    return path


def scenario(folder: Path, entities: str, novelty: str = "", name: str = "s") -> Path:
    text = (f"scenario {name}\nuse kitchen\ntable at (0.375, 0.0) size (0.55, 0.9)\n"
            "location loc_a = (0.50, 0.00)\nlocation loc_b = (0.45, 0.20)\n"
            f"{entities}\ngoal not at(w, loc_a)\n{novelty}")
    path = folder / f"{name}.cps"
    path.write_text(text)
    return path


def errors(path: Path, extra: tuple[str, ...] = ()) -> list[str]:
    with pytest.raises(LangError) as e:
        load(path, extra)
    return [d.message for d in e.value.errors]


def located(path: Path) -> str:
    """`cpsdsl check`'s stderr, which must be a located diagnostic with exit 1, never a traceback."""
    proc = subprocess.run([sys.executable, "-m", "cpsdsl", "check", str(path)], capture_output=True, text=True,
                          cwd=path.parent, env={**os.environ, "PYTHONPATH": str(ROOT)}, timeout=120)
    assert proc.returncode == 1, proc.stderr
    assert "Traceback" not in proc.stderr and "internal error" not in proc.stderr
    assert f"{path.name}:6:" in proc.stderr, proc.stderr
    return proc.stderr


# ---- the form and what check measures --------------------------------------------------------------


def test_the_library_wedge_is_found_beside_its_scenario_and_measured_by_pybullet():
    model = load(ROOT / "scenarios" / "wedge_push.cps")
    shape = model.entity("wedge").shape
    a = shape.asset
    assert shape.kind == "asset" and a.file == "wedge.obj" and Path(a.path) == WEDGE.resolve()
    assert a.sha256 == hashlib.sha256(WEDGE.read_bytes()).hexdigest()
    sx, sy, sz = (shape.dim(d) for d in ("sx", "sy", "sz"))
    assert (sx, sy, sz) == a.extent
    # the mesh is 8 x 8 x 6 cm; PyBullet's box adds its collision margin (a few mm a side)
    assert 0.08 <= sx < 0.09 and 0.08 <= sy < 0.09 and 0.06 <= sz < 0.07
    assert sx - 0.08 == pytest.approx(sz - 0.06, abs=1e-6)  # the same margin on every side
    assert layout.height(shape) == sz and layout.footprint(shape) == (sx, sy)


def test_scale_scales_the_measured_box(folder):
    cuboid(folder / "brick.obj", 0.2, 0.1, 0.05)
    model = load(scenario(folder, 'entity w : item asset("brick.obj", scale=0.5) at loc_a\n'
                                  'entity v : item asset("brick.obj", 2) at loc_b'))
    half, double = model.entity("w").shape, model.entity("v").shape
    assert half.asset.scale == 0.5 and double.asset.scale == 2
    assert half.dim("sx") == pytest.approx(0.1, abs=0.01) and double.dim("sx") == pytest.approx(0.4, abs=0.01)
    assert half.dim("sz") == pytest.approx(0.025, abs=0.01)


def test_a_file_for_another_shape_and_an_asset_without_a_file_are_refused(folder):
    path = scenario(folder, 'entity w : item box("wedge.obj") at loc_a\nentity v : item asset(0.1) at loc_b')
    assert errors(path) == ["shape `box` takes sizes, not a file", "shape `asset` is read from a file"]
    path = scenario(folder, 'entity w : item asset("cube.obj", size=1) at loc_a\n'
                            'entity v : item asset("cube.obj", scale=0) at loc_b')
    assert errors(path) == ["shape `asset` takes a file and a `scale`", "a scale of 0 is not physical"]


# ---- where files are found, and where not -----------------------------------------------------------


def test_resolution_order_scenario_folder_modules_path_cpsdsl_path_then_pybullet_data(folder, tmp_path_factory,
                                                                                      monkeypatch):
    extra, env = tmp_path_factory.mktemp("extra"), tmp_path_factory.mktemp("env")
    monkeypatch.setenv("CPSDSL_PATH", str(env))
    data = assets.data_dir()
    assert (data / "cube.obj").is_file() and (data / "duck_vhacd.urdf").is_file()
    cuboid(folder / "cube.obj", 0.05, 0.05, 0.05)  # shadows pybullet_data's cube.obj
    cuboid(folder / "domains" / "modbox.obj", 0.05, 0.05, 0.05)  # beside the module kitchen.cpsd
    for d in (extra, env):
        cuboid(d / "both.obj", 0.05, 0.05, 0.05)
    cuboid(env / "envbox.obj", 0.05, 0.05, 0.05)
    entities = "\n".join(f'entity e{i} : item asset("{f}") at ({0.3 + 0.1 * (i % 4):g}, {-0.3 + 0.2 * (i // 4):g})'
                         for i, f in enumerate(("cube.obj", "modbox.obj", "both.obj", "envbox.obj", "duck_vhacd.urdf")))
    path = scenario(folder, entities + '\nentity w : item box(0.05, 0.05, 0.05) at loc_a')
    model = load(path, (str(extra),))
    found = [Path(model.entity(f"e{i}").shape.asset.path) for i in range(5)]
    assert found == [(folder / "cube.obj").resolve(), (folder / "domains" / "modbox.obj").resolve(),
                     (extra / "both.obj").resolve(), (env / "envbox.obj").resolve(), (data / "duck_vhacd.urdf").resolve()]
    assert [Path(p) for p in [d for d in assets.search_dirs(path, (folder / "domains" / "kitchen.cpsd",), (str(extra),))]] \
        == [folder.resolve(), (folder / "domains").resolve(), extra.resolve(), env.resolve()]  # then pybullet_data


def test_absolute_paths_and_escapes_are_refused_with_located_diagnostics(folder, tmp_path_factory):
    outside = tmp_path_factory.mktemp("outside")
    cuboid(outside / "secret.obj", 0.05, 0.05, 0.05)
    inner = folder / "inner"
    inner.mkdir()
    (inner / "domains").symlink_to(folder / "domains")
    rel = os.path.relpath(outside / "secret.obj", inner)
    (inner / "link.obj").symlink_to(outside / "secret.obj")
    for file, message in ((str(outside / "secret.obj"), "is an absolute path"),
                          (rel, "leads out of the folders assets are looked up in"),
                          ("link.obj", "(through a link)")):
        path = scenario(inner, f'entity w : item asset("{file}") at loc_a')
        (msg,) = errors(path)
        assert message in msg
        out = located(path)
        assert f"s.cps:6:{len('entity w : item asset(') + 2}: error:" in out  # at the file, inside its quotes
    assert (outside / "secret.obj").is_file()  # found, but never read


def test_a_missing_file_says_where_it_looked_and_what_is_close(folder):
    shutil.copy(WEDGE, folder / "wedge.obj")
    path = scenario(folder, 'entity w : item asset("wegde.obj") at loc_a')
    out = located(path)
    assert "error: no asset file `wegde.obj`" in out
    assert f"looked in: {folder.resolve()}" in out and str(assets.data_dir()) in out
    assert "did you mean `wedge.obj`?" in out
    path = scenario(folder, 'entity w : item asset("wedge.stl") at loc_a')
    assert errors(path) == ["asset file `wedge.stl` is neither a URDF nor an OBJ mesh"]


def test_a_broken_urdf_or_mesh_is_an_error_with_pybulletes_reason(folder):
    (folder / "bad.urdf").write_text("<robot name='x'><link name='base'>")  # not well-formed XML
    out = located(scenario(folder, 'entity w : item asset("bad.urdf") at loc_a'))
    assert "error: PyBullet cannot load `bad.urdf`: " in out and "XML_ERROR" in out
    (folder / "bad.obj").write_text("this is no mesh\n")
    (msg,) = errors(scenario(folder, 'entity w : item asset("bad.obj") at loc_a'))
    assert msg.startswith("PyBullet cannot load `bad.obj`: ") and "cannot extract anything useful" in msg


# ---- layout and stacking ---------------------------------------------------------------------------


def test_a_body_on_an_asset_stands_on_its_measured_top_in_the_layout_and_in_pybullet(folder):
    cuboid(folder / "slab.obj", 0.12, 0.10, 0.03)
    model = load(scenario(folder, 'entity base : item asset("slab.obj", scale=2) mass 1 at loc_b\n'
                                  'entity w : item box(0.04, 0.04, 0.04) mass 0.1 on base\n'
                                  'entity k : item asset("cube.obj", scale=0.05) mass 0.1 at loc_a'))
    slab = model.entity("base").shape
    assert slab.dim("sz") == pytest.approx(0.06, abs=0.01)
    poses = layout.nominal_poses(model)
    top = model.table.height + slab.dim("sz")
    assert poses["base"].z == pytest.approx(model.table.height + slab.dim("sz") / 2)
    assert (poses["w"].x, poses["w"].y, poses["w"].z) == pytest.approx((0.45, 0.2, top + 0.02))
    world = cpsdsl.open_world(model)
    try:
        bodies = world.snapshot().bodies
        assert bodies["base"].lo[2] == pytest.approx(model.table.height, abs=0.004)
        assert bodies["w"].lo[2] == pytest.approx(bodies["base"].hi[2], abs=0.004)
        assert bodies["w"].pos[:2] == pytest.approx((0.45, 0.2), abs=0.003)
        assert bodies["k"].pos[:2] == pytest.approx((0.5, 0.0), abs=0.003)
        facts = {(f.predicate, f.args) for f in world.observe()}
        assert ("at", ("w", "loc_b")) in facts and ("at", ("k", "loc_a")) in facts
    finally:
        world.close()


def test_check_lays_out_assets_like_any_body(folder):
    cuboid(folder / "slab.obj", 0.3, 0.3, 0.02)
    (msg,) = errors(scenario(folder, 'entity a : item asset("slab.obj") at loc_a\n'
                                     'entity w : item box(0.05, 0.05, 0.05) at (0.55, 0.05)'))
    assert msg.startswith("`a` and `w` overlap by")


# ---- the PyBullet scene and the overrides ----------------------------------------------------------


def _dynamics(world, name: str) -> list[tuple[float, float, float]]:
    body = world.scene.bodies[name]
    return [p.getDynamicsInfo(body, link, physicsClientId=world.client)[i] for link in
            range(-1, p.getNumJoints(body, physicsClientId=world.client)) for i in (0, 1, 5)]


OFF_CENTRE_URDF = """<?xml version="1.0"?>
<robot name="bracket">
  <link name="base">
    <inertial><origin xyz="0.05 0.02 0"/><mass value="0.3"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial>
    <visual><origin xyz="0.05 0.02 0"/><geometry><box size="0.06 0.04 0.03"/></geometry></visual>
    <collision><origin xyz="0.05 0.02 0"/><geometry><box size="0.06 0.04 0.03"/></geometry></collision>
  </link>
  <link name="tip">
    <inertial><origin xyz="0 0 0"/><mass value="0.1"/><inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial>
    <collision><origin xyz="0 0 0"/><geometry><box size="0.02 0.02 0.02"/></geometry></collision>
  </link>
  <joint name="fix" type="fixed"><parent link="base"/><child link="tip"/><origin xyz="0.09 0.02 -0.005"/></joint>
</robot>
"""


def test_the_scene_loads_assets_with_the_entitys_mass_friction_and_restitution(folder):
    cuboid(folder / "brick.obj", 0.08, 0.05, 0.04)
    (folder / "bracket.urdf").write_text(OFF_CENTRE_URDF)
    model = load(scenario(folder, 'entity duck : item asset("duck_vhacd.urdf") mass 0.7 friction 0.3 '
                                  'restitution 0.2 at loc_b\n'
                                  'entity w : item asset("brick.obj") mass 1.5 friction 0.9 at loc_a\n'
                                  'entity b : item asset("bracket.urdf") mass 2 friction 0.8 yaw 90 deg at (0.35, -0.2)',
                          'novelty n "" {\n  w.mass = 2.5\n  w.friction *= 2\n  b.at = (0.4, 0.1)\n}\n'))
    bracket = model.entity("b").shape
    # the box spans x 0.02..0.10 of the base frame: 8 cm long, centred 6 cm off the frame
    assert bracket.dim("sx") == pytest.approx(0.08, abs=0.01) and bracket.asset.offset[:2] == pytest.approx((0.06, 0.02))
    world = cpsdsl.open_world(model)
    try:
        assert _dynamics(world, "duck") == pytest.approx([0.7, 0.3, 0.2])  # the file says 0.1 kg and friction 1.0
        assert _dynamics(world, "w") == pytest.approx([1.5, 0.9, 0.0])
        assert _dynamics(world, "b") == pytest.approx([1.5, 0.8, 0.0, 0.5, 0.8, 0.0])  # 3 : 1, as the file's masses
        body = world.snapshot().bodies["b"]
        # turned by 90 deg, its box centred where the layout puts it, not its base frame
        assert body.pos[:2] == pytest.approx((0.35, -0.2), abs=0.003)
        assert [h - lo for lo, h in zip(body.lo, body.hi)][:2] == pytest.approx([bracket.dim("sy"), bracket.dim("sx")],
                                                                                abs=0.003)
        assert body.lo[2] == pytest.approx(model.table.height, abs=0.003)
    finally:
        world.close()
    world = cpsdsl.open_world(model, "n")
    try:
        assert _dynamics(world, "w") == pytest.approx([2.5, 1.8, 0.0])
        assert world.snapshot().bodies["b"].pos[:2] == pytest.approx((0.4, 0.1), abs=0.003)
    finally:
        world.close()


def test_a_novelty_scales_an_asset_as_a_whole_measured_again(folder):
    cuboid(folder / "brick.obj", 0.08, 0.06, 0.04)
    path = scenario(folder, 'entity w : item asset("brick.obj") at loc_a\nentity duck : item asset("duck_vhacd.urdf") at loc_b',
                    'novelty big "" {\n  w.size *= 2\n  duck.size *= 0.5\n}\n')
    model = load(path)
    world_model = model.world("big")
    for name, k in (("w", 2), ("duck", 0.5)):
        before, after = model.entity(name).shape, world_model.entity(name).shape
        assert after.asset.scale == k and after.asset.sha256 == before.asset.sha256
        assert after.dim("sx") == pytest.approx(k * before.dim("sx"), abs=0.01)
    world = cpsdsl.open_world(model, "big")
    try:
        bodies = world.snapshot().bodies
        size = [h - lo for lo, h in zip(bodies["w"].lo, bodies["w"].hi)]
        assert size == pytest.approx([world_model.entity("w").shape.dim(d) for d in ("sx", "sy", "sz")], abs=1e-4)
    finally:
        world.close()
    for change in ("w.sz = 0.02", "w.size = (0.1, 0.1, 0.1)", "duck.sx *= 2"):
        path.write_text(path.read_text().replace("w.size *= 2", change))
        assert errors(path) == [f"`{change[0] if change[0] == 'w' else 'duck'}` is an asset: its sizes are measured "
                                "from its file, which is scaled only as a whole"], change
        path.write_text(path.read_text().replace(change, "w.size *= 2"))
    path.write_text(path.read_text().replace("w.size *= 2", "w.size *= 1000"))
    assert errors(path) == ["a scale of 1000 after the novelty is not physical"]


# ---- digest, runs, replay, the symbolic backend ------------------------------------------------------


def test_the_digest_holds_the_files_content_not_its_place(folder, tmp_path_factory):
    cuboid(folder / "brick.obj", 0.08, 0.06, 0.04)
    path = scenario(folder, 'entity w : item asset("brick.obj") at loc_a')
    before = scenario_digest(load(path))
    elsewhere = tmp_path_factory.mktemp("moved")
    shutil.copytree(folder, elsewhere, dirs_exist_ok=True)
    assert scenario_digest(load(elsewhere / path.name)) == before
    text = (folder / "brick.obj").read_text()
    (folder / "brick.obj").write_text(text + "# the same mesh, another file\n")
    assert scenario_digest(load(path)) != before


def test_the_wedge_scenario_runs_at_noe_0_and_records_its_asset(tmp_path):
    model = load(ROOT / "scenarios" / "wedge_push.cps")
    summary = cpsdsl.run(model, None, options=cpsdsl.Options(seed=0), out=tmp_path / "run")
    assert summary["solved"] and summary["noe"] == 0
    assert summary["assets"] == {"wedge": {"file": "wedge.obj", "path": str(WEDGE.resolve())}}
    from cpsdsl.cps.replay import asset_roots

    assert asset_roots(summary) == (str(WEDGE.parent.resolve()),)
    # the kept scenario.cps, away from the mesh, loads again with the recorded folders
    kept = tmp_path / "run" / "scenario.cps"
    assert "no asset file `wedge.obj`" in " ".join(errors(kept))
    assert scenario_digest(load(kept, asset_roots(summary))) == summary["scenario_digest"]


def test_the_symbolic_backend_moves_an_asset_as_its_box(tmp_path):
    model = load(ROOT / "scenarios" / "wedge_push.cps")
    world = cpsdsl.open_world(model, backend="symbolic")
    shape = model.entity("wedge").shape
    body = world.snapshot().bodies["wedge"]
    assert [h - lo for lo, h in zip(body.lo, body.hi)] == pytest.approx([shape.dim(d) for d in ("sx", "sy", "sz")])
    assert body.lo[2] == pytest.approx(model.table.height)
    world.close()
    rules = ROOT / "scenarios" / "kitchen.rules.yaml"
    for novelty, noe in ((None, 0), ("leaden", 3)):
        summary = cpsdsl.run(model, novelty, options=cpsdsl.Options(seed=0), backend="symbolic", rules=rules,
                             out=tmp_path / str(novelty))
        assert summary["solved"] and summary["noe"] == noe


def test_checking_a_scenario_without_assets_loads_no_simulator():
    code = ("import sys, cpsdsl.lang; cpsdsl.lang.load('scenarios/heavy_cover.cps'); "
            "print('pybullet' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True,
                         env={**os.environ, "PYTHONPATH": str(ROOT)}).stdout
    assert out.strip() == "False"


def test_check_prints_its_verdict_and_nothing_of_pybullets():
    proc = subprocess.run([sys.executable, "-m", "cpsdsl", "check", "--strict", "scenarios/wedge_push.cps"],
                          capture_output=True, text=True, cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)}, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == "scenarios/wedge_push.cps: ok (7 actions, 11 predicates, 1 entities, 1 novelty)\n"
    assert proc.stderr == ""


def test_the_language_server_documents_the_asset_shape():
    from cpsdsl.lsp import Word, builtin_doc

    doc = builtin_doc(Word("asset", 0, 16, 21, "entity w : item ", '("wedge.obj") at loc_a'))
    assert doc.startswith('**shape** `asset("FILE", scale=S)`') and "pybullet_data" in doc
