"""The MuJoCo backend beside PyBullet (issue 28): the stiff knob's and the stiff door's physical reasons, and
bench/engines.py's table of a scenario in both engines with each one's knowledge in the other.
Skipped where `mujoco`, an extra (pip install '.[mujoco]'), is missing."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.physics

pytest.importorskip("mujoco", reason="the mujoco backend is an extra: pip install '.[mujoco]'")

import cpsdsl  # noqa: E402
from cpsdsl.lang import load  # noqa: E402
from cpsdsl.world import open_world  # noqa: E402
from conftest import ROOT  # noqa: E402

KNOB = load(ROOT / "scenarios/workshop_stiff_knob.cps")


def _turned(grip_n: float) -> float:
    """The stiff dial's angle after one turn at `grip_n` per finger, in MuJoCo (rad)."""
    world = open_world("mujoco", KNOB.world("stiff"))
    try:
        world.execute(KNOB.action("turn_on"), ("knob1",), {"grip": grip_n})
        return world.snapshot().joints[("knob1", "dial")]
    finally:
        world.close()


def test_the_stiff_knob_turns_in_mujoco_as_coulomb_says():
    """Two pads of friction 1.0 (x the knob's 1.0) at N newtons each on a knob of radius 25 mm carry
    at most 2 x 1.0 x N x 0.025 N m: 0.25 N m at 5 N, short of the hardened 0.3 N m, and 0.5 N m at
    10 N, past it.  MuJoCo turns it as that says; the default 20 N (1.0 N m) turns it too, where
    PyBullet's pads slip (docs/engines.md: its pads' friction is spent sliding vertically)."""
    assert _turned(5.0) < 1.2  # dial_on needs 1.2 rad: the pads slip
    assert _turned(10.0) > 1.2


DOOR = (ROOT / "scenarios/workshop_stiff_door.cps").read_text()


def _door_turned(hinge_n_m: float) -> float:
    """The door's angle after one 70 N pull, its hinge's friction `hinge_n_m`, in MuJoCo (rad)."""
    model = cpsdsl.loads(DOOR.replace("door1.hinge.friction = 12", f"door1.hinge.friction = {hinge_n_m}"),
                  name=str(ROOT / "scenarios/workshop_stiff_door.cps"))
    world = open_world("mujoco", model.world("seized"))
    try:
        world.execute(model.action("open_door"), ("door1",), {"grip": 70.0})
        return world.snapshot().joints[("door1", "hinge")]
    finally:
        world.close()


def test_the_stiff_doors_hinge_holds_in_mujoco_as_coulomb_says():
    """Two 70 N pads of friction 1.0 carry at most 140 N at the tab: the more the hinge's friction,
    the less a 70 N pull turns the door, and against 100 N m (about 540 N at the tab) much less
    (measured 0.26 and 0.10 rad; not zero at 100 N m, not traced).  PyBullet's door turns about 0.35 rad whatever the friction (docs/engines.md), so its
    `open_door_grip_70` is PyBullet's artefact."""
    turned = [_door_turned(f) for f in (12.0, 100.0)]
    assert turned[0] > 0.2 and turned[1] < 0.6 * turned[0]


def test_the_engines_table_says_which_discoveries_carry_over(tmp_path):
    """The heavy cover in both engines: originals at NOE 0, both novelties fail, PyBullet's push from
    the robot's side solves MuJoCo's world at NOE 0, MuJoCo's fast push fails in PyBullet."""
    done = subprocess.run([sys.executable, str(ROOT / "bench/engines.py"), "--out", str(tmp_path),
                           str(ROOT / "scenarios/heavy_cover.cps")], capture_output=True, text=True, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    (row,) = [json.loads(line) for line in (tmp_path / "rows.jsonl").read_text().splitlines()]
    assert row["original_noe"] == 0 and row["novelty_fails_mujoco"] and row["novelty_fails_pybullet"]
    assert row["mujoco_with_pybullet"]["noe"] == 0
    assert row["mujoco_with_pybullet"]["carried"] == ["push_orientation_180"]
    assert row["pybullet_with_mujoco"]["artefacts"] == ["push_rate_150"]
    assert "PB `push_orientation_180` carries over; MJ `push_rate_150` is MJ's artefact" in done.stdout
    # a second call reads the runs back rather than running them again
    again = subprocess.run([sys.executable, str(ROOT / "bench/engines.py"), "--out", str(tmp_path),
                            str(ROOT / "scenarios/heavy_cover.cps")], capture_output=True, text=True, cwd=tmp_path)
    assert again.stdout == done.stdout
    assert Path(tmp_path / "heavy_cover" / "informed-mujoco" / "summary.json").is_file()
