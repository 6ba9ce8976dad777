"""Issue 23, "a discovery judged by the whole rest of the plan" (informed's `rest` part).

scenarios/burner_behind.cps: the long push that takes a heavy cover off the cup lands it on
the burner, so the cup put there later rests on the cover; run again without the push, the
put works, so the later failure is blamed on the push (a `blame` record), and the push's
incubation resumes, taking only a new push whose look-ahead gets past the put.
scenarios/burner_aside.cps, the control: the same push is harmless and cook fails later for a
reason of its own (a burner that needs a button); the check runs and must not fire.  The runs
are symbolic (kitchen.rules.yaml declares the heavy cover's Fact 1; the landing is kinematics).
"""

from __future__ import annotations

import json

import pytest

from cpsdsl.cps.agent import Options
from cpsdsl.cps.run import run_scenario
from cpsdsl.lang import load
from cpsdsl.model import Fact
from cpsdsl.symbolic.rules import load_rules
from cpsdsl.world import open_world
from conftest import ROOT, records

pytestmark = pytest.mark.integration

RULES = load_rules(ROOT / "scenarios" / "kitchen.rules.yaml")
HARMFUL = "push_movement_magnitude_0_3"  # 0.3 m away from the robot: off the cup, onto the burner


def run(out, scenario: str, strategy: str = "informed", seed: int = 0) -> dict:
    model = load(ROOT / "scenarios" / f"{scenario}.cps")
    return run_scenario(model, model.default_novelty(), Options(seed=seed, strategy=strategy), out,
                        backend="symbolic", world_options={"rules": RULES})


def test_a_cup_placed_where_a_cover_lies_rests_on_the_cover():
    model = load(ROOT / "scenarios" / "burner_behind.cps")
    world = open_world("symbolic", model.world("heavy"), rules=RULES)
    assert world.execute(model.action("push"), ("cover", "loc_a"), {"movement_magnitude": 0.3}).ok
    assert ("cover", "burner") in world.snapshot().supports
    assert world.execute(model.action("put_on_burner"), ("cup", "burner"), {}).ok
    assert ("cup", "cover") in world.snapshot().supports
    assert Fact("on_burner", ("cup", "burner")) not in world.observe()


@pytest.mark.parametrize("seed", [0, 2])  # seeds whose first accepted push is the long one (IPS order)
def test_a_later_failure_is_blamed_on_the_discovery_that_caused_it_and_its_search_resumes(seed, tmp_path):
    summary = run(tmp_path / "rest", "burner_behind", seed=seed)
    (blame,) = records(tmp_path / "rest", "blame")
    assert blame["blamed"] and blame["discovery"] == HARMFUL and blame["step"] == 0 and blame["found_by"] == 1
    assert blame["failure"] == "put_on_burner(cup, burner) missing on_burner(cup, burner)"
    assert blame["reason"].endswith("put_on_burner(cup, burner) works")
    assert summary["solved"] and HARMFUL not in summary["success_actions"]
    fix = summary["success_actions"][0]
    ahead = [r for r in records(tmp_path / "rest", "look_ahead") if r["action"] == fix]
    assert ahead and ahead[0]["failed_at"] is None and ahead[0]["incubation"] == 1  # the push's own incubation
    assert summary["variant_executions"] <= 3  # the probes of the push: the fix is its next one


@pytest.mark.parametrize("seed", [0, 1])
def test_a_harmless_discovery_is_not_blamed_for_a_later_failure_of_its_own(seed, tmp_path):
    summary = run(tmp_path / "rest", "burner_aside", seed=seed)
    (blame,) = records(tmp_path / "rest", "blame")
    assert not blame["blamed"] and blame["reason"].endswith("cook(cup, burner) fails too")
    assert summary["solved"]
    run(tmp_path / "norest", "burner_aside", strategy="informed-no-rest", seed=seed)

    def trace(out):
        return [json.dumps({k: v for k, v in r.items() if "wall" not in k}, sort_keys=True)
                for r in records(out) if r["type"] != "blame"]

    assert trace(tmp_path / "rest") == trace(tmp_path / "norest")  # the check changed nothing else


def test_the_same_seed_gives_the_same_blame_and_the_same_learned_domain(tmp_path):
    for name in ("a", "b"):
        run(tmp_path / name, "burner_behind")
    assert records(tmp_path / "a", "blame") == records(tmp_path / "b", "blame")
    assert (tmp_path / "a" / "domain.learned.pddl").read_bytes() == (tmp_path / "b" / "domain.learned.pddl").read_bytes()
