"""The MuJoCo world filmed (issue 28): `--record` and `cpsdsl replay` of a MuJoCo run, from the
fixed camera drawn offscreen by OpenGL (EGL or OSMesa), and the clear error where there is none.
Skipped where `mujoco`, an extra (pip install '.[mujoco]'), is missing."""

import json
import subprocess
import sys

import pytest

pytestmark = pytest.mark.physics

pytest.importorskip("mujoco", reason="the mujoco backend is an extra: pip install '.[mujoco]'")
pytest.importorskip("imageio", reason="recording is an extra: pip install '.[record]'")

from cpsdsl.diagnostics import InputError  # noqa: E402
from cpsdsl.lang import load  # noqa: E402
from cpsdsl.mujoco import render as mj_render  # noqa: E402
from cpsdsl.sim.render import camera_image  # noqa: E402
from cpsdsl.world import open_world  # noqa: E402
from conftest import ROOT  # noqa: E402

HEAVY = str(ROOT / "scenarios" / "heavy_cover.cps")
FAST = ["--fps", "1", "--size", "64x48"]
RUN = ["run", HEAVY, "--backend", "mujoco", "--seed", "0", "--json"]


def cli(*args) -> subprocess.CompletedProcess:
    proc = subprocess.run([sys.executable, "-m", "cpsdsl", *map(str, args)], cwd=ROOT, capture_output=True, text=True,
                          timeout=600)
    assert "Traceback" not in proc.stderr, proc.stderr
    return proc


def test_a_mujoco_run_is_filmed_and_replayed_as_it_happened(tmp_path):
    """Filming changes nothing of the run (the camera only reads the scene); a replay of its episode
    runs the same steps to the same outcomes (checked against the trace) and films it again."""
    filmed, plain = tmp_path / "filmed", tmp_path / "plain"
    for out, extra in ((filmed, ["--record", *FAST]), (plain, [])):
        proc = cli(*RUN, "--no-incubation", "--out", out, *extra)
        assert proc.returncode == 1, proc.stderr  # the heavy cover's default push fails
    assert (filmed / "trace.jsonl").read_bytes() == (plain / "trace.jsonl").read_bytes()
    (clip,) = json.loads((filmed / "media" / "index.json").read_text())["clips"]
    assert clip["kind"] == "episode" and clip["frames"] > 5
    proc = cli("replay", plain, "--episode", "1", *FAST)
    assert proc.returncode == 0, proc.stderr
    assert "replayed as the trace has it" in proc.stderr
    (again,) = json.loads((plain / "media" / "index.json").read_text())["clips"]
    assert again["frames"] == clip["frames"] and again["sim_s"] == clip["sim_s"]
    trace = plain / "trace.jsonl"  # a step that came out otherwise: the replay says so, and keeps nothing
    sim_s = json.loads(trace.read_text().splitlines()[1])["sim_s"]
    trace.write_text(trace.read_text().replace(f'"sim_s": {sim_s},', f'"sim_s": {sim_s + 1},', 1))
    proc = cli("replay", plain, "--episode", "1", *FAST)
    assert proc.returncode == 1 and "differs from the trace at push(cover, loc_a)" in proc.stderr


def test_the_camera_shows_the_scene_pybullets_shot():
    """The fixed camera's picture of the settled world: the table (brown: much more red than blue)
    covers the same pixels as in PyBullet's picture from the same camera."""
    model = load(HEAVY).world(None)
    pictures = {}
    for backend in ("mujoco", "pybullet"):
        world = open_world(backend, model)
        try:
            pictures[backend] = camera_image(world, 160, 120).astype(float)
        finally:
            world.close()
    mujoco_table, pybullet_table = ((rgb[..., 0] > rgb[..., 2] + 30) for rgb in pictures.values())
    assert pybullet_table.mean() > 0.2
    assert (mujoco_table & pybullet_table).sum() / (mujoco_table | pybullet_table).sum() > 0.8


def test_without_opengl_the_camera_is_a_clear_error(monkeypatch):
    monkeypatch.setattr(mj_render, "GL_BACKENDS", ())
    world = open_world("mujoco", load(HEAVY).world(None))
    try:
        with pytest.raises(InputError, match="the mujoco world's camera: no OpenGL context.*--backend pybullet"):
            world.picture(64, 48)
    finally:
        world.close()
