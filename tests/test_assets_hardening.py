"""Assets that crashed or escaped (issue 24): every file an asset is made of is checked before
PyBullet sees it, resolved against its own folder only and hashed, measured in a child process
whose crash or hang is a located error, independent of the current directory; a body below the
floor is a diverged world; no `cpsdsl-asset-*` folder outlives a check (docs/language.md, "Assets")."""

from __future__ import annotations

import math
import os
import signal
import struct
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import pybullet as p
import pytest

import cpsdsl
from cpsdsl import assets, ground
from cpsdsl.lang import load
from conftest import ROOT
from test_assets import cuboid, errors, located, scenario

pytestmark = pytest.mark.physics

CUBE = "".join(f"v {x:g} {y:g} {z:g}\n" for x in (-0.025, 0.025) for y in (-0.025, 0.025) for z in (0, 0.05)) + \
    "f 1 2 4 3\nf 5 6 8 7\nf 1 2 6 5\nf 3 4 8 7\nf 1 3 7 5\nf 2 4 8 6\n"
INERTIAL = '<inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial>'


def urdf(geometry: str, links: int = 1) -> str:
    """A chain of `links` links, each with `geometry` (the elements inside <link>)."""
    body = "".join(f'<link name="l{i}">{INERTIAL}{geometry}</link>\n' for i in range(links))
    joints = "".join(f'<joint name="j{i}" type="fixed"><parent link="l{i}"/><child link="l{i + 1}"/>'
                     f'<origin xyz="0 0 0.001"/></joint>\n' for i in range(links - 1))
    return f'<?xml version="1.0"?>\n<robot name="r">\n{body}{joints}</robot>\n'


def mesh(filename: str, scale: str = "1 1 1") -> str:
    return f'<collision><geometry><mesh filename="{filename}" scale="{scale}"/></geometry></collision>'


def asset_errors(folder: Path, file: str, files: dict[str, str], scale: str = "") -> list[str]:
    for name, text in files.items():
        (folder / name).parent.mkdir(parents=True, exist_ok=True)
        (folder / name).write_text(text)
    return errors(scenario(folder, f'entity w : item asset("{file}"{scale}) at loc_a'))


# ---- files checked before PyBullet sees them ---------------------------------------------------------


@pytest.mark.parametrize("text, message", [
    ("v nan nan nan\n" + CUBE, "`w.obj`, line 1: `v nan nan nan` is not a finite point"),
    (CUBE + "v 0 0 nan\n", "`w.obj`, line 15: `v 0 0 nan` is not a finite point"),  # once silently dropped
    (CUBE + "v 0 0 inf\n", "`w.obj`, line 15: `v 0 0 inf` is not a finite point"),
    (CUBE + "vn 0 nan 1\n", "`w.obj`, line 15: `vn 0 nan 1` is not a finite point"),
    (CUBE + "f 1 2 99\n", "`w.obj`, line 15: face corner `99` names v 99, but only 8 are given before it"),
    (CUBE + "f 1/5 2 3\n", "`w.obj`, line 15: face corner `1/5` names vt 5, but only 0 are given before it"),
    ("v 0 0 0\nv 0.05 0 0\nv 0.05 0.05 0\nv 0 0.05 0\nf 1 2 3 4\n", "the collision mesh `w.obj` is flat along z"),
])
def test_an_obj_that_pybullet_would_misread_is_refused_with_the_line(folder, text, message):
    assert asset_errors(folder, "w.obj", {"w.obj": text}) == [message]


def test_counts_are_bounded(folder, monkeypatch):
    monkeypatch.setattr(assets, "MAX_VERTICES", 7)
    assert asset_errors(folder, "w.obj", {"w.obj": CUBE}) == ["`w.obj` has more than 7 vertices or 400000 faces"]
    monkeypatch.setattr(assets, "MAX_FILE_BYTES", 100)
    (msg,) = asset_errors(folder, "v.obj", {"v.obj": CUBE})
    assert msg == f"`v.obj` is {len(CUBE)} bytes"


@pytest.mark.parametrize("files, message", [
    ({"r.urdf": urdf('<collision><geometry><box size="0.01 0.01 0.01"/></geometry></collision>', 2000)},
     "`r.urdf` has 2000 links and 1999 joints"),  # PyBullet dies of SIGSEGV on this chain
    ({"r.urdf": urdf(mesh("m.obj", "nan nan nan")), "m.obj": CUBE}, '`r.urdf`: <mesh scale="nan nan nan"> is not a finite number'),
    ({"r.urdf": urdf(mesh("m.obj", "0 0 0")), "m.obj": CUBE}, "`r.urdf`, link `l0`: mesh scale `0 0 0` is not physical"),
    ({"r.urdf": urdf(mesh("m.obj", "1e9")), "m.obj": CUBE}, "`r.urdf`, link `l0`: mesh scale `1e9` is not physical"),
    ({"r.urdf": urdf(mesh("m.obj"), 1), "m.obj": "v nan 0 0\n" + CUBE}, "`m.obj`, line 1: `v nan 0 0` is not a finite point"),
    ({"r.urdf": urdf("")}, "`r.urdf` has no collision geometry: its body would fall through the table"),
    ({"r.urdf": urdf('<visual><geometry><box size="0.1 0.1 0.1"/></geometry></visual>')},
     "`r.urdf` has no collision geometry: its body would fall through the table"),
    ({"r.urdf": urdf("<collision><geometry/></collision>")}, "`r.urdf`, link `l0`: a <collision> <geometry> without a shape"),
    ({"r.urdf": urdf('<collision><geometry><box size="0 0.1 0.1"/></geometry></collision>')},
     "`r.urdf`, link `l0`: a <box> of no size"),
    ({"r.urdf": urdf('<collision><origin xyz="0 nan 0"/><geometry><sphere radius="0.1"/></geometry></collision>')},
     '`r.urdf`: <origin xyz="0 nan 0"> is not a finite number'),
    ({"r.urdf": urdf(mesh("m.dae")), "m.dae": "<COLLADA/>"}, "`r.urdf`, link `l0`: mesh `m.dae` is not read by cpsdsl"),
    ({"r.urdf": urdf(mesh("m.stl")), "m.stl": "solid m\nfacet normal 0 0 1\nouter loop\nvertex 0 0 nan\nvertex 1 0 0\n"
      "vertex 0 1 0\nendloop\nendfacet\nendsolid m\n"}, "`m.stl` has a vertex that is not finite"),
])
def test_a_urdf_that_pybullet_would_crash_on_or_misread_is_refused(folder, files, message):
    assert asset_errors(folder, "r.urdf", files) == [message]


def test_a_binary_stl_is_read_for_its_box_and_its_vertices_checked(folder):
    triangle = struct.pack("<12fH", 0, 0, 1, 0, 0, 0, 0.1, 0, 0, 0, 0.2, 0.05, 0)
    (folder / "m.stl").write_bytes(b"\0" * 80 + struct.pack("<I", 1) + triangle)
    lo, hi, _ = assets._mesh(folder / "m.stl")
    assert lo == [0, 0, 0] and hi == pytest.approx([0.1, 0.2, 0.05])
    (folder / "n.stl").write_bytes(b"\0" * 80 + struct.pack("<I", 1) + triangle.replace(struct.pack("<f", 0.05),
                                                                                       struct.pack("<f", math.nan)))
    with pytest.raises(assets.AssetError, match="`n.stl` has a vertex that is not finite"):
        assets._mesh(folder / "n.stl")


def test_check_refuses_them_located_with_exit_1(folder):
    (folder / "r.urdf").write_text(urdf(mesh("m.obj", "nan 1 1")))
    (folder / "m.obj").write_text(CUBE)
    out = located(scenario(folder, 'entity w : item asset("r.urdf") at loc_a'))
    assert "s.cps:6:24: error: `r.urdf`: <mesh scale=\"nan 1 1\"> is not a finite number" in out
    assert "expected finite numbers" in out


def test_an_asset_scale_outside_the_range_is_refused_with_the_range(folder):
    for scale in ("1e-300", "1e300", "0", "1000"):
        (msg,) = asset_errors(folder, "w.obj", {"w.obj": CUBE}, f", scale={scale}")
        assert msg == f"a scale of {float(scale):g} is not physical"
    out = located(scenario(folder, 'entity w : item asset("w.obj", scale=1e-300) at loc_a'))
    assert "s.cps:6:38: error: a scale of 1e-300 is not physical" in out and "expected a factor in [0.0001, 100]" in out


def test_a_body_smaller_than_a_millimetre_is_refused_though_pybullets_margin_makes_its_box_bigger(folder):
    (msg,) = asset_errors(folder, "w.obj", {"w.obj": CUBE}, ", scale=0.001")  # a 5 cm cube at 0.001: 50 um
    assert msg == "a size of 5e-05 m (the largest side of `w.obj` without PyBullet's margin, at scale 0.001) is not physical"


# ---- every file an asset names stays in its folder, and is in the digest --------------------------------


def test_files_an_asset_names_are_refused_when_they_lead_out(folder, tmp_path_factory):
    outside = tmp_path_factory.mktemp("outside")
    (outside / "x.obj").write_text(CUBE)
    (outside / "x.mtl").write_text("newmtl m\n")
    (outside / "x.png").write_bytes(b"\x89PNG")
    (folder / "link.obj").symlink_to(outside / "x.obj")
    rel = os.path.relpath(outside, folder)
    cases = [
        ({"r.urdf": urdf(mesh(f"{rel}/x.obj"))}, f"`r.urdf` names mesh `{rel}/x.obj`, which leads out of {folder.resolve()}"),
        ({"r.urdf": urdf(mesh(str(outside / "x.obj")))}, f"`r.urdf` names mesh `{outside / 'x.obj'}`: an absolute path"),
        ({"r.urdf": urdf(mesh("package://robot/x.obj"))}, "`r.urdf` names mesh `package://robot/x.obj`: a `package://` path"),
        ({"r.urdf": urdf(mesh("file:///etc/x.obj"))}, "`r.urdf` names mesh `file:///etc/x.obj`: a `file://` path"),
        ({"r.urdf": urdf(mesh("link.obj"))}, f"`r.urdf` names mesh `link.obj`, which leads out of {folder.resolve()}"),
        ({"r.urdf": urdf(mesh("m.obj") + f'<visual><geometry><box size="0.1 0.1 0.1"/></geometry><material name="t">'
                         f'<texture filename="{rel}/x.png"/></material></visual>'), "m.obj": CUBE},
         f"`r.urdf` names texture `{rel}/x.png`, which leads out of {folder.resolve()}"),
        ({"r.urdf": urdf(mesh("nowhere.obj"))}, f"`r.urdf` names mesh `nowhere.obj`, which is not a file in {folder.resolve()}"),
    ]
    for files, message in cases:
        assert asset_errors(folder, "r.urdf", files) == [message], message
    assert asset_errors(folder, "w.obj", {"w.obj": f"mtllib {rel}/x.mtl\n" + CUBE}) == \
        [f"`w.obj` names material library `{rel}/x.mtl`, which leads out of {folder.resolve()}"]
    assert asset_errors(folder, "w.obj", {"w.obj": "mtllib w.mtl\n" + CUBE, "w.mtl": f"newmtl m\nmap_Kd -s 1 1 1 {rel}/x.png\n"}) \
        == [f"`w.mtl` names texture `{rel}/x.png`, which leads out of {folder.resolve()}"]


def test_files_inside_the_folder_are_found_from_the_naming_file_and_hashed(folder):
    (folder / "meshes").mkdir()
    (folder / "meshes" / "m.obj").write_text("mtllib m.mtl\n" + CUBE)
    (folder / "meshes" / "m.mtl").write_text("newmtl m\nmap_Kd skin.png\n")
    (folder / "meshes" / "skin.png").write_bytes(b"one")
    (folder / "urdf").mkdir()
    (folder / "urdf" / "r.urdf").write_text(urdf(mesh("../meshes/m.obj")))  # `..` that stays inside
    path = (folder / "urdf" / "r.urdf").resolve()
    body = assets._inspect(path, folder.resolve())
    meshes = folder.resolve() / "meshes"
    assert set(body.parts) == {path, meshes / "m.obj", meshes / "m.mtl", meshes / "skin.png"}
    assert f'filename="{meshes / "m.obj"}"' in body.urdf  # what PyBullet loads names the checked path
    before = assets.digest(body.parts)
    (folder / "meshes" / "skin.png").write_bytes(b"two")  # a texture is part of what the body is
    assert assets.digest(assets._inspect(path, folder.resolve()).parts) != before


def test_a_urdf_measures_the_same_from_any_current_directory(folder, tmp_path_factory, monkeypatch):
    (folder / "m.obj").write_text(CUBE)  # 5 cm
    (folder / "r.urdf").write_text(urdf(mesh("m.obj")))
    elsewhere = tmp_path_factory.mktemp("elsewhere")
    cuboid(elsewhere / "m.obj", 0.2, 0.2, 0.2)  # PyBullet looked in the current directory first
    path = scenario(folder, 'entity w : item asset("r.urdf") at loc_a')
    sizes = []
    for cwd in (folder, elsewhere):
        monkeypatch.chdir(cwd)
        assets._measure.cache_clear()
        shape = load(path).entity("w").shape
        sizes.append((shape.asset.extent, shape.asset.sha256))
    assert sizes[0] == sizes[1] and sizes[0][0][0] < 0.06
    # the scene loads the same checked text: the mesh by its absolute path
    from cpsdsl.sim import scene

    assert f'filename="{(folder / "m.obj").resolve()}"' in scene.urdf(load(path).entity("w"))[0]


# ---- a crash or a hang of PyBullet is an error at the shape ----------------------------------------


def _leftovers(tmp: Path) -> list[str]:
    return sorted(p.name for p in tmp.glob("cpsdsl-asset-*"))


def test_a_pybullet_crash_is_a_located_error_not_the_death_of_check_or_the_language_server(folder, monkeypatch,
                                                                                         tmp_path_factory):
    tmp = tmp_path_factory.mktemp("tmp")
    monkeypatch.setattr(tempfile, "tempdir", str(tmp))
    monkeypatch.setattr(assets, "MAX_LINKS", 10_000)  # let the chain PyBullet dies on through the checks
    (folder / "r.urdf").write_text(urdf('<collision><geometry><box size="0.01 0.01 0.01"/></geometry></collision>', 2000))
    path = scenario(folder, 'entity w : item asset("r.urdf") at loc_a')
    from cpsdsl.lsp import analyse

    (d,) = analyse(path, path.read_text()).diagnostics
    assert d.message == "PyBullet crashed loading `r.urdf` (signal 11)" and (d.line, d.col) == (6, 24)
    assert "passed cpsdsl's checks" in d.hint
    assert _leftovers(tmp) == []


def test_a_measurement_that_takes_too_long_is_an_error(folder, monkeypatch, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("tmp")
    monkeypatch.setattr(tempfile, "tempdir", str(tmp))
    monkeypatch.setattr(assets, "MEASURE_TIMEOUT_S", 0.01)
    (msg,) = asset_errors(folder, "w.obj", {"w.obj": CUBE + "# a new file\n"})
    assert msg == "PyBullet took more than 0.01 s loading `w.obj`"
    assert _leftovers(tmp) == []


@pytest.mark.parametrize("sig, code, said", [(signal.SIGTERM, 143, "terminated"), (signal.SIGINT, 130, "interrupted"),
                                             (signal.SIGKILL, -9, None)])
def test_a_check_stopped_while_measuring_leaves_no_asset_folder(folder, tmp_path_factory, sig, code, said):
    tmp = tmp_path_factory.mktemp("tmp")
    (folder / "w.obj").write_text(CUBE)
    path = scenario(folder, 'entity w : item asset("w.obj") at loc_a')
    def measuring() -> bool:
        # the child is measuring (it takes a second to start PyBullet); a killed check waits for it to start
        return bool(_leftovers(tmp)) and (sig != signal.SIGKILL or bool(list(tmp.glob("cpsdsl-asset-*/as-is.urdf"))))

    for _ in range(5):  # a check that measured and ended between two looks is started again: not yet the case
        proc = subprocess.Popen([sys.executable, "-m", "cpsdsl", "check", str(path)], stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True,
                                env={**os.environ, "PYTHONPATH": str(ROOT), "TMPDIR": str(tmp)},
                                preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))  # as from a terminal
        while not measuring() and proc.poll() is None:
            time.sleep(0.002)
        if measuring() and proc.poll() is None:
            break
        out = proc.communicate()
        assert proc.returncode == 0 and _leftovers(tmp) == [], out  # it ended on its own, and clean
    else:
        pytest.fail("the check was never caught while measuring in 5 tries")
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == code and (said is None or err.strip().endswith(f"cpsdsl: {said}")), err
    for _ in range(3000):  # killed, it cannot clean up: the measuring child, which outlives it, does
        if not _leftovers(tmp):
            break
        time.sleep(0.01)
    assert _leftovers(tmp) == []


# ---- a body below the floor is a diverged world --------------------------------------------------------


def test_a_body_below_the_floor_is_not_physical():
    model = load(ROOT / "scenarios" / "wedge_push.cps")
    snap = ground.nominal_snapshot(model)
    ground.check_physical(snap)
    fallen = ground.Body((0.5, 0.0, -4.0), (0.46, -0.04, -4.03), (0.54, 0.04, -3.97))  # 4 m down, 10 m is far
    with pytest.raises(ground.WorldDiverged, match=r"wedge fell through the floor \(its top at z = -3.97 m\)"):
        ground.check_physical(replace(snap, bodies={"wedge": fallen}))
    on_floor = ground.Body((0.9, 0.0, 0.03), (0.86, -0.04, -0.002), (0.94, 0.04, 0.058))  # knocked off the table
    ground.check_physical(replace(snap, bodies={"wedge": on_floor}))


def test_pybullet_reports_a_body_that_fell_through_the_floor_as_diverged():
    model = load(ROOT / "scenarios" / "wedge_push.cps")
    world = cpsdsl.open_world(model)
    try:
        body = world.scene.bodies["wedge"]
        p.resetBasePositionAndOrientation(body, (0.5, 0.0, -4.0), (0, 0, 0, 1), physicsClientId=world.client)
        with pytest.raises(ground.WorldDiverged, match="wedge fell through the floor"):
            world.snapshot()
    finally:
        world.close()


def test_checking_a_scenario_with_assets_loads_no_simulator_in_the_checking_process():
    code = ("import sys, cpsdsl.lang; cpsdsl.lang.load('scenarios/wedge_push.cps'); "
            "print('pybullet' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True,
                         env={**os.environ, "PYTHONPATH": str(ROOT)}).stdout
    assert out.strip() == "False"  # PyBullet runs in the measuring child only
