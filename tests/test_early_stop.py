"""Stop where nothing can work (issue 25): the `flat` part of the `informed-flat` strategy.

Where round 1 left every missing effect's margin where it was, over every parameter's whole
range, the incubation ends with that reason (a `search_end` record, the run's end); where margins
moved, the run is the informed strategy's own, record for record.
"""

import pytest

from cpsdsl.cps import incubate
from cpsdsl.cps.agent import Options
from cpsdsl.cps.informed import FLAT_TOL, flat
from cpsdsl.cps.run import run_scenario
from cpsdsl.lang import load
from cpsdsl.symbolic.rules import load_rules
from conftest import ROOT, records

pytestmark = pytest.mark.physics


def run(name: str, rules: str, strategy: str, out) -> dict:
    model = load(ROOT / "scenarios" / f"{name}.cps")
    return run_scenario(model, model.default_novelty(), Options(strategy=strategy), out, backend="symbolic",
                        world_options={"rules": load_rules(ROOT / "scenarios" / f"{rules}.rules.yaml")})


def test_flat_margins_end_the_incubation_with_the_reason(tmp_path):
    """wedged_cover's rule leaves the cover where it is under every push but a steep long one: no
    margin moves in round 1, so informed-flat stops there, saying so; informed searches the pairs
    on and finds the window (what the stop gives up, and why it is not on by default)."""
    stopped = run("wedged_cover", "wedged_cover", "informed-flat", tmp_path / "flat")
    searched = run("wedged_cover", "wedged_cover", "informed", tmp_path / "informed")
    (end,) = [r for r in records(tmp_path / "flat", "search_end") if r["reason"].startswith("margins flat")]
    assert end["aep"] == "push(cover, loc_a) missing not at(cover, loc_a)" and end["tried"] == stopped["variant_executions"]
    assert "not at(cover, loc_a) at -0.0500" in end["reason"]
    assert not stopped["solved"] and stopped["end"] == f"no candidates left to explore (incubation 1: {end['reason']})"
    assert searched["solved"] and stopped["variant_executions"] < searched["variant_executions"] / 4


def test_where_margins_move_the_run_is_the_informed_one(tmp_path):
    """heavy_tenth_push: a push moves the cover, so its margin moves and nothing stops early."""
    run("heavy_tenth_push", "kitchen", "informed-flat", tmp_path / "flat")
    run("heavy_tenth_push", "kitchen", "informed", tmp_path / "informed")
    assert (tmp_path / "flat" / "trace.jsonl").read_bytes() == (tmp_path / "informed" / "trace.jsonl").read_bytes()
    assert not [r for r in records(tmp_path / "flat", "search_end") if r["reason"].startswith("margins flat")]


def test_flat_reads_every_margin_of_every_variant():
    failure = incubate.Failure("push", ("cover", "loc_a"), ("not at(cover, loc_a)", "pressed(b)"))
    inc = incubate.Incubation(1, failure)
    out = lambda *m: (0.5, incubate.Outcome(True, frozenset(), margins=m), False)  # noqa: E731
    assert flat(inc) == ""  # nothing tried: nothing to say
    inc.tried[("push", ("cover", "loc_a"), ("rate",))] = [out(-0.05, None), out(-0.05 + FLAT_TOL / 2, None)]
    assert "not at(cover, loc_a) at -0.0500, pressed(b) (no margin)" in flat(inc)
    inc.tried[("push", ("cup", "loc_a"), ("rate",))] = [out(-0.05 + 2 * FLAT_TOL, None)]
    assert flat(inc) == ""  # one variant elsewhere moved it
