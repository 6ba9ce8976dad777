"""Stop where nothing can work (issue 25): the informed strategy's `flat` part (`informed-no-flat` without it).

Where round 1 and the orthogonal array left every missing effect's margin where it was, the
incubation ends with that reason (a `search_end` record, the run's end); where margins moved, the
run is informed-no-flat's, record for record; where only two settings at once move
them, the array finds them.  The unit pieces are in tests/test_orthogonal_array.py.
"""

import pytest

from cpsdsl.cps import motion_search
from cpsdsl.cps.agent import Options
from cpsdsl.cps.replay import plan_clip
from cpsdsl.cps.run import run_scenario
from cpsdsl.lang import load
from cpsdsl.rundir import read_run
from cpsdsl.symbolic.rules import load_rules
from conftest import ROOT, records

pytestmark = pytest.mark.physics


def run(name: str, rules: str, strategy: str, out) -> dict:
    model = load(ROOT / "scenarios" / f"{name}.cps")
    return run_scenario(model, model.default_novelty(), Options(strategy=strategy), out, backend="symbolic",
                        world_options={"rules": load_rules(ROOT / "scenarios" / f"{rules}.rules.yaml")})


def test_the_array_finds_a_window_no_single_parameter_reaches(tmp_path):
    """wedged_cover's rule moves the cover only under a push both steep and long: round 1 leaves
    its margin flat, and the orthogonal array, setting every parameter at once, hits the window
    (120°, 0.2033 m), so the run is solved in fewer variants than informed-no-flat's joint search takes."""
    found = run("wedged_cover", "wedged_cover", "informed", tmp_path / "flat")
    searched = run("wedged_cover", "wedged_cover", "informed-no-flat", tmp_path / "searched")
    assert found["solved"] and searched["solved"] and found["noe"] == searched["noe"] == 1
    (accepted,) = [r for r in records(tmp_path / "flat", "variant") if r["verdict"] == "accepted"]
    assert accepted["aep"].endswith("#array") and accepted["value"][1:] == [120.0, 0.203333]
    (winner,) = found["success_actions"]  # `cpsdsl replay --variant` finds where the array's variant ran
    (step,) = plan_clip(read_run(tmp_path / "flat"), variant=winner).steps
    assert [step.settings[p] for p in accepted["param"]] == accepted["value"]
    assert not [r for r in records(tmp_path / "flat", "search_end") if r["reason"].startswith("margins flat")]
    assert found["variant_executions"] < searched["variant_executions"] / 4


def test_flat_margins_end_the_incubation_and_the_motion_stage_with_the_reason(tmp_path):
    """anchored_crate: nothing moves the crate.  Round 1 and the array leave its margin where it was,
    so the finer passes and the joint search are skipped, and the motion stage ends after one
    generation that moves nothing either; informed-no-flat searches on for ten times as long."""
    stopped = run("anchored_crate", "crates", "informed", tmp_path / "flat")
    ends = [r for r in records(tmp_path / "flat", "search_end") if r["reason"].startswith("margins flat")]
    (end,) = [r for r in ends if "finer passes and joint searches skipped" in r["reason"]]
    searches = {r["aep"] for r in records(tmp_path / "flat", "aep") if r["mode"] == "motion"}
    motions = [r for r in ends if "rollouts moved no missing effect" in r["reason"]]
    assert searches and {r["aep"] for r in motions} == searches
    assert all(r["tried"] == motion_search.MOTION_POPSIZE for r in motions)
    assert not any("#" in r["aep"] and "#array" not in r["aep"] and "#probe" not in r["aep"]
                   for r in records(tmp_path / "flat", "variant"))  # no finer pass
    assert not stopped["solved"] and stopped["end"].startswith(f"no candidates left to explore (incubation 1: {end['reason']}")
    assert stopped["variant_executions"] <= 40


def test_where_margins_move_the_run_is_the_one_without_the_stop(tmp_path):
    """heavy_tenth_push: a push moves the cover, so its margin moves, nothing stops early and no
    array runs: the trace is informed-no-flat's, byte for byte."""
    run("heavy_tenth_push", "kitchen", "informed", tmp_path / "flat")
    run("heavy_tenth_push", "kitchen", "informed-no-flat", tmp_path / "searched")
    assert (tmp_path / "flat" / "trace.jsonl").read_bytes() == (tmp_path / "searched" / "trace.jsonl").read_bytes()
    assert not [r for r in records(tmp_path / "flat", "search_end") if r["reason"].startswith("margins flat")]


def test_ordering_by_margin_progress_saves_variants_on_narrow_window(tmp_path):
    """informed-ordered (an addition, not on): the finer passes take the magnitude, whose values came
    closest to taking the cover off, before the other parameters (docs/results.md: 36 variants
    against 39-42 over seeds 0-2, and nothing saved on six other worlds)."""
    ordered = run("narrow_window", "narrow_window", "informed-ordered", tmp_path / "ordered")
    plain = run("narrow_window", "narrow_window", "informed", tmp_path / "plain")
    assert ordered["solved"] and plain["solved"] and ordered["noe"] == plain["noe"] == 1
    assert ordered["variant_executions"] < plain["variant_executions"]
