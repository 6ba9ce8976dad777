"""The Gymnasium environment (`cpsdsl.gym`): Gymnasium's own checker, registration, spaces
built from the controller specs, seeded determinism, and episodes whose outcome the world
decides -- on the real symbolic backend, and once in PyBullet physics."""

import subprocess
import sys
import warnings
from dataclasses import replace

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from cpsdsl.gym import ENV_ID, GOAL_REWARD, STEP_COST, CPSEnv
from cpsdsl.lang import load
from cpsdsl.model import Fact, Jitter, ParamSpec
from cpsdsl.pddl.planner import Step
from conftest import ROOT

pytestmark = pytest.mark.physics

HEAVY = str(ROOT / "scenarios/heavy_cover.cps")
RULES = str(ROOT / "scenarios/kitchen.rules.yaml")
PUSH = "push(cover, loc_a)"


def symbolic(**options) -> CPSEnv:
    return CPSEnv(HEAVY, backend="symbolic", rules=RULES, **options)


def checked(env) -> None:
    """Gymnasium's checker passes and warns about nothing."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env)
    assert [str(w.message) for w in caught] == []


@pytest.mark.parametrize("poses", [False, True])
def test_check_env_passes_through_gymnasium_make(poses):
    env = gymnasium.make(ENV_ID, scenario=HEAVY, backend="symbolic", rules=RULES, poses=poses)
    assert isinstance(env.unwrapped, CPSEnv) and env.spec.id == "cpsdsl/Scenario-v0"
    checked(env.unwrapped)
    env.close()


def test_make_with_the_module_prefix_imports_the_module():
    code = ("import gymnasium; env = gymnasium.make('cpsdsl.gym:cpsdsl/Scenario-v0', "
            f"scenario={HEAVY!r}, backend='symbolic'); print(type(env.unwrapped).__name__)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT)
    assert out.stdout.strip() == "CPSEnv"


def test_spaces_are_the_specs_and_the_ground_model():
    env = symbolic(poses=True)
    model = env.model
    assert env.ground_actions == (Step("push", ("cover", "loc_a")), Step("push", ("cup", "loc_a")),
                                  Step("uncover_obj", ("cup", "cover", "loc_a")), Step("shake", ("cover",)),
                                  Step("shake", ("cup",)), Step("prep_food", ("cup",)))
    assert env.action_space["action"].n == len(env.ground_actions)
    params = env.action_space["params"]
    assert set(params.keys()) == {a.name for a in model.actions if a.parameterisable} == {"push", "shake"}
    for name in params.keys():
        for spec in model.action(name).controller.params:
            box = params[name][spec.name]
            assert (box.low, box.high, box.shape) == (spec.lower, spec.upper, ())
    assert params["push"]["rate"].low == 1.0 and params["push"]["rate"].high == 150.0  # cm/s, as declared
    assert env.atoms[0] == Fact("at", ("cover", "loc_a")) and len(env.atoms) == len(set(env.atoms)) == 13
    assert env.observation_space["atoms"].n == len(env.atoms)
    assert env.entities == ("cover", "cup") and env.observation_space["poses"].shape == (2, 3)
    obs, info = env.reset(seed=0)
    assert {f for f, bit in zip(env.atoms, obs["atoms"]) if bit} == env.world.observe()
    assert obs["present"].tolist() == [1, 1] and info["unmet_goal"] == ["not at(cover, loc_a)"]
    flat = gymnasium.spaces.flatten(env.action_space, env.make_action(PUSH, orientation=180.0))  # for vector learners
    assert flat.shape == gymnasium.spaces.flatten_space(env.action_space).shape == (12,)
    assert env.step(gymnasium.spaces.unflatten(env.action_space, flat))[1] == GOAL_REWARD


def test_a_discrete_spec_is_a_discrete_space_of_its_choices():
    model = load(HEAVY)
    push = model.action("push")
    grip = ParamSpec("grip", "discrete", "soft", choices=("soft", "firm", "hard"))
    push = replace(push, controller=replace(push.controller, params=push.controller.params + (grip,)))
    env = CPSEnv(replace(model, actions=tuple(push if a.name == "push" else a for a in model.actions)),
                 backend="symbolic")
    assert env.action_space["params"]["push"]["grip"] == gymnasium.spaces.Discrete(3)
    action = env.make_action(PUSH, grip="hard")
    assert action["params"]["push"]["grip"] == 2
    env.reset(seed=0)
    assert env.step(action)[4]["settings"]["grip"] == "hard"


def test_the_original_world_is_solved_by_the_default_push():
    env = symbolic(original=True)
    env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.make_action(PUSH))
    assert (reward, terminated, truncated) == (GOAL_REWARD, True, False)
    assert info["ok"] and info["missing"] == [] and info["unmet_goal"] == [] and info["sim_s"] > 0
    assert obs["atoms"][env.atoms.index(Fact("at", ("cover", "loc_a")))] == 0


def test_under_the_heavier_novelty_the_rules_decide_and_a_steep_push_solves_it():
    env = symbolic(max_steps=2)  # the first novelty: heavier
    assert env.world_model.novelty == "heavier"
    env.reset(seed=0)
    _, reward, terminated, truncated, info = env.step(env.make_action(PUSH))  # rule: stuck
    assert (reward, terminated, truncated) == (STEP_COST, False, False)
    assert info["ok"] and info["missing"] == ["not at(cover, loc_a)"]  # the skill ran; the cover did not move
    assert env.step(env.make_action(PUSH))[2:4] == (False, True)  # truncated at max_steps
    env.reset(seed=0)
    _, reward, terminated, _, info = env.step(env.make_action(PUSH, orientation=180.0))  # from the robot's side
    assert (reward, terminated, info["episode_sim_s"]) == (GOAL_REWARD, True, info["sim_s"])
    bare = CPSEnv(HEAVY, backend="symbolic")  # without the rules, kinematics alone moves any mass
    bare.reset(seed=0)
    assert bare.step(bare.make_action(PUSH))[1] == GOAL_REWARD


def test_a_controller_failure_is_an_ordinary_step():
    env = symbolic(enforce_preconditions=False)  # the world decides: shake's preconditions are not checked
    env.reset(seed=0)
    _, reward, terminated, _, info = env.step(env.make_action("shake(cup)"))  # the cup is fixed to the table
    assert (reward, terminated, info["ok"]) == (STEP_COST, False, False) and "fixed in place" in info["message"]


def test_reset_with_a_seed_gives_the_same_episode():
    env = symbolic(poses=True)
    env.action_space.seed(5)
    actions = [env.action_space.sample() for _ in range(6)]

    def episode():
        out = [env.reset(seed=11)]
        for a in actions:
            out.append(env.step(a))
            if out[-1][2]:
                break
        return out

    first, second = episode(), episode()
    assert len(first) == len(second) > 1
    for a, b in zip(first, second):
        assert len(a) == len(b) and all(gymnasium.utils.env_checker.data_equivalence(x, y, exact=True)
                                        for x, y in zip(a, b))


def test_jitter_flows_from_the_seed():
    model = replace(load(HEAVY), jitter=(Jitter("cup", "x", 0.02),))
    env = CPSEnv(model, backend="symbolic", poses=True, jitter=True)
    a, b, c = (env.reset(seed=s)[0]["poses"] for s in (3, 3, 4))
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert abs(a[1][0] - 0.5) <= 0.02 and a[0][0] == a[1][0]  # the cover stands on the cup and follows it
    nominal = CPSEnv(model, backend="symbolic", poses=True)  # jitter off: always the scenario's layout
    assert nominal.reset(seed=3)[0]["poses"][1][0] == nominal.reset(seed=4)[0]["poses"][1][0] == np.float32(0.5)


def test_an_action_outside_the_space_is_refused_clearly():
    env = symbolic()
    env.reset(seed=0)
    good = env.make_action(PUSH)
    bad_rate = {**good, "params": {**good["params"], "push": {**good["params"]["push"], "rate": 200.0}}}
    with pytest.raises(ValueError, match=r"action\.params\.push\.rate = 200\.0 is not in Box\(1\.0, 150\.0"):
        env.step(bad_rate)
    with pytest.raises(ValueError, match=r"action\.action = 99 is not in Discrete\(6\)"):
        env.step({**good, "action": 99})
    with pytest.raises(ValueError, match=r"action must be a dict with keys \['action', 'params'\], not int"):
        env.step(0)
    keys = r"action\.params must be a dict with keys \['push', 'shake'\], not \['push'\]"
    with pytest.raises(ValueError, match=keys):
        env.step({**good, "params": {"push": good["params"]["push"]}})
    plain = {**good, "params": {**good["params"], "push": {"rate": 7, "orientation": 0.0, "movement_magnitude": 0.13}}}
    assert env.step(plain)[4]["settings"] == {"rate": 7.0, "orientation": 0.0, "movement_magnitude": 0.13}
    with pytest.raises(ValueError, match=r"'push\(cup, nowhere\)' is not a ground action"):
        env.make_action("push(cup, nowhere)")
    with pytest.raises(ValueError, match="push has no controller parameter speed"):
        env.make_action(PUSH, speed=3.0)
    with pytest.raises(ValueError, match=r"movement_magnitude = 0\.5 is not in Box"):
        env.make_action(PUSH, movement_magnitude=0.5)
    with pytest.raises(ValueError, match=r"rate is a number in \[1, 150\] cm/s, not 'fast'"):
        env.make_action(PUSH, rate="fast")


def test_bad_construction_is_refused_clearly():
    with pytest.raises(ValueError, match="no novelty `lighter` \\(it has: heavier\\)"):
        CPSEnv(HEAVY, novelty="lighter", backend="symbolic")
    with pytest.raises(ValueError, match="rules declare outcomes for the symbolic backend"):
        CPSEnv(HEAVY, rules=RULES, backend="pybullet")
    with pytest.raises(ValueError, match="unknown backend 'gazebo'"):
        CPSEnv(HEAVY, backend="gazebo")
    with pytest.raises(ValueError, match="needs the pybullet backend"):
        CPSEnv(HEAVY, backend="symbolic", render_mode="rgb_array")
    with pytest.raises(ValueError, match="renders only render_mode 'rgb_array'"):
        CPSEnv(HEAVY, backend="symbolic", render_mode="human")
    with pytest.raises(ValueError, match="no options"):
        symbolic().reset(options={"novelty": "heavier"})
    with pytest.raises(ValueError, match="declares no jitter"):
        symbolic(jitter=True)


def test_in_pybullet_the_checker_passes_and_physics_decides():
    env = gymnasium.make(ENV_ID, scenario=HEAVY, backend="pybullet", poses=True)
    checked(env.unwrapped)
    env.reset(seed=0)
    push = env.unwrapped.make_action
    assert env.step(push(PUSH))[1:3] == (STEP_COST, False)  # the 6 kg cover stalls the wrist (PHYSICS-NOTES 1)
    env.reset(seed=0)
    assert env.step(push(PUSH, orientation=180.0))[1:3] == (GOAL_REWARD, True)
    env.close()
    env.close()


def test_in_pybullet_a_frame_shows_what_the_step_changed():
    """rgb_array frames come from `cpsdsl render`'s fixed camera, and the pushed cover shows."""
    env = CPSEnv(HEAVY, backend="pybullet", original=True, render_mode="rgb_array")
    env.reset(seed=0)
    before = env.render()
    env.step(env.make_action(PUSH))
    after = env.render()
    env.close()
    assert before.shape == (240, 320, 3) and before.dtype == np.uint8
    assert np.abs(before.astype(int) - after.astype(int)).sum(axis=2).astype(bool).mean() > 0.001


# ---- Gymnasium's conventions (issue 27): masks, enforced preconditions, the spec, the episode's end ----

def test_the_action_mask_marks_the_applicable_actions_and_refused_ones_change_nothing():
    from cpsdsl.gym import INAPPLICABLE_COST

    env = symbolic()
    obs, info = env.reset(seed=0)
    mask = dict(zip(map(str, env.ground_actions), info["action_mask"]))
    assert mask[PUSH] == 1 and mask["uncover_obj(cup, cover, loc_a)"] == 0  # the cover is still on the cup
    assert info["action_mask"].dtype == np.int8 and env.action_masks().dtype == bool
    assert (env.action_masks() == info["action_mask"].astype(bool)).all()
    before = env.world.observe()
    obs2, reward, terminated, truncated, info2 = env.step(env.make_action("uncover_obj(cup, cover, loc_a)"))
    assert (reward, terminated, info2["applicable"], info2["sim_s"]) == (INAPPLICABLE_COST, False, False, 0.0)
    assert "not at(cover, loc_a)" in info2["message"] and env.world.observe() == before
    assert (obs2["atoms"] == obs["atoms"]).all()


def test_without_enforcement_the_world_alone_decides():
    env = symbolic(enforce_preconditions=False)
    env.reset(seed=0)
    _, reward, _, _, info = env.step(env.make_action("uncover_obj(cup, cover, loc_a)"))
    assert info["applicable"] is True and info["sim_s"] > 0
    with pytest.raises(ValueError, match="enforce_preconditions"):
        symbolic(enforce_preconditions="yes")


def test_the_registered_spec_bounds_an_episode_and_step_after_the_end_raises():
    from cpsdsl.gym import MAX_STEPS

    env = gymnasium.make(ENV_ID, scenario=HEAVY, backend="symbolic", rules=RULES)
    assert env.spec.max_episode_steps == MAX_STEPS
    env.reset(seed=0)
    *_, terminated, _, _ = env.step(env.unwrapped.make_action(PUSH, orientation=180.0))
    assert terminated
    with pytest.raises(RuntimeError, match="call reset"):
        env.step(env.unwrapped.make_action(PUSH))
    env.reset(seed=0)  # a new episode steps again
    short = symbolic(max_steps=1)
    short.reset(seed=0)
    *_, truncated, _ = short.step(short.make_action("shake(cover)"))
    assert truncated
    with pytest.raises(RuntimeError, match="call reset"):
        short.step(short.make_action(PUSH))


def test_a_closed_environment_says_so_and_closes_again_quietly():
    env = symbolic()
    env.reset(seed=0)
    env.close()
    env.close()  # again is allowed, as Gymnasium asks
    with pytest.raises(RuntimeError, match="the environment is closed"):
        env.reset(seed=0)
    with pytest.raises(RuntimeError, match="the environment is closed"):
        env.step(env.make_action(PUSH))


def test_a_bool_is_not_an_action_index():
    env = symbolic()
    with pytest.raises(ValueError, match="not a ground action"):
        env.make_action(True)


def test_the_q_learning_example_learns_the_far_side_push():
    sys.path.insert(0, str(ROOT / "examples"))
    try:
        import gym_q_learning as example
    finally:
        sys.path.pop(0)
    q, env, options = example.train(episodes=60, seed=0)
    solved, steps = example.greedy_rollout(q, env, options)
    assert solved and steps[-1].startswith(PUSH) and "'orientation': 180.0" in steps[-1]
    q2, *_ = example.train(episodes=60, seed=0)
    assert {k: v.tolist() for k, v in q.items()} == {k: v.tolist() for k, v in q2.items()}  # seeded
