"""`cpsdsl sweep` and `cpsdsl render` through the CLI, on the real simulator."""

import subprocess
import sys

import pytest

from cpsdsl.world import open_world
from cpsdsl.cps.sweep import sweep
from cpsdsl.lang import load

pytestmark = pytest.mark.physics


def test_sweep_maps_where_the_heavy_cover_comes_off():
    model = load("scenarios/heavy_cover.cps")
    world = open_world("pybullet", model.world("heavier"))
    try:
        result = sweep(model, "heavier", "push", "orientation", 3, world)
    finally:
        world.close()
    assert result.step == "push(cover, loc_a)" and result.failed_step == "push(cover, loc_a)"
    assert [r.value for r in result.rows] == [0.0, 90.0, 180.0]
    by_value = {r.value: r.effects_met for r in result.rows}
    assert by_value[0.0] is False  # the default direction stalls on the heavy cover
    assert by_value[180.0] is True  # pushing toward the robot takes it off (PHYSICS-NOTES)


def test_sweep_and_render_cli(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "cpsdsl", "sweep", "scenarios/heavy_cover.cps", "--action", "push",
                           "--param", "rate", "--points", "2"], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "rate swept" in proc.stdout and "150.0" in proc.stdout
    bad = subprocess.run([sys.executable, "-m", "cpsdsl", "sweep", "scenarios/heavy_cover.cps", "--action", "push",
                          "--param", "speed"], capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and "no parameter `speed`" in bad.stderr
    png = tmp_path / "scene.png"
    proc = subprocess.run([sys.executable, "-m", "cpsdsl", "render", "scenarios/burner.cps", "--out", str(png),
                           "--width", "160", "--height", "120"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
