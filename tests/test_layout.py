"""Issue 12: the domain library, every body a novelty target, layout checks, diagnostics.

* `use kitchen` resolves in any folder (cpsdsl's own library, after the scenario's folders
  and CPSDSL_PATH), and the wheel ships the library as package data.
* A novelty can change the table (friction, height, size, place), the robot (base, grip
  force and speed, joint torque and speed) and any entity's place, yaw and sizes; both
  backends build the world so changed.
* `check` reports bodies off the table, overlapping bodies and targets outside the arm's
  measured envelope, in the original world and under every novelty; `--strict` makes the
  warnings errors.
"""

from __future__ import annotations

import json
import math
import os
import re
import shutil
import subprocess
import sys

import pytest

import cpsdsl
from cpsdsl import catalog, layout
from cpsdsl import model as m
from cpsdsl.lang.check import analyse, library
from cpsdsl.pddl.compile import compile_model
from cpsdsl.symbolic.world import SymbolicWorld
from cpsdsl.world import controller_values
from conftest import ROOT

pytestmark = pytest.mark.unit

HEAD = """scenario s
use kitchen
robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5
location loc_a = (0.50, 0.00)
location loc_b = (0.40, 0.20)
entity cup   : container cylinder(r=0.035, h=0.08)  static friction 1.0  at loc_a
entity cover : lid       box(0.09, 0.07, 0.02)      mass 0.5  friction 0.5  on cup
goal not at(cover, loc_a)
"""


@pytest.fixture(autouse=True)
def _no_cpsdsl_path(monkeypatch):
    monkeypatch.delenv("CPSDSL_PATH", raising=False)


def cli(*args, cwd=None, env=None):
    return subprocess.run([sys.executable, "-m", "cpsdsl", *map(str, args)], capture_output=True, text=True,
                          timeout=120, cwd=cwd, env=env)


def write(tmp_path, text, name="s.cps"):
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def report(tmp_path, text):
    """(model or None, [(line, severity, message)]) of a scenario written outside the checkout."""
    model, rep = analyse(write(tmp_path, text))
    return model, [(d.line, d.severity, d.message) for d in rep.diagnostics]


# ---- the domain library -------------------------------------------------------------------------


@pytest.mark.integration
def test_a_scenario_in_any_folder_uses_the_shipped_kitchen(tmp_path):
    shutil.copy(ROOT / "scenarios" / "heavy_cover.cps", tmp_path)
    env = {k: v for k, v in os.environ.items() if k != "CPSDSL_PATH"}
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")])
    checked = cli("check", "heavy_cover.cps", cwd=tmp_path, env=env)
    assert checked.returncode == 0 and checked.stdout.startswith("heavy_cover.cps: ok"), checked.stderr
    compiled = cli("compile", "heavy_cover.cps", "--out", "out", cwd=tmp_path, env=env)
    assert compiled.returncode == 0, compiled.stderr
    assert (tmp_path / "out" / "domain.pddl").read_text() == compile_model(cpsdsl.load(ROOT / "scenarios" / "heavy_cover.cps"), "heavier")[0]


def test_the_library_comes_after_the_scenario_folders_and_cpsdsl_path(tmp_path, monkeypatch):
    text = (ROOT / "domains" / "kitchen.cpsd").read_text()
    (tmp_path / "lib").mkdir()
    (tmp_path / "lib" / "kitchen.cpsd").write_text(text + "type from_path\n")
    work = tmp_path / "work"
    work.mkdir()
    s = write(work, HEAD)
    assert "from_path" not in {t.name for t in cpsdsl.load(s).types}  # the library's kitchen
    monkeypatch.setenv("CPSDSL_PATH", str(tmp_path / "lib"))
    assert "from_path" in {t.name for t in cpsdsl.load(s).types}
    assert (library() / "kitchen.cpsd").read_text() == text


def test_the_wheel_ships_the_library():
    """pyproject.toml takes the package `cpsdsl.domains` (the link to domains/) and every module
    in it into the wheel (a built wheel's listing was checked by hand: cpsdsl/domains/kitchen.cpsd)."""
    import fnmatch
    import tomllib

    tool = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    assert "cpsdsl.domains" in tool["packages"]
    modules = sorted(p.name for p in (ROOT / "domains").glob("*.cpsd"))
    assert "kitchen.cpsd" in modules
    for name in modules:
        assert any(fnmatch.fnmatch(name, g) for g in tool["package-data"]["cpsdsl.domains"]), name
        assert (ROOT / "cpsdsl" / "domains" / name).read_text() == (ROOT / "domains" / name).read_text()


def test_a_missing_module_is_one_error(tmp_path):
    model, diags = report(tmp_path, HEAD.replace("use kitchen", "use kitchn") + 'novelty n "d" {\n  cover.mass = 6\n}\n')
    assert model is None and len(diags) == 1 and diags[0][2] == "no domain module `kitchn`"


# ---- novelty targets ----------------------------------------------------------------------------

EVERYTHING = HEAD + """novelty everything "d" {
  table.friction *= 0.1
  table.height = 0.55
  table.size = (0.6, 0.9)
  robot.at = (-0.05, 0.05)
  robot.grip_force = 5 N
  robot.grip_speed = 2 cm/s
  robot.joint_torque = 0.5
  cup.at = loc_b
  cover.yaw = 90 deg
  cover.sx = 8 cm
  cover.mass = 0.6 kg
  controller push.rate = 30 mm/s
  controller push.orientation = 45 deg
}
"""


def test_a_novelty_changes_the_table_the_robot_and_any_entity(tmp_path):
    model = cpsdsl.load(write(tmp_path, EVERYTHING))
    w = model.world("everything")
    assert w.table == m.Table(0.375, 0.0, 0.6, 0.9, 0.55, 0.05)
    assert w.robot == m.Robot("panda", -0.05, 0.05, 0.625, grip_force=5.0, grip_speed=0.02, joint_torque=0.5)
    assert w.robot_base() == (-0.05, 0.05, 0.625)  # the lower table does not lower the arm
    assert w.entity("cup").placement == m.Placement("location", "loc_b")
    cover = w.entity("cover")
    assert cover.yaw == pytest.approx(math.pi / 2) and cover.shape.dim("sx") == pytest.approx(0.08) and cover.mass == 0.6
    push = model.action("push")
    si = controller_values(w, push, {})
    assert si["rate"] == pytest.approx(0.03) and si["orientation"] == pytest.approx(math.radians(45))
    assert model.world(None) is model and model.robot_base() == (0.0, 0.0, 0.625)
    # the robot's knowledge is the same in every world
    assert compile_model(model, "everything")[0] == compile_model(model, None)[0]


@pytest.mark.physics
def test_both_backends_build_the_changed_world(tmp_path):
    from cpsdsl.sim.world import PyBulletWorld

    w = cpsdsl.load(write(tmp_path, EVERYTHING)).world("everything")
    sym = SymbolicWorld(w).snapshot()
    pyb = PyBulletWorld(w)
    try:
        snap = pyb.snapshot()
        assert pyb.scene.robot_base == (-0.05, 0.05, 0.625)
        assert snap.table_top == sym.table_top == 0.55 and snap.robot_base == sym.robot_base == (-0.05, 0.05)
        for s in (sym, snap):
            cup, cover = s.bodies["cup"], s.bodies["cover"]
            assert cup.pos[:2] == pytest.approx((0.40, 0.20), abs=0.005)
            assert cup.lo[2] == pytest.approx(0.55, abs=0.005)  # on the lowered table
            # turned 90 deg: the 8 cm side lies along y, the 7 cm one along x
            assert cover.hi[0] - cover.lo[0] == pytest.approx(0.07, abs=0.004)
            assert cover.hi[1] - cover.lo[1] == pytest.approx(0.08, abs=0.004)
        assert pyb.arm.limits.grip_force == 5.0 and pyb.arm._force[0] == pytest.approx(87 * 0.5)
    finally:
        pyb.close()


def test_a_name_after_a_value_starts_the_next_change(tmp_path):
    """Units are names too: `m` after a value is a unit, but `m.friction` is an entity's change."""
    text = HEAD.replace("goal", "entity m : item box(0.04, 0.04, 0.04) at (0.3, 0.2)\ngoal") + (
        'novelty n "d" {\n  cover.mass = 6\n  m.friction = 2\n  cover.sz = 3 cm\n}\n')
    (nov,) = cpsdsl.load(write(tmp_path, text)).novelties
    assert nov.changes == (m.SetProperty("cover", "mass", 6.0), m.SetProperty("m", "friction", 2.0),
                           m.SetProperty("cover", "sz", 0.03))


def test_the_grammar_knows_every_unit():
    text = (ROOT / "grammar" / "cps.lark").read_text()
    (pattern,) = re.findall(r"^VALUE_UNIT\.\d+: /\(\?:([^)]*)\)", text, re.M)
    assert set(pattern.replace("\\/", "/").split("|")) == set(catalog.UNITS)


# ---- layout checks ------------------------------------------------------------------------------


def test_off_the_table_and_overlapping_bodies_are_errors(tmp_path):
    text = HEAD.replace("goal", "entity far : item box(0.04, 0.04, 0.04) at (0.80, 0.10)\n"
                                "entity pad : item box(0.10, 0.10, 0.01) static at (0.30, 0.20)\n"
                                "entity blk : item box(0.04, 0.04, 0.04) at (0.31, 0.20)\n"
                                "entity edge : item box(0.04, 0.04, 0.04) at (0.64, -0.2)\ngoal")
    model, diags = report(tmp_path, text)
    assert model is None
    assert diags == [
        (9, "error", "`far` stands at (0.8, 0.1), off the table: it starts on the floor"),
        (11, "error", "`blk` and `pad` overlap by 0.010 m: the simulator would start them inside each other"),
        (12, "warning", "`edge` overhangs the table's edge by 0.010 m"),
    ]


def test_an_entity_off_the_table_is_on_the_floor_and_out_of_sight(tmp_path):
    model = cpsdsl.load(write(tmp_path, HEAD + 'novelty gone "d" {\n  cup.at = (0.9, 0.0)\n}\n'))
    poses = layout.nominal_poses(model.world("gone"))
    assert poses["cup"].support == "floor" and poses["cup"].z == pytest.approx(0.04)
    problem = compile_model(model, "gone")[1]
    assert "(is_visible cup)" not in problem and "(reachable cup)" not in problem
    assert "(is_visible cup)" in compile_model(model, None)[1]


def test_what_the_scenario_may_mean_is_a_warning(tmp_path):
    text = HEAD.replace("goal", "entity near : item box(0.04, 0.04, 0.04) at (0.20, -0.35)\ngoal") + (
        'novelty gone "d" {\n  cup.at = (0.9, 0.0)\n}\n')
    model, diags = report(tmp_path, text)
    assert model is not None
    assert diags == [
        (9, "warning", "`near` is 0.40 m from the arm's base at a bearing of -60 deg, outside where the arm can grasp "
                       "(0.65..0.75 m at that bearing): `shake` on it would fail with \"target unreachable\""),
        (11, "warning", "under novelty `gone`, `cover` is 0.90 m from the arm's base, beyond its reach (0.8 m): "
                        "`within_reach` is false of it"),
        (11, "warning", "under novelty `gone`, `cup` stands at (0.9, 0), off the table: it starts on the floor"),
    ]


def test_a_novelty_that_puts_bodies_inside_each_other_is_an_error(tmp_path):
    text = HEAD + 'novelty crowd "d" {\n  add entity inside : item box(0.04, 0.04, 0.04) at (0.52, 0.0)\n}\n'
    model, diags = report(tmp_path, text)
    assert model is None and diags == [
        (10, "error", "under novelty `crowd`, `cup` and `inside` overlap by 0.035 m: the simulator would start them "
                      "inside each other")]


@pytest.mark.integration
def test_check_strict_turns_warnings_into_errors(tmp_path):
    p = write(tmp_path, HEAD.replace("goal", "entity near : item box(0.04, 0.04, 0.04) at (0.20, -0.35)\ngoal"))
    plain, strict = cli("check", p), cli("check", "--strict", p)
    assert plain.returncode == 0 and plain.stdout.startswith(f"{p}: ok") and ": warning: `near`" in plain.stderr
    assert plain.stderr.rstrip().endswith("1 warning")
    assert strict.returncode == 1 and not strict.stdout and ": error: `near`" in strict.stderr
    assert strict.stderr.rstrip().endswith("1 error")


@pytest.mark.integration
def test_a_run_shows_the_warnings_check_would(tmp_path):
    p = write(tmp_path, HEAD.replace("goal", "entity near : item box(0.04, 0.04, 0.04) at (0.20, -0.35)\ngoal"))
    out = cli("run", p, "--original", "--backend", "symbolic", "--rules", ROOT / "scenarios/kitchen.rules.yaml",
              "--out", tmp_path / "run", "--json")
    assert out.returncode == 0 and json.loads(out.stdout)["solved"]
    assert ": warning: `near` is 0.40 m from the arm's base" in out.stderr and "1 warning" in out.stderr


@pytest.mark.integration
def test_the_shipped_scenarios_check_clean_under_strict():
    """Every shipped scenario is clean under --strict but those built around what a warning says,
    which give exactly that warning (far_switch's switch and far_lever's lever stand beyond reach: a stick reaches them)."""
    deliberate = {"far_switch": "`switch1` is 0.93 m from the arm's base, beyond its reach (0.8 m)",
                  "far_lever": "`lever1` is 0.86 m from the arm's base, beyond its reach (0.8 m)"}
    files = sorted(f for f in (ROOT / "scenarios").glob("*.cps") if f.stem not in deliberate)
    out = cli("check", "--strict", *files)
    assert out.returncode == 0 and not out.stderr, out.stderr
    assert out.stdout.count(": ok") == len(files)
    for name, warning in deliberate.items():
        out = cli("check", ROOT / "scenarios" / f"{name}.cps")
        assert out.returncode == 0 and warning in out.stderr and "1 warning" in out.stderr, out.stderr


@pytest.mark.physics
def test_the_envelope_is_where_the_skills_work(tmp_path):
    """The documented envelope against the real skill: the checker warns where the grasp fails
    (0.40 m at -60 deg, inside `within_reach`), not where it works (0.70 m at -60 deg)."""
    from cpsdsl.sim.world import PyBulletWorld

    outcomes = {}
    for d in (0.40, 0.70):
        x, y = d * math.cos(math.radians(-60)), d * math.sin(math.radians(-60))
        text = HEAD.replace("size (0.55, 0.9)", "size (0.55, 1.6)").replace(
            "goal", f"entity box1 : item box(0.05, 0.05, 0.05) mass 0.2 at ({x:.4f}, {y:.4f})\ngoal")
        model, diags = report(tmp_path, text)
        warned = any("`box1`" in msg and "outside where the arm can grasp" in msg for _, _, msg in diags)
        world = PyBulletWorld(model)
        try:
            result = world.execute(model.action("shake"), ("box1",), {})
        finally:
            world.close()
        outcomes[d] = (warned, result.ok, "unreachable" in result.message)
    assert outcomes == {0.40: (True, False, True), 0.70: (False, True, False)}


def test_the_documented_envelope_is_the_checked_one():
    doc = (ROOT / "docs" / "language.md").read_text(encoding="utf-8")
    rows = {line.split("|")[1].strip(): [c.strip() for c in line.split("|")[2:-1]]
            for line in doc.splitlines() if line.startswith("| ") and "–" in line}
    bearings = [int(b.replace("−", "-")) for b in re.search(r"^\| bearing \(deg\) \|(.*)\|$", doc, re.M).group(1).split("|")]
    for label, table in (("grasp from above (`shake`, `pick_place`, `uncover`), m", layout.GRASP_ENVELOPE_M),
                         ("push, some angle (the check)", layout.PUSH_ENVELOPE_M)):
        documented = {b: tuple(float(v) for v in cell.split("–")) for b, cell in zip(bearings, rows[label])}
        assert documented == table, label
    assert re.search(r"`OVERLAP_TOL_M`[^\n|]*\| 0\.001 m", doc) and layout.OVERLAP_TOL_M == 0.001
