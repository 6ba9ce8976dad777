"""The kitchen domain ties a lid to its container: `lid_of(k, c)` (latched `resting_on`).

scenarios/two_lids.cps adds distractor lids -- a mug with its own lid and a
small cap lying on the table.  Without `lid_of`, uncover_obj / cover_obj
accepted any lid and Fast Downward picked the cap (a shorter plan, no push),
whose grasp then missed even in the original world.
"""

from __future__ import annotations

import shutil

import pytest

from cpsdsl.lang import load
from cpsdsl.model import Fact
from cpsdsl.pddl.compile import compile_model, initial_facts
from cpsdsl.pddl.planner import plan
from conftest import ROOT, strict_domain, strict_problem

pytestmark = pytest.mark.integration

TWO_LIDS = ROOT / "scenarios" / "two_lids.cps"
OTHER_LIDS = ("cap", "mug_lid")
PLAN = [
    "push(cover, loc_a)", "uncover_obj(cup, cover, loc_a)", "shake(cup)", "prep_food(cup)",
    "put_on_burner(cup, burner)", "cover_obj(cup, cover, burner)", "cook(cup, burner)",
]


def init_atoms(problem: str) -> set[str]:
    return {line.strip() for line in problem.split("(:init")[1].split("(:goal")[0].splitlines() if line.strip()
            .startswith("(")}


@pytest.fixture(scope="module")
def model():
    return load(TWO_LIDS)


@pytest.mark.parametrize("world", ["original", "lighter"])
def test_fast_downward_uses_the_cups_own_cover(model, world):
    domain, problem = compile_model(model, None if world == "original" else world)
    steps = plan(domain, problem).steps
    assert [str(s) for s in steps] == PLAN
    lid_steps = [s for s in steps if s.name in ("uncover_obj", "cover_obj")]
    assert [(s.name, s.args[:2]) for s in lid_steps] == [("uncover_obj", ("cup", "cover")), ("cover_obj", ("cup", "cover"))]
    assert not any(lid in s.args for s in steps for lid in OTHER_LIDS)


def test_lid_of_is_observed_in_the_initial_state(model):
    for world in (None, "lighter"):
        _, problem = compile_model(model, world)
        atoms = init_atoms(problem)
        assert "(lid_of cover cup)" in atoms and "(lid_of mug_lid mug)" in atoms
        # the cap lies on the table: it belongs to no container; other lids are not tied to the cup
        assert not any(a.startswith("(lid_of cap") for a in atoms)
        assert {a for a in atoms if a.startswith("(lid_of")} == {"(lid_of cover cup)", "(lid_of mug_lid mug)"}
        assert {"(covered cup)", "(covered mug)", "(at cover loc_a)", "(reachable cap)"} <= atoms


def test_the_domain_requires_lid_of_in_uncover_and_cover(model):
    domain, _ = compile_model(model, None)
    uncover = domain.split("(:action uncover_obj")[1].split(":effect")[0]
    cover = domain.split("(:action cover_obj")[1].split(":effect")[0]
    assert "(lid_of ?k ?c)" in uncover and "(lid_of ?k ?c)" in cover
    assert "(lid_of ?k - lid ?c - container)" in domain


def test_an_init_fact_ties_a_lid_that_starts_elsewhere(tmp_path):
    """A cap lying on the table becomes usable as the mug's lid with `init lid_of(cap, mug)`."""
    shutil.copytree(ROOT / "domains", tmp_path / "domains")
    text = TWO_LIDS.read_text(encoding="utf-8").replace("goal cooking(cup)", "init lid_of(cap, mug)\ngoal cooking(cup)")
    (tmp_path / "s.cps").write_text(text, encoding="utf-8")
    m = load(tmp_path / "s.cps")
    assert Fact("lid_of", ("cap", "mug")) in initial_facts(m, None)
    assert Fact("lid_of", ("cap", "mug")) not in initial_facts(load(TWO_LIDS), None)
    domain, problem = compile_model(m, None)
    assert "(lid_of cap mug)" in init_atoms(problem)
    assert [str(s) for s in plan(domain, problem).steps] == PLAN  # still the cover for the cup


def test_pddl_package_accepts_the_compiled_two_lids(model, tmp_path):
    for world in (None, "lighter"):
        domain, problem = compile_model(model, world)
        (tmp_path / "domain.pddl").write_text(domain, encoding="utf-8")
        (tmp_path / "problem.pddl").write_text(problem, encoding="utf-8")
        d = strict_domain(tmp_path / "domain.pddl")
        p = strict_problem(tmp_path / "problem.pddl")
        assert d.name == p.domain_name == "kitchen"
        assert "lid_of" in {q.name for q in d.predicates}
        assert {o.name for o in p.objects} >= {"cup", "cover", "mug", "mug_lid", "cap", "burner"}
        assert len(p.init) == len(init_atoms(problem))


@pytest.mark.physics
def test_the_original_two_lids_world_is_solved_at_noe_zero(model, tmp_path):
    from cpsdsl.cps.agent import Options
    from cpsdsl.cps.run import run_scenario

    summary = run_scenario(model, None, Options(seed=0), tmp_path)
    assert summary["solved"] and summary["noe"] == 0 and summary["variant_executions"] == 0
    assert summary["failures"] == []
    problem = (tmp_path / "problem.pddl").read_text(encoding="utf-8")
    assert "(lid_of cover cup)" in init_atoms(problem)
