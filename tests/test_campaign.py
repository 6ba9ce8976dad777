"""A campaign's knowledge keeps growing (issue 22): a lesson a later world contradicts is revised,
the generalisation to an entity never seen is kept, and a world where the default works again
costs nothing (symbolic backend, the kitchen rules, seed 0).

The campaign: mixed_covers (the wide cover resists: `learned_wide`), look_alike_covers (a heavy
twin as narrow as the light cover, on the same side as the wide one: the one feature left is
where they stood, `learned_left`), mirrored_covers (the wide cover on the other side: the place
is contradicted, width comes back with the twin listed by name), new_wide_cover (a wider lid
never seen), then new_wide_cover's and mixed_covers' original worlds (every cover light)."""

from __future__ import annotations

import json

import pytest

from cpsdsl.cli import main
from cpsdsl.cps.agent import Options
from cpsdsl.cps.run import run_scenario
from cpsdsl.lang import load
from cpsdsl.symbolic.rules import load_rules
from conftest import ROOT, records

pytestmark = pytest.mark.integration

STEPS = ("mixed_covers", "look_alike_covers", "mirrored_covers", "new_wide_cover", "new_wide_cover@original",
         "mixed_covers@original")


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    out = tmp_path_factory.mktemp("campaign") / "camp"
    code = main(["campaign", *(f"scenarios/{s.split('@')[0]}.cps" + ("@" + s.split("@")[1] if "@" in s else "")
                               for s in STEPS),
                 "--backend", "symbolic", "--rules", "scenarios/kitchen.rules.yaml", "--out", str(out)])
    assert code == 0
    return out, json.loads((out / "campaign.json").read_text())["steps"]


def test_a_contradicted_lesson_is_revised_not_stacked(campaign):
    out, rows = campaign
    assert [r["knowledge"] for r in rows] == [None, *(r["run_dir"] for r in rows[:-1])]
    assert "push: not learned_wide(o)" in rows[0]["lessons"]
    assert [x for x in rows[1]["lessons"] if x.startswith("push:")] == ["push: not learned_left(o)"]
    revised = [x for x in rows[2]["lessons"] if x.startswith("push:")]
    assert revised == ["push: not learned_wide_or_resists_push(o)"]  # one lesson, the place gone
    third = out / rows[2]["run_dir"]
    assert "predicate learned_wide_or_resists_push(o: item) := size_x(o) >= 0.11" in (third / "learned.cpsd").read_text()
    assert "learned_left" not in (third / "domain.learned.pddl").read_text()
    facts = json.loads((third / "lessons.json").read_text())["facts"]
    assert facts == {"learned_wide_or_resists_push": [["heavy_twin"]]}  # the exception nothing perceivable explains


def test_forward_transfer_the_kind_is_recognised_on_a_lid_never_seen(campaign, tmp_path):
    out, rows = campaign
    alone = run_scenario(load(ROOT / "scenarios" / "new_wide_cover.cps"), "heavier", Options(seed=0), tmp_path / "alone",
                         backend="symbolic", world_options={"rules": load_rules(ROOT / "scenarios" / "kitchen.rules.yaml")})
    assert alone["noe"] > 0 and rows[3]["noe"] == 0 and rows[3]["solved"]
    plan = records(out / rows[3]["run_dir"], "episode")[0]["plan"]
    assert "push(cap, loc_b)" in plan and not any(s.startswith("push(tray_lid") for s in plan)


def test_negative_transfer_where_the_default_works_it_is_kept(campaign):
    out, rows = campaign
    for row, light in ((rows[4], "cap, loc_b"), (rows[5], "cover, loc_b")):
        assert row["solved"] and row["noe"] == 0
        plan = records(out / row["run_dir"], "episode")
        assert len(plan) == 1 and f"push({light})" in plan[0]["plan"]  # no discovery where the parent works


def test_the_same_campaign_writes_the_same_bytes(campaign, tmp_path):
    out, rows = campaign
    again = tmp_path / "again"
    assert main(["campaign", *(f"scenarios/{s}.cps" for s in STEPS[:3]), "--backend", "symbolic",
                 "--rules", "scenarios/kitchen.rules.yaml", "--out", str(again)]) == 0
    for f in ("domain.learned.pddl", "problem.learned.pddl", "learned.cpsd", "lessons.json", "controllers.yaml"):
        assert (again / rows[2]["run_dir"] / f).read_bytes() == (out / rows[2]["run_dir"] / f).read_bytes(), f
