"""The symbolic backend: the World contract without PyBullet, its kinematics and
declared rules, and the agent's loop on it in well under a second per run.

The agent tests mirror the real-physics ones (test_cps_rules, test_cps_agent):
the same scenarios, with the outcomes physics decides there declared as rules
(scenarios/kitchen.rules.yaml, after PHYSICS-NOTES).  Every run directory they leave
is strictly parsed, validated and planned by tests/conftest.py.
"""

import json
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import pytest

from cpsdsl.cps.agent import Options
from cpsdsl.cps.run import run_scenario
from cpsdsl.diagnostics import InputError
from cpsdsl.ground import WorldDiverged
from cpsdsl.lang import load
from cpsdsl.model import Fact
from cpsdsl.symbolic.rules import Condition, Rule, load_rules
from cpsdsl.symbolic.world import SymbolicWorld
from cpsdsl.world import open_world
from conftest import ROOT, records

pytestmark = pytest.mark.physics

RULES = load_rules(ROOT / "scenarios/kitchen.rules.yaml")  # PHYSICS-NOTES, facts 1 and 2


def scenario(name: str):
    return load(ROOT / "scenarios" / f"{name}.cps")


def world(name: str, novelty: str | None = None, rules=()) -> SymbolicWorld:
    return open_world("symbolic", scenario(name).world(novelty), rules=rules)


def run(name: str, out: Path, novelty: str | None = None, rules=(), **opts) -> dict:
    model = scenario(name)
    return run_scenario(model, novelty or model.novelties[0].name, Options(**opts), out, backend="symbolic",
                        world_options={"rules": rules})


# ---- the World contract ---------------------------------------------------------------------------

def test_time_zero_observation_is_the_layout():
    w = world("burner")
    atoms = w.observe()
    assert Fact("covered", ("cup",)) in atoms and Fact("at", ("cup", "loc_a")) in atoms
    assert Fact("lid_of", ("cover", "cup")) in atoms and Fact("pressed", ("r_btn",)) not in atoms
    assert w.objects()["cover"] == "lid" and w.objects()["loc_a"] == "location"


def test_restore_is_exact_reset_starts_an_episode_and_the_clock_never_rewinds():
    model = scenario("burner")
    w = world("burner", "needs_button")
    zero = w.observe()
    token = w.save()
    push = model.action("push")
    result = w.execute(push, ("r_btn", "loc_e"), {"orientation": 90.0})
    assert result.ok and result.sim_s > 0
    pressed = w.observe()
    assert Fact("pressed", ("r_btn",)) in pressed and Fact("powered", ("burner",)) in pressed  # latched
    assert w.snapshot().joints[("r_btn", "plunger")] == 0.0  # the spring brought it back
    t = w.sim_time
    w.restore(token)
    assert w.observe() == zero and w.sim_time == t
    w.execute(push, ("r_btn", "loc_e"), {"orientation": 90.0})
    assert w.observe() == pressed  # the same action from the same state: the same atoms
    w.reset()
    assert w.observe() == zero
    w.discard(token)
    w.close()


def test_a_horizontal_push_slides_the_cover_off_the_cup_onto_the_table():
    w = world("heavy_cover")
    w.execute(scenario("heavy_cover").action("push"), ("cover", "loc_a"), {})
    snap = w.snapshot()
    assert ("cover", "table") in snap.supports
    assert snap.bodies["cover"].pos[0] == pytest.approx(0.50 + 0.13)
    assert snap.bodies["cover"].lo[2] == pytest.approx(snap.table_top)
    assert Fact("at", ("cover", "loc_a")) not in w.observe()


def test_declared_rules_decide_what_physics_would():
    model = scenario("heavy_cover")
    push = model.action("push")
    heavy = world("heavy_cover", "heavier", RULES)
    heavy.execute(push, ("cover", "loc_a"), {})
    assert Fact("covered", ("cup",)) in heavy.observe()  # stuck
    heavy.execute(push, ("cover", "loc_a"), {"orientation": 180.0})
    assert Fact("covered", ("cup",)) not in heavy.observe()  # toward the robot: off the cup
    original = world("heavy_cover", None, RULES)  # the same rules: 0.5 kg is not heavy
    original.execute(push, ("cover", "loc_a"), {})
    assert Fact("covered", ("cup",)) not in original.observe()
    light = world("light_cover", "lighter", RULES)
    light.execute(push, ("cover", "loc_a"), {})
    snap = light.snapshot()
    assert ("cover", "floor") in snap.supports and Fact("reachable", ("cover",)) not in light.observe()


def test_a_fail_rule_is_a_controller_failure_and_out_of_reach_is_one_too():
    model = scenario("burner")
    slippery = (Rule("shake", (Condition("target.type", "==", "container"), Condition("rate", "<", 0.5)), "fail"),)
    w = world("burner", None, slippery)
    uncover = model.action("uncover_obj")
    assert w.execute(uncover, ("cup", "cover", "loc_a"), {}).ok
    result = w.execute(model.action("shake"), ("cup",), {})
    assert not result.ok and "declared rule" in result.message
    assert w.execute(model.action("shake"), ("cup",), {"rate": 80.0}).ok
    assert Fact("shaken", ("cup",)) in w.observe()
    original = scenario("heavy_cover").world(None)
    far = open_world("symbolic", replace(original, robot=replace(original.robot, x=-0.4)))  # the cup is 0.9 m away
    result = far.execute(scenario("heavy_cover").action("push"), ("cover", "loc_a"), {})
    assert not result.ok and "out of reach" in result.message


def test_uncover_and_pick_place_restack_bodies():
    model = scenario("burner")
    w = world("burner")
    assert w.execute(model.action("uncover_obj"), ("cup", "cover", "loc_a"), {}).ok
    snap = w.snapshot()
    assert ("cover", "table") in snap.supports and Fact("covered", ("cup",)) not in w.observe()
    assert w.execute(model.action("put_on_burner"), ("cup", "burner"), {}).ok
    assert w.execute(model.action("cover_obj"), ("cup", "cover", "burner"), {}).ok
    atoms = w.observe()
    assert Fact("on_burner", ("cup", "burner")) in atoms and Fact("covered", ("cup",)) in atoms


def test_rules_files_are_checked_with_the_file_and_the_rule_named(tmp_path):
    bad = {
        "not_a_skill:\n  - then: stuck\n": "not a skill",
        "push:\n  - when: {target.weight: '< 3'}\n    then: stuck\n": "target.weight",
        "push:\n  - when: {rate: '< 3 furlongs'}\n    then: stuck\n": "unknown unit",
        "push:\n  - when: {rate: '< 3'}\n    then: explode\n": "unknown outcome",
        "push:\n  - when: {target.type: '< lid'}\n    then: stuck\n": "use == or !=",
        "push: [1, 2]\n": "rule 1",
        "[unclosed\n": "not a rules file",
        "push:\n  - when: {target.mass: [\">= 3\", x]}\n    then: stuck\n": "is a number",
        "push:\n  - when: {target.type: 3}\n    then: stuck\n": "not a number",
        "push:\n  - when: {target.name: true}\n    then: stuck\n": "only `static`",
    }
    for text, words in bad.items():
        path = tmp_path / "r.yaml"
        path.write_text(text)
        with pytest.raises(InputError) as e:
            load_rules(path)
        assert str(path) in str(e.value) and words in str(e.value), (text, str(e.value))
    proc = subprocess.run([sys.executable, "-m", "cpsdsl", "run", str(ROOT / "scenarios/heavy_cover.cps"),
                           "--rules", str(ROOT / "scenarios/kitchen.rules.yaml"), "--out", str(tmp_path / "r")],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and "--backend symbolic" in proc.stderr and "Traceback" not in proc.stderr


BOMB = "a: &a ['< 1', '< 1', '< 1', '< 1', '< 1', '< 1', '< 1', '< 1', '< 1']\n" + "".join(
    f"{c}: &{c} [{', '.join(['*' + p] * 9)}]\n" for p, c in zip("abcdefgh", "bcdefghi"))  # 9^9 strings expanded


@pytest.mark.parametrize("text, words", [
    (BOMB + "push:\n  - when: {rate: *i}\n    then: stuck\n", "aliases are not allowed"),
    ("push: " + "[" * 10_000 + "]" * 10_000 + "\n", "nested too deeply"),
    ("push:\n  - then: " + "{a: " * 10_000 + "1" + "}" * 10_000 + "\n", "nested too deeply"),
    ("push:\n  - when: {target.mass: '>= 3'}\n    then: [stuck]\n", "rule 1: unknown outcome ['stuck']"),
    ("push:\n  - then: {stuck: 1}\n", "rule 1: unknown outcome"),
    ("push:\n  - then: 3\n", "rule 1: unknown outcome 3"),
    ("push:\n  - then: travel\n    factor: [2]\n", "rule 1: factor must be a number in [0, 100]"),
    ("push:\n  - when: {3: '< 2'}\n    then: stuck\n", "`when` maps a subject to a condition"),
    ("push:\n  - when: []\n    then: stuck\n", "`when` maps a subject to a condition"),
    ("push:\n  - when: {rate: null}\n    then: stuck\n", "`rate: None`: a condition is a string"),
    ("push:\n  - when: {rate: {lt: 3}}\n    then: stuck\n", "a condition is a string"),
    ("push:\n  - when: {rate: [['< 3']]}\n    then: stuck\n", "a condition is a string"),
    ("push:\n  - when: {rate: []}\n    then: stuck\n", "expected a condition or a list of conditions"),
    ("push:\n  - when: {rate: .inf}\n    then: stuck\n", "not a finite number"),
    ("push:\n  - when: {rate: '< 1e999'}\n    then: stuck\n", "not a finite number"),
    ("push:\n  - when: {rate: '< 3 kg'}\n    then: stuck\n", "`kg` measures mass, but rate is a speed (units: m/s"),
    ("push:\n  - when: {orientation: '< 3 cm'}\n    then: stuck\n", "`cm` measures length, but orientation is an angle"),
    ("push:\n  - when: {target.mass: '< 3 cm/s'}\n    then: stuck\n", "`cm/s` measures speed, but target.mass is a mass"),
    ("push:\n  - when: {target.friction: '< 0.1 kg'}\n    then: stuck\n", "target.friction is a plain number (no unit)"),
    ("push:\n  - when: {rate: '== fast'}\n    then: stuck\n", "rate is a speed, a number"),
    ("push:\n  - when: {movement_magnitude: '!= far'}\n    then: stuck\n", "movement_magnitude is a length, a number"),
    ("shake:\n  - when: {rate: [\"< 3 cm/s\", nan]}\n    then: fail\n", "rate is a speed, a number"),
])
def test_a_rules_file_that_is_no_rules_table_is_refused_naming_the_file_and_the_rule(tmp_path, text, words):
    path = tmp_path / "r.yaml"
    path.write_text(text)
    with pytest.raises(InputError) as e:
        load_rules(path)
    assert str(e.value).startswith(f"{path}: ") and words in str(e.value), str(e.value)
    assert len(str(e.value)) < 400  # one line, whatever the file holds


def test_units_of_the_right_dimension_are_converted_and_an_empty_when_always_matches(tmp_path):
    path = tmp_path / "r.yaml"
    path.write_text("push:\n  - when: {rate: '< 50 cm/s', orientation: '>= 90 deg', target.mass: '>= 3 kg',\n"
                    "           target.friction: '< 0.5', movement_magnitude: [.1, '!= 20 cm']}\n    then: stuck\n"
                    "  - when:\n    then: travel\n    factor: 100\n")
    first, second = load_rules(path)
    values = {c.subject: c.value for c in first.when}
    assert values["rate"] == pytest.approx(0.5) and values["orientation"] == pytest.approx(3.141592653589793 / 2)
    assert values["target.mass"] == 3.0 and values["target.friction"] == 0.5
    assert [c.value for c in first.when if c.subject == "movement_magnitude"] == [0.1, pytest.approx(0.2)]
    assert second.when == () and second.then == "travel" and second.factor == 100.0


def test_the_knowledge_loader_shares_the_rules_loader_refusing_aliases_and_deep_nesting(tmp_path):
    import cpsdsl.rundir.read as run_module
    from cpsdsl.rundir.read import read_controllers
    from cpsdsl.yamlin import SafeNoAliasLoader

    assert not [v for v in vars(run_module).values()
                if isinstance(v, type) and issubclass(v, SafeNoAliasLoader.__mro__[1])]  # no loader of its own
    for text, words in ((BOMB + "controllers: {push: {settings: *i}}\n", "aliases are not allowed"),
                        ("controllers: " + "[" * 10_000 + "]" * 10_000 + "\n", "nested too deeply")):
        path = tmp_path / "controllers.yaml"
        path.write_text(text)
        with pytest.raises(InputError) as e:
            read_controllers(path)
        assert str(e.value).startswith(f"{path}: not a controllers file") and words in str(e.value), str(e.value)


def test_a_body_flung_out_of_the_workspace_fails_the_action_and_the_run_ends_unsolved(tmp_path):
    fling = (Rule("push", (), "travel", 100.0),)  # the default push (0.135 m along x) carries the cover 13.5 m
    model = scenario("heavy_cover")
    w = world("heavy_cover", None, fling)
    token = w.save()
    result = w.execute(model.action("push"), ("cover", "loc_a"), {})
    assert not result.ok and "simulation diverged: cover is at (13.5" in result.message and result.sim_s > 0
    with pytest.raises(WorldDiverged):
        w.observe()  # as a diverged PyBullet world: nothing observed can be trusted
    w.restore(token)
    assert Fact("covered", ("cup",)) in w.observe()
    s = run("heavy_cover", tmp_path / "run", rules=fling, max_episodes=3)
    assert not s["solved"] and s["end"] == "episode budget (3) spent"
    actions = [r for r in records(tmp_path / "run", "action") if "diverged" in r.get("message", "")]
    assert [r["episode"] for r in actions] == [1, 2, 3]  # each episode's push diverged: never counted as solved
    path = tmp_path / "fling.yaml"
    path.write_text("push:\n  - then: travel\n    factor: 100\n")
    proc = subprocess.run([sys.executable, "-m", "cpsdsl", "run", str(ROOT / "scenarios/heavy_cover.cps"),
                           "--backend", "symbolic", "--rules", str(path), "--max-episodes", "2", "--json",
                           "--out", str(tmp_path / "cli")], capture_output=True, text=True)
    assert proc.returncode == 1 and not json.loads(proc.stdout)["solved"], proc.stderr


# ---- the agent's loop, in milliseconds per episode ------------------------------------------------

def test_heavy_cover_is_solved_by_focused_babbling(tmp_path):
    s = run("heavy_cover", tmp_path, rules=RULES)
    assert s["solved"] and s["noe"] >= 1 and s["failures"][0] == "push"
    learned = records(tmp_path, "learned")
    assert learned and all(r["mode"] == "focused" for r in learned)
    assert any(r["settings"]["orientation"] > 90 for r in learned if r["action"] in s["success_actions"])


def test_burner_needs_defocused_babbling_and_teaches_cook_a_precondition(tmp_path):
    s = run("burner", tmp_path)
    assert s["solved"]
    found = [r for r in records(tmp_path, "learned") if r["action"] in s["success_actions"]]
    assert found and all(r["mode"] == "defocused" for r in found)
    assert any("r_btn" in r["action"] for r in found)  # the right button, not l_btn
    revised = records(tmp_path, "revised")
    assert [(r["action"], r["precondition"]) for r in revised] == [("cook", "powered(h)")]
    assert "(powered ?h)" in (tmp_path / "domain.learned.pddl").read_text()


def test_two_novelties_are_two_incubations_each_resolved_with_its_own_lesson(tmp_path):
    s = run("two_novelties", tmp_path, rules=RULES)
    assert s["solved"]
    incubations = [r for r in records(tmp_path, "incubation") if not r["resumed"]]
    assert [r["action"] for r in incubations][:2] == ["cover_obj", "cook"]  # as in physics: the fix exposes cook
    learned = {r["action"]: r for r in records(tmp_path, "learned")}
    by = {learned[a]["incubation"]: learned[a] for a in s["success_actions"]}
    assert by[1]["action"].startswith("push_") and by[2]["mode"] == "defocused"
    assert {r["incubation"] for r in records(tmp_path, "resolved")} == {1, 2}
    assert [r["action"] for r in records(tmp_path, "revised")] == ["cook"]


def test_an_unsolvable_world_ends_with_no_candidates_and_a_valid_run_directory(tmp_path):
    s = run("dead_burner", tmp_path)
    assert not s["solved"] and s["end"] == "no candidates left to explore"
    assert (tmp_path / "domain.learned.pddl").is_file()


def test_the_same_seed_gives_the_same_trace_and_byte_identical_learned_pddl(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    run("two_novelties", a, rules=RULES, seed=3)
    run("two_novelties", b, rules=RULES, seed=3)
    for name in ("domain.learned.pddl", "controllers.yaml"):
        assert (a / name).read_bytes() == (b / name).read_bytes()
    strip = [{k: v for k, v in r.items() if "wall" not in k} for r in records(a, "variant")]
    assert strip == [{k: v for k, v in r.items() if "wall" not in k} for r in records(b, "variant")]


def test_the_symbolic_backend_never_loads_pybullet(tmp_path):
    code = ("import sys\nfrom cpsdsl.cli import main\n"
            f"rc = main(['run', {str(ROOT / 'scenarios/heavy_cover.cps')!r}, '--backend', 'symbolic', '--json', "
            f"'--out', {str(tmp_path / 'r')!r}])\n"
            "assert not [m for m in sys.modules if 'pybullet' in m], 'pybullet loaded'\nsys.exit(rc)")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["solved"]
