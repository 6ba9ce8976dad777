"""What the one knowledge writer invents from what the robot perceives (issue 22, cps/lessons.py).

The separators on their own, on cases written out (every feature kind, the conjunction, the
state guard, the kind with its exceptions, the control where nothing may be invented), then
runs of the worlds written for each kind (symbolic): the predicate in learned.cpsd that the
scenario language's checker accepts and `use` loads, its facts in problem.learned.pddl, and the
learned domain planned right without costs."""

from __future__ import annotations

import json
import shutil

import pytest

import cpsdsl
from cpsdsl.cps.kb import KnowledgeBase
from cpsdsl.cps.lessons import Case, context, separator
from cpsdsl.cps.run import run_scenario
from cpsdsl.cps.agent import Options
from cpsdsl.diagnostics import InputError
from cpsdsl.lang import load
from cpsdsl.model import GAnd, GCompare, GRel, Str, Var
from cpsdsl.pddl.dialect import strips_domain, strips_problem
from cpsdsl.pddl.planner import resolve
from cpsdsl.pddl.read import read_file
from cpsdsl.symbolic.rules import load_rules
from conftest import ROOT, records

pytestmark = pytest.mark.unit

KITCHEN = load_rules(ROOT / "scenarios" / "kitchen.rules.yaml")
BOX = {"size_x": 0.09, "size_y": 0.07, "size_z": 0.02, "shape": "box", "color": "green", "height": 0.09,
       "position_x": 0.5, "position_y": -0.13}


def case(entity, ok, **seen):
    return Case((entity,), frozenset(), (tuple(sorted({**BOX, **seen}.items())),), ok)


@pytest.fixture(scope="module")
def kb():
    return KnowledgeBase.from_model(load(ROOT / "scenarios" / "mixed_covers.cps"))


def sep(kb, failed, worked):
    found = separator(kb["push"], [0], failed, worked)
    return None if found is None else found[1:]


def test_one_threshold_on_a_size(kb):
    assert sep(kb, [case("wide", False, size_x=0.13)], [case("cover", True)]) == (
        GCompare("size_x", (Var("o"),), ">=", 0.11), "wide")


def test_one_equality_on_a_colour_or_a_shape_kind(kb):
    assert sep(kb, [case("red", False, color="red")], [case("cover", True)]) == (
        GRel("colored", (Var("o"), Str("red"))), "looks_red")
    assert sep(kb, [case("can", False, shape="cylinder")], [case("cover", True)]) == (
        GRel("shaped", (Var("o"), Str("cylinder"))), "cylinder")


def test_one_equality_on_a_type(kb):
    assert sep(kb, [case("cup", False, type="container")], [case("cover", True, type="lid")]) == (
        GRel("typed", (Var("o"), Str("container"))), "a_container")


def test_what_an_entity_is_comes_before_where_it_stands(kb):
    failed = [case("a", False, size_x=0.13, position_y=0.13), case("b", False, size_x=0.13, position_y=0.2)]
    assert sep(kb, failed, [case("cover", True)])[1] == "wide"


def test_a_conjunction_of_two_where_no_one_feature_separates(kb):
    failed = [case("heavy", False, size_x=0.13, color="red")]
    worked = [case("green", True, size_x=0.13), case("small", True, color="red")]
    assert sep(kb, failed, worked) == (GAnd((GCompare("size_x", (Var("o"),), ">=", 0.11),
                                             GRel("colored", (Var("o"), Str("red"))))), "wide_and_looks_red")


def test_a_place_separates_only_more_than_one_object_or_one_object_in_two_states(kb):
    one = [case("twin", False, position_y=0.13)]
    assert sep(kb, one, [case("cover", True)]) is None  # one object where it stood: a fact about it
    two = one + [case("other", False, position_y=0.2)]
    assert sep(kb, two, [case("cover", True)]) == (GCompare("position_y", (Var("o"),), ">=", 0.0), "left")
    joint = [case("drawer", False, **{"joint:slide": 0.2})]  # the same object, failed open and worked closed
    assert sep(kb, joint, [case("drawer", True, **{"joint:slide": 0.0})]) == (
        GCompare("joint", (Var("o"), Str("slide")), ">=", 0.1), "slide_high")


def test_values_closer_than_perception_resolves_separate_nothing(kb):
    """PyBullet's covers that failed stood 3 micrometres farther than the one that worked."""
    failed = [case("wide", False, position_x=0.500001), case("twin", False, position_x=0.5)]
    assert sep(kb, failed, [case("cover", True, position_x=0.499998)]) is None


def test_the_control_nothing_perceivable_separates_the_twins_so_a_fact_about_the_object(kb):
    lit, pred = context(kb, kb["push"], [case("twin", False, position_y=0.13)], [case("cover", True)])
    assert pred.grounding is None and pred.facts == {("twin",)} and lit.predicate == "learned_resists_push"


def test_a_kind_keeps_its_entities_and_lists_the_exception_by_name(kb):
    failed = [case("wide_cover", False, size_x=0.13, position_y=0.13), case("heavy_twin", False, position_y=0.13),
              case("wide_cover", False, size_x=0.13, position_y=-0.13)]
    worked = [case("cover", True), case("cover", True, position_y=0.13)]
    lit, pred = context(kb, kb["push"], failed, worked)
    assert (lit.predicate, pred.grounding, pred.facts) == (
        "learned_wide_or_resists_push", GCompare("size_x", (Var("o"),), ">=", 0.11), {("heavy_twin",)})


def go(name, out, novelty="heavier", knowledge=None, planner="fd:astar(lmcut())"):
    model = load(ROOT / "scenarios" / f"{name}.cps")
    return run_scenario(model, novelty, Options(seed=0, planner=planner), out, backend="symbolic",
                        world_options={"rules": KITCHEN}, knowledge=knowledge)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("invented")
    for name in ("painted_covers", "three_covers", "round_covers"):
        assert go(name, root / name)["solved"]
    return root


@pytest.mark.parametrize("name, line, fact", [
    ("painted_covers", "predicate learned_looks_red(o: item) := colored(o, red)", "(learned_looks_red red_cover)"),
    ("three_covers", "predicate learned_wide_and_looks_red(o: item) := size_x(o) >= 0.11 and colored(o, red)",
     "(learned_wide_and_looks_red heavy_lid)"),
    ("round_covers", "predicate learned_cylinder(o: item) := shaped(o, cylinder)", "(learned_cylinder round_cover)"),
])
def test_the_invented_predicate_is_written_in_the_language_and_as_pddl_facts(runs, name, line, fact):
    run = runs / name
    assert line in (run / "learned.cpsd").read_text().splitlines()
    problem = (run / "problem.learned.pddl").read_text()
    lids = {e.name for e in load(ROOT / "scenarios" / f"{name}.cps").entities if e.type == "lid"}
    holds = {line.split()[1].rstrip(")") for line in problem.splitlines() if line.strip().startswith(fact.split()[0] + " ")}
    assert fact in problem and holds & lids == {fact.split()[1].rstrip(")")}  # of the one lid only (a cup is round)
    assert "learned_resists" not in (run / "domain.learned.pddl").read_text()
    assert fact[1:].split()[0] in {p.name for p in cpsdsl.load(run / "learned.cpsd").predicates}


def test_a_scenario_uses_the_learned_module_and_the_checker_evaluates_it(runs, tmp_path):
    scenario = (ROOT / "scenarios" / "painted_covers.cps").read_text().replace("use kitchen", "use kitchen\nuse learned")
    scenario = scenario.replace("goal not at(red_cover, loc_a)", "goal learned_looks_red(red_cover) and not at(red_cover, loc_a)")
    (tmp_path / "uses.cps").write_text(scenario)
    model = load(tmp_path / "uses.cps", [str(runs / "painted_covers")])
    from cpsdsl.ground import Observer, nominal_snapshot

    atoms = Observer(model).observe(nominal_snapshot(model.world(None)))
    assert {f.args for f in atoms if f.predicate == "learned_looks_red"} == {("red_cover",)}


@pytest.mark.integration
@pytest.mark.parametrize("name", ["painted_covers", "three_covers", "round_covers"])
def test_lama_first_and_pyperplan_plan_the_discovery_only_where_the_parent_failed(runs, name, tmp_path):
    after = go(name, tmp_path / "after", knowledge=runs / name, planner="fd:lama-first")
    assert after["solved"] and after["noe"] == 0
    heavy = {"painted_covers": "red_cover", "three_covers": "heavy_lid", "round_covers": "round_cover"}[name]
    plan = [s.split("(") for s in records(tmp_path / "after", "episode")[0]["plan"]]
    assert {a for name, a in plan if a.startswith(f"{heavy},")} and all(
        (name == "push") != a.startswith(f"{heavy},") for name, a in plan), plan  # the discovery there alone
    pytest.importorskip("up_pyperplan")
    d, p = read_file(runs / name / "domain.learned.pddl"), read_file(runs / name / "problem.learned.pddl")
    steps = resolve("up:pyperplan").solve(strips_domain(d), strips_problem(p, d)).steps
    assert {s.name == "push" for s in steps if s.args[0] == heavy} == {False}
    assert {s.name for s in steps if s.args[0] != heavy} == {"push"}


def test_same_seed_same_bytes(runs, tmp_path):
    go("three_covers", tmp_path / "again")
    for f in ("domain.learned.pddl", "problem.learned.pddl", "learned.cpsd", "lessons.json", "controllers.yaml"):
        assert (tmp_path / "again" / f).read_bytes() == (runs / "three_covers" / f).read_bytes(), f


def test_a_context_is_read_back_on_a_case_by_what_was_seen_or_by_name(kb):
    """A discovery the search credited is sent where its parent fails only if it worked there."""
    from dataclasses import replace as copy

    from cpsdsl.cps.lessons import LearnedPredicate, _holds, _worked_in
    from cpsdsl.model import Literal

    push = kb["push"]
    wide = LearnedPredicate("learned_wide", (push.params[0],), GCompare("size_x", (Var("o"),), ">=", 0.11),
                            frozenset({("twin",)}))
    lit = Literal("learned_wide", ("o",))
    assert _holds(lit, wide, push, case("lid", True, size_x=0.13))
    assert not _holds(lit, wide, push, case("cap", True))
    assert _holds(lit, wide, push, case("twin", True))  # by name, as narrow as the cap
    assert _holds(Literal("learned_wide", ("o",), positive=False), wide, push, case("cap", True))
    red = LearnedPredicate("learned_looks_red", (push.params[0],), GRel("colored", (Var("o"), Str("red"))))
    assert _holds(Literal("learned_looks_red", ("o",)), red, push, case("lid", True, color="red"))
    mine = copy(kb, cases={"push": [case("cap", True)]})
    assert not _worked_in(mine, "push", lit, wide)
    mine.cases["push"].append(case("lid", True, size_x=0.15))
    assert _worked_in(mine, "push", lit, wide)
    assert _worked_in(copy(kb, cases={}), "push", lit, wide)  # no cases kept: knowledge from before, as it was


def test_a_relation_between_two_arguments_separates_where_neither_alone_does(kb):
    """Two crates by their walls failed, one on either side; two farther from a wall worked: no
    crate's own feature tells them, the distance between crate and wall (the second argument) does."""
    from cpsdsl.cps.lessons import between
    from cpsdsl.model import Param

    def pair(entity, ok, x, y, wall_y):
        looks = [{**BOX, "position_x": x, "position_y": y, "height": 0.025},
                 {**BOX, "size_x": 0.24, "position_x": 0.5, "position_y": wall_y, "height": 0.05}]
        return Case((entity, "wall"), frozenset(),
                    tuple(tuple(sorted({**f, **between(looks, i)}.items())) for i, f in enumerate(looks)), ok)

    slide = type("Slide", (), {"params": (Param("o", "item"), Param("w", "wall"), Param("from", "location"))})
    failed = [pair("a", False, 0.45, 0.25, 0.33), pair("b", False, 0.55, -0.25, -0.33)]
    worked = [pair("c", True, 0.5, 0.1, 0.33), pair("d", True, 0.5, -0.1, -0.33)]
    params, grounding, word = separator(slide, [0, 1], failed, worked)
    assert (grounding, word) == (GCompare("distance", (Var("o"), Var("w")), "<=", 0.1645), "close")
    assert [p.name for p in params] == ["o", "w"]
    crossed = [failed[0], pair("d", False, 0.5, -0.1, -0.33)]  # the control: one close, one far
    assert separator(slide, [0, 1], crossed, [failed[1], worked[0]]) is None


WALLS = load_rules(ROOT / "scenarios" / "walls.rules.yaml")


def walls(name, out, knowledge=None, planner="fd:astar(lmcut())"):
    model = load(ROOT / "scenarios" / f"{name}.cps")
    return run_scenario(model, model.novelties[0].name, Options(seed=0, planner=planner), out, backend="symbolic",
                        world_options={"rules": WALLS}, knowledge=knowledge)


@pytest.fixture(scope="module")
def wall_runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("walls")
    for name in ("crates_by_walls", "crates_by_walls_control"):
        assert walls(name, root / name)["solved"]
    return root


def test_the_relation_is_written_in_the_language_and_as_ground_facts_of_pairs(wall_runs):
    run = wall_runs / "crates_by_walls"
    line = "predicate learned_close(o: item, w: wall) := distance(o, w) <= 0.1645"
    assert line in (run / "learned.cpsd").read_text().splitlines()
    assert "learned_close" in {p.name for p in cpsdsl.load(run / "learned.cpsd", [str(ROOT / "scenarios")]).predicates}
    facts = {x.strip() for x in (run / "problem.learned.pddl").read_text().splitlines() if "(learned_" in x}
    assert facts == {"(learned_close crate_a wall_a)", "(learned_close crate_b wall_b)"}
    domain = (run / "domain.learned.pddl").read_text()
    assert "(learned_close ?o - item ?w - wall)" in domain and "(not (learned_close ?o ?w))" in domain


def test_the_control_where_nothing_between_them_tells_gets_facts_about_the_crates(wall_runs):
    run = wall_runs / "crates_by_walls_control"
    assert "distance(" not in (run / "learned.cpsd").read_text()
    facts = {x.strip() for x in (run / "problem.learned.pddl").read_text().splitlines() if "(learned_" in x}
    assert facts == {"(learned_resists_slide crate_a wall_a)", "(learned_resists_slide crate_d wall_b)"}


def test_a_case_that_does_not_fit_itself_is_refused_where_it_is_read():
    """A damaged lessons.json: a relation to an entity the case does not have, or fewer feature sets
    than entities, is refused as it is read (it reached the separator, an IndexError there)."""
    good = {"entities": ["crate_a", "wall_a"], "context": [], "ok": False, "features": [{"distance@1": 0.1}, {}]}
    assert Case.from_json(good).features[0] == (("distance@1", 0.1),)
    for bad in ({**good, "features": [{"distance@2": 0.1}, {}]}, {**good, "features": [{}, {"distance@1": 0.1}]},
                {**good, "features": [{"distance@1": 0.1}]}, {**good, "after": [{}]}):
        with pytest.raises(ValueError):
            Case.from_json(bad)


@pytest.mark.integration
def test_knowledge_whose_cases_do_not_fit_their_action_is_refused_naming_the_file(wall_runs, tmp_path):
    knowledge = tmp_path / "knowledge"
    shutil.copytree(wall_runs / "crates_by_walls", knowledge)
    d = json.loads((knowledge / "lessons.json").read_text())
    for cases in d["cases"].values():
        for c in cases:
            c["entities"], c["after"] = c["entities"][:1], c.get("after", [])[:1]
            c["features"] = [{k: v for k, v in c["features"][0].items() if not k.startswith("distance@")}]
    (knowledge / "lessons.json").write_text(json.dumps(d))
    with pytest.raises(InputError, match=r"lessons.json: a case of `slide\w*` on 1 entities; `slide\w*` takes 2"):
        walls("crate_newly_close", tmp_path / "run", knowledge=knowledge)


@pytest.mark.integration
def test_lama_first_slides_a_crate_newly_close_to_a_wall_with_the_discovery(wall_runs, tmp_path):
    """crate_newly_close: crate_c, moved close to a wall, rubs too.  The relation recognises the pair
    it never saw (facts about crate_a and crate_b alone cost 2 failed episodes here)."""
    after = walls("crate_newly_close", tmp_path / "after", knowledge=wall_runs / "crates_by_walls",
                  planner="fd:lama-first")
    assert after["solved"] and after["noe"] == 0
    plan = records(tmp_path / "after", "episode")[0]["plan"]
    assert {s.split("(")[1].split(",")[0] for s in plan if not s.startswith("slide(")} == {
        "crate_a", "crate_b", "crate_c"}, plan


def test_a_fluent_gets_the_effects_every_case_of_an_action_agrees_on():
    """A learned predicate over a joint's position is a state the plan changes: an action whose
    cases all made it true (false) gets an add (delete) effect, one whose cases disagree none,
    and the executor judges it on what was perceived after the action."""
    from cpsdsl.cps.lessons import LearnedPredicate, fluent, fluent_effects, fluent_facts
    from cpsdsl.model import Fact, Literal, Param

    kb = KnowledgeBase.from_model(load(ROOT / "scenarios" / "sagging_drawers.cps"))
    c = (Param("c", "cabinet"),)
    high = LearnedPredicate("learned_slide_high", c, GCompare("joint", (Var("c"), Str("slide")), ">=", 0.06))
    low = LearnedPredicate("learned_slide_low", c, GCompare("joint", (Var("c"), Str("slide")), "<=", 0.02))
    kb.learn_predicate(high)
    kb.learn_predicate(low)

    def drawer(name, before, after):
        return Case((name,), frozenset(), ((("joint:slide", before),),), True, ((("joint:slide", after),),))

    kb.cases = {"pull_out": [drawer("middle", 0.04, 0.10), drawer("left", 0.0, 0.10)],
                "look_in": [drawer("left", 0.0, 0.04), drawer("middle", 0.0, 0.08)]}  # 4 cm and 8 cm: they disagree
    assert fluent_effects(kb) == {"pull_out", "look_in"}
    assert set(kb["pull_out"].eff) >= {Literal("learned_slide_high", ("c",)), Literal("learned_slide_low", ("c",), False)}
    assert Literal("learned_slide_low", ("c",), False) in kb["look_in"].eff  # both left it more than 2 cm out
    assert not any(e.predicate == "learned_slide_high" for e in kb["look_in"].eff)
    assert fluent_facts(kb, kb["pull_out"], ("middle",), {"middle": {"joint:slide": 0.1}}) == {
        Fact("learned_slide_high", ("middle",))}
    assert fluent_facts(kb, kb["pull_out"], ("middle",), {"middle": {"joint:slide": 0.01}}) == {
        Fact("learned_slide_low", ("middle",))}
    assert not fluent(LearnedPredicate("learned_wide", c, GCompare("size_x", (Var("c"),), ">=", 0.11)))
    assert kb.without_lessons(kb["pull_out"]).eff == (Literal("emptied", ("c",)),)  # what a variant babbled from it starts with
