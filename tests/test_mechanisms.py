"""Mechanisms: articulated entities (button, drawer, door, lever, knob), their joints in the
language, URDF and physics, the skills that operate them (pull, turn, press), novelties on
joints, and the workshop scenarios built on them.

The physics tests run one skill in real PyBullet physics (DIRECT) and read the joint
back: each skill's default works in the original world and fails, with nothing
scripted, under a plausible novelty of the joint (a jammed drawer, a stiff knob, a
stiffer switch).  The thresholds there are measured, not declared; the symbolic
backend's rules (scenarios/workshop.rules.yaml) restate them.
"""

import math
from dataclasses import replace

import pybullet as p
import pytest

from cpsdsl import catalog
from cpsdsl import model as m
from cpsdsl.cps.agent import Options
from cpsdsl.cps.run import run_scenario
from cpsdsl.diagnostics import LangError
from cpsdsl.lang import load
from cpsdsl.symbolic.rules import load_rules
from cpsdsl.world import open_world
from conftest import ROOT

pytestmark = pytest.mark.physics

WORKSHOP = ["workshop_jammed_drawer", "workshop_stiff_knob", "workshop_stiff_switch", "workshop_stiff_door"]
HEAD = "scenario s\nuse workshop\nrobot panda\n"
GOAL = "goal drawer_open(d)\n"


def check(tmp_path, text: str) -> m.Model:
    path = tmp_path / "s.cps"
    path.write_text(text)
    return load(path, (str(ROOT / "domains"),))


def errors(tmp_path, text: str) -> list[str]:
    with pytest.raises(LangError) as e:
        check(tmp_path, text)
    return [d.render(None) for d in e.value.diagnostics]


def scenario(name: str) -> m.Model:
    return load(ROOT / "scenarios" / f"{name}.cps")


# ---- the language ------------------------------------------------------------------------------------

def test_a_mechanism_needs_no_sizes_and_gets_its_shapes_joint(tmp_path):
    model = check(tmp_path, HEAD + "entity d : cabinet drawer() static at (0.5, 0.1)\n" + GOAL)
    d = model.entity("d")
    assert d.shape == m.Shape("drawer", (("sx", 0.16), ("sy", 0.20), ("sz", 0.10)))
    assert d.joints == (m.Joint("slide", "prismatic", "x", 0.0, 0.12, friction=2.0),)
    button = check(tmp_path, HEAD + "entity b : switch button(0.06) static at (0.5, 0.1)\ngoal pressed(b)\n").entity("b")
    assert button.joints == (m.Joint("plunger", "prismatic", "z", 0.0, catalog.BUTTON_TRAVEL_M,
                                     detent=catalog.BUTTON_DETENT_N),)


def test_a_joint_declared_in_units_is_resolved_in_si(tmp_path):
    model = check(tmp_path, HEAD + (
        "entity d : cabinet drawer(0.2, 0.25, 0.12) static at (0.5, 0.1)"
        "  joint slide { prismatic axis x limits [0, 15] cm friction 30 N damping 2 Ns/m spring 40 N/m }\n"
        "entity k : dial knob() static at (0.4, -0.2)"
        "  joint dial { revolute limits [-90, 180] deg friction 0.3 Nm spring 0.1 Nm/rad detent 0.02 Nm }\n"
        "entity t : toggle lever() static at (0.35, 0.33)  joint pivot { axis x }\n") + GOAL)
    assert model.entity("d").joint("slide") == m.Joint("slide", "prismatic", "x", 0.0, 0.15, 30.0, 2.0, 40.0, 0.0)
    dial = model.entity("k").joint("dial")
    assert (dial.lower, dial.upper) == pytest.approx((-math.pi / 2, math.pi))
    assert (dial.friction, dial.spring, dial.detent) == (0.3, 0.1, 0.02)
    assert model.entity("t").joint("pivot").axis == "x"


def test_a_novelty_changes_a_joint(tmp_path):
    model = check(tmp_path, HEAD + "entity d : cabinet drawer() static at (0.5, 0.1)\n" + GOAL
                  + 'novelty jam "jammed" {\n  d.slide.friction = 70\n  d.slide.upper *= 0.5\n}\n')
    assert model.novelties[0].changes[0] == m.SetProperty("d", "friction", 70.0, joint="slide")
    joint = model.world("jam").entity("d").joint("slide")
    assert (joint.friction, joint.upper) == (70.0, 0.06)
    assert model.entity("d").joint("slide").friction == 2.0  # the agent's model keeps the original


def test_a_novelty_may_change_the_joint_of_an_entity_it_adds(tmp_path):
    model = check(tmp_path, HEAD + "entity d : cabinet drawer() static at (0.5, 0.1)\n" + GOAL
                  + 'novelty n "a stiff knob appears" {\n  add entity k : dial knob() static at (0.4, -0.2)\n'
                    '  k.dial.friction = 0.5\n}\n')
    assert model.world("n").entity("k").joint("dial").friction == 0.5


def test_an_unknown_shape_lists_the_shapes(tmp_path):
    out = errors(tmp_path, HEAD + "entity d : cabinet drawr() static at (0.5, 0.1)\n" + GOAL)
    assert out[0].startswith(f"{tmp_path / 's.cps'}:4:20: error: unknown shape `drawr`")
    assert "expected `asset`, `box`, `button`, `cylinder`, `door`, `drawer`, `knob`, `lever`, `plate`" in out[0]
    assert "did you mean `drawer`?" in out[0]


@pytest.mark.parametrize("grounding, message, expected", [
    ("joint(b, pivot) > 0", "`b` (a `button`) has no joint `pivot`", "one of its joints: `plunger`"),
    ("joint(c, hinge) > 0", "`c` (a `cylinder`) has no joint `hinge`", "an articulated entity (shapes with joints"),
    ("opening(b, plungr) > 0.5", "`b` (a `button`) has no joint `plungr`", "one of its joints: `plunger`"),
])
def test_joint_names_are_checked_against_the_entitys_joints(tmp_path, grounding, message, expected):
    out = errors(tmp_path, HEAD + f"predicate odd(o: item) := {grounding}\n"
                 "entity b : switch button(0.06) static at (0.5, 0.1)\n"
                 "entity c : tool cylinder(0.03, 0.1) at (0.4, 0.2)\ngoal pressed(b)\n")
    assert len(out) == 1 and message in out[0] and f"expected {expected}" in out[0]
    assert ("did you mean `plunger`?" in out[0]) == ("plung" in grounding)


def test_a_variables_joint_is_checked_against_its_types_entities(tmp_path):
    out = errors(tmp_path, HEAD + "predicate odd(s: switch) := joint(s, slide) > 0\n"
                 "entity b : switch button(0.06) static at (0.5, 0.1)\ngoal pressed(b)\n")
    assert len(out) == 1 and "`switch` has no joint `slide`" in out[0] and "expected one of its joints: `plunger`" in out[0]


@pytest.mark.parametrize("joint, message", [
    ("hinge { }", "a `drawer` has no joint `hinge`"),
    ("slide { revolute }", "joint `slide` is prismatic, not revolute"),
    ("slide { axis z }", "joint `slide` cannot slide along axis `z`"),
    ("slide { friction 3 Nm }", "`Nm` is not a unit of friction for a prismatic joint (force)"),
    ("slide { limits [0.1, 0] m }", "limits [0.1, 0] m of joint `slide` are inverted or empty"),
    ("slide { limits [0.02, 0.1] m }", "leave out its rest position 0"),
    ("slide { friction 5000 }", "friction of 5000 N for joint `slide` is not physical"),
    ("slide { spring 1 spring 2 }", "`spring` of joint `slide` given twice"),
])
def test_bad_joint_declarations(tmp_path, joint, message):
    out = errors(tmp_path, HEAD + f"entity d : cabinet drawer() static at (0.5, 0.1) joint {joint}\n" + GOAL)
    assert len(out) == 1 and message in out[0], out


def test_the_valid_joints_are_listed(tmp_path):
    out = errors(tmp_path, HEAD + "entity d : cabinet drawer() static at (0.5, 0.1) joint slid { }\n" + GOAL)
    assert "expected one of its joints: `slide`" in out[0] and "did you mean `slide`?" in out[0]


@pytest.mark.parametrize("change, message", [
    ("d.slid.friction = 3", "entity `d` has no joint `slid`"),
    ("d.slide.mass = 3", "`mass` is not a property of a joint a novelty can change"),
    ("d.slide.friction = 5000", "friction of 5000 N after the novelty is not physical"),
    ("d.slide.upper = -0.1", "would have limits [0, -0.1]"),
    ("d.slide.friction *= 0", "a factor on friction must be positive"),
])
def test_bad_joint_novelties(tmp_path, change, message):
    out = errors(tmp_path, HEAD + "entity d : cabinet drawer() static at (0.5, 0.1)\n" + GOAL
                 + f'novelty n "n" {{\n  {change}\n}}\n')
    assert len(out) == 1 and message in out[0], out


def test_joint_blocks_are_formatted_and_reparsed():
    from cpsdsl.lang.fmt import format_text

    text = ("entity d : cabinet drawer()  static  at (0.5, 0)  joint slide {prismatic limits [0,12] cm friction 30 N}\n"
            'novelty n "x" {\n  d.slide.friction=3\n}\n')
    out, diags = format_text(text)
    assert not diags
    assert "joint slide { prismatic limits [0, 12] cm friction 30 N }" in out and "d.slide.friction = 3" in out


# ---- URDF: what PyBullet loads -----------------------------------------------------------------------

def test_every_mechanism_loads_with_its_declared_joint(tmp_path):
    from cpsdsl.sim.scene import build

    model = check(tmp_path, HEAD + (
        "entity d : cabinet drawer() static at (0.50, 0.20)  joint slide { limits [0, 10] cm damping 3 }\n"
        "entity o : cupboard door() static at (0.50, -0.20)\n"
        "entity t : toggle lever() static at (0.30, 0.25)  joint pivot { axis x limits [-30, 60] deg }\n"
        "entity k : dial knob() static at (0.35, -0.05)\n"
        "entity b : switch button(0.06) static at (0.30, -0.25)\n") + GOAL)
    client = p.connect(p.DIRECT)
    try:
        scene = build(model, client)
        want = {("d", "slide"): (p.JOINT_PRISMATIC, (-1, 0, 0), 0.0, 0.10),
                ("o", "hinge"): (p.JOINT_REVOLUTE, (0, 0, -1), 0.0, math.pi / 2),
                ("t", "pivot"): (p.JOINT_REVOLUTE, (-1, 0, 0), -math.pi / 6, math.pi / 3),
                ("k", "dial"): (p.JOINT_REVOLUTE, (0, 0, 1), 0.0, 1.5 * math.pi),
                ("b", "plunger"): (p.JOINT_PRISMATIC, (0, 0, -1), 0.0, catalog.BUTTON_TRAVEL_M)}
        assert set(scene.joints) == set(want)
        for (name, joint), (kind, axis, lo, hi) in want.items():
            info = p.getJointInfo(scene.bodies[name], scene.joints[(name, joint)], physicsClientId=client)
            assert (info[1].decode(), info[2]) == (joint, kind)
            assert info[13] == pytest.approx(axis) and (info[8], info[9]) == pytest.approx((lo, hi))
        slide = p.getJointInfo(scene.bodies["d"], scene.joints[("d", "slide")], physicsClientId=client)
        assert slide[6] == 0.0  # PyBullet's explicit damping is off: the scene's motor damps (below)
        assert {(j.body, j.index): j.joint.damping for j in scene.sprung}[scene.bodies["d"], slide[0]] == 3.0
        assert set(scene.handles) == set(want_names := {n for n, _ in want}) and want_names == set(scene.bodies)
        assert [j.joint.spring for j in scene.sprung if j.joint.spring] == [model.entity("t").joint("pivot").spring]
        # a mechanism with a front faces the arm's base
        _, q = p.getBasePositionAndOrientation(scene.bodies["d"], physicsClientId=client)
        assert p.getEulerFromQuaternion(q)[2] == pytest.approx(math.atan2(0.20, 0.50))
    finally:
        p.disconnect(client)


# ---- physics: each skill's default works in the original world, and fails under a novelty ---------------

def skill_outcome(name: str, action: str, target: str, novelty: str | None, settings=None):
    """Run one action on PyBullet; its joint's position and whether the action's effect holds."""
    model = scenario(name)
    world = open_world("pybullet", model.world(novelty))
    try:
        result = world.execute(model.action(action), (target,), settings or {})
        effect = model.action(action).eff[0]
        atoms = world.observe()
        return result.ok, world.snapshot().joints, m.Fact(effect.predicate, (target,)) in atoms
    finally:
        world.close()


@pytest.mark.parametrize("name, action, target, joint, opened", [
    ("workshop_jammed_drawer", "open_drawer", "drawer1", "slide", 0.08),
    ("workshop_stiff_knob", "turn_on", "knob1", "dial", 1.3),
    ("workshop_stiff_switch", "press_switch", "btn1", None, None),
])
def test_the_default_skill_works_in_the_original_world_and_fails_under_the_novelty(name, action, target, joint, opened):
    ok, joints, done = skill_outcome(name, action, target, None)
    assert ok and done
    if joint:
        assert joints[(target, joint)] >= opened
    nov = scenario(name).novelties[0].name
    ok, joints, done = skill_outcome(name, action, target, nov)
    assert ok and not done  # the controller ran its course: the physics held the mechanism
    if joint:
        assert joints[(target, joint)] < opened / 3


def test_a_sprung_joint_springs_back_and_an_unsprung_one_stays(tmp_path):
    from cpsdsl.sim.world import PyBulletWorld

    text = HEAD + "entity t : toggle lever() static at (0.45, 0.1)" \
                  "  joint pivot { friction 0.01 Nm damping 0.02 Nms/rad spring SPRING }\ngoal thrown(t)\n"
    after = {}
    for spring in ("1 Nm/rad", "0"):
        w = PyBulletWorld(check(tmp_path, text.replace("SPRING", spring)))
        body, index = w.scene.bodies["t"], w.scene.joints[("t", "pivot")]
        p.resetJointState(body, index, 0.5, physicsClientId=w.client)
        w.arm.hold(1.0)
        after[spring] = w.snapshot().joints[("t", "pivot")]
        w.close()
    assert abs(after["1 Nm/rad"]) < 0.1 and after["0"] > 0.4  # unsprung, gravity tips it further


def test_a_damped_joint_creeps_and_never_runs_away(tmp_path):
    """PyBullet's own damping is explicit: 1 Nms/rad or more sent this light lever to PyBullet's speed
    limit.  The scene's damping is a motor, solved with the step's forces: the lever, let go at
    0.5 rad, tips under gravity to its limit undamped, and creeps when damped, however much."""
    from cpsdsl.sim.world import PyBulletWorld

    text = HEAD + "entity t : toggle lever() static at (0.45, 0.1)  joint pivot { friction 0 spring 0 damping DAMP }\ngoal thrown(t)\n"
    for damping in ("0", "0.1", "5", "500"):
        w = PyBulletWorld(check(tmp_path, text.replace("DAMP", damping)))
        body, index = w.scene.bodies["t"], w.scene.joints[("t", "pivot")]
        p.resetJointState(body, index, 0.5, physicsClientId=w.client)
        speeds = []
        for _ in range(72):  # 0.3 s
            w._step()
            speeds.append(abs(p.getJointState(body, index, physicsClientId=w.client)[1]))
        q = p.getJointState(body, index, physicsClientId=w.client)[0]
        w.close()
        if damping == "0":
            assert q == pytest.approx(math.pi / 4, abs=0.01) and max(speeds) > 2  # it falls to its limit
        elif damping == "0.1":
            assert 0.55 < q < 0.75  # slowed, still falling
        else:
            assert 0.5 <= q < 0.55 and max(speeds) < 0.5  # creeping: no jump to the speed limit


# ---- the workshop scenarios ----------------------------------------------------------------------------

@pytest.mark.parametrize("name", WORKSHOP)
def test_workshop_original_worlds_are_solved_at_noe_0(tmp_path, name):
    summary = run_scenario(scenario(name), None, Options(), tmp_path / "run")
    assert summary["solved"] and summary["noe"] == 0 and summary["episodes"] == 1


SOLVED_BY = {"workshop_jammed_drawer": "open_drawer_grip_50", "workshop_stiff_knob": "turn_on_grip_50",
             "workshop_stiff_switch": "press_switch_force_45", "workshop_stiff_door": "open_door_grip_50"}


@pytest.mark.slow
@pytest.mark.parametrize("name", WORKSHOP)
def test_workshop_novelties_are_solved_by_a_babbled_variant(tmp_path, name):
    model = scenario(name)
    summary = run_scenario(model, model.novelties[0].name, Options(), tmp_path / "run")
    assert summary["solved"] and summary["noe"] >= 1 and summary["success_actions"] == [SOLVED_BY[name]]


# ---- the symbolic backend --------------------------------------------------------------------------------

@pytest.mark.parametrize("name", WORKSHOP)
def test_the_symbolic_backend_runs_the_workshop_as_physics_does(tmp_path, name):
    rules = load_rules(ROOT / "scenarios" / "workshop.rules.yaml")
    model = scenario(name)
    original = run_scenario(model, None, Options(), tmp_path / "orig", backend="symbolic", world_options={"rules": rules})
    assert original["solved"] and original["noe"] == 0
    novel = run_scenario(model, model.novelties[0].name, Options(), tmp_path / "nov", backend="symbolic",
                         world_options={"rules": rules})
    assert novel["solved"] and novel["noe"] >= 1 and novel["success_actions"] == [SOLVED_BY[name]]


def test_symbolic_kinematics_move_only_the_joint_a_skill_operates():
    model = scenario("workshop_stiff_knob")
    w = open_world("symbolic", model)
    w.execute(model.action("press_switch"), ("btn1",), {})
    w.execute(replace(model.action("turn_on"), eff=()), ("btn1",), {})  # a turn does nothing to a plunger
    assert w.snapshot().joints == {("knob1", "dial"): 0.0, ("btn1", "plunger"): 0.0}  # the plunger sprang back
    assert m.Fact("pressed", ("btn1",)) in w.observe()  # ... after the latch saw it in
    w.execute(model.action("turn_on"), ("knob1",), {})
    assert w.snapshot().joints[("knob1", "dial")] == pytest.approx(math.pi / 2)
    assert m.Fact("dial_on", ("knob1",)) in w.observe()


def test_a_rule_reads_a_joint_property(tmp_path):
    from cpsdsl.diagnostics import InputError
    from cpsdsl.symbolic.rules import Condition

    model = scenario("workshop_jammed_drawer")
    cond = Condition("target.slide.friction", ">=", 60.0)
    assert not cond.holds(model, {"target": "drawer1"}, {})
    assert cond.holds(model.world("jammed"), {"target": "drawer1"}, {})
    assert not Condition("target.dial.friction", ">=", 0.0).holds(model, {"target": "drawer1"}, {})  # no such joint
    bad = tmp_path / "bad.yaml"
    bad.write_text('pull:\n  - when: {target.slide.mass: ">= 1"}\n    then: stuck\n')
    with pytest.raises(InputError, match=r"not <role>.<joint>.<property>"):
        load_rules(bad)
