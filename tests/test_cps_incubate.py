"""Algorithm 2 and 3 pieces on their own: IPS, variant grids, acceptance, lifting."""

from collections import Counter

import numpy as np
import pytest

from cpsdsl.cps import incubate
from cpsdsl.cps.executor import Change, judge
from cpsdsl.cps.kb import KAction, KnowledgeBase
from cpsdsl.provenance import Provenance
from cpsdsl.lang import load
from cpsdsl.model import Fact, Literal, Param, ParamSpec
from cpsdsl.pddl.planner import Step

pytestmark = pytest.mark.unit

BURNER = "scenarios/burner.cps"


def test_ips_order_is_a_permutation_biased_toward_the_failure():
    rng = np.random.default_rng(0)
    firsts = Counter()
    for _ in range(4000):
        order = incubate.ips_order(7, 3.0, rng)
        assert sorted(order) == list(range(7))
        firsts[order[0]] += 1
    freq = [firsts[i] for i in range(7)]
    assert freq == sorted(freq, reverse=True), freq  # the half-normal decreases away from a_f
    # P(first = 0) for floor(|N(0,3)|) truncated to 7 positions is about 0.27
    assert 0.22 < freq[0] / 4000 < 0.32


def test_prefix_order_covers_the_prefix_including_a_f():
    rng = np.random.default_rng(1)
    assert sorted(incubate.prefix_order(5, 3.0, rng)) == [0, 1, 2, 3, 4, 5]
    assert incubate.prefix_order(0, 3.0, rng) == [0]


def test_sigma_controls_the_bias():
    rng = np.random.default_rng(2)
    tight = Counter(incubate.ips_order(6, 0.5, rng)[0] for _ in range(500))
    assert tight[0] > 450


RATE = ParamSpec("rate", "continuous", 7.0, 1.0, 150.0, "cm/s")


def test_paper_grid_has_delta_plus_one_points_without_the_default():
    values = incubate.variant_values(RATE, 3, "paper", 7.0, np.random.default_rng(0))
    assert values == pytest.approx([1.0, 50.666667, 100.333333, 150.0])
    orient = ParamSpec("orientation", "continuous", 0.0, 0.0, 180.0, "deg")
    assert incubate.variant_values(orient, 3, "paper", 0.0, np.random.default_rng(0)) == [60.0, 120.0, 180.0]


def test_code_grid_is_the_authors_linspace():
    assert incubate.variant_values(RATE, 3, "code", 7.0, np.random.default_rng(0)) == [1.0, 75.5, 150.0]
    orient = ParamSpec("orientation", "continuous", 0.0, 0.0, 180.0, "deg")
    assert incubate.variant_values(orient, 3, "code", 0.0, np.random.default_rng(0)) == [90.0, 180.0]


def test_discrete_parameters_follow_the_papers_two_cases():
    few = ParamSpec("grip", "discrete", "side", choices=("side", "top"))
    assert incubate.variant_values(few, 3, "paper", "side", np.random.default_rng(0)) == ["top"]
    many = ParamSpec("grip", "discrete", "a", choices=tuple("abcdefg"))
    picks = incubate.variant_values(many, 3, "paper", "a", np.random.default_rng(0))
    assert len(picks) in (2, 3) and "a" not in picks and set(picks) <= set("bcdefg")


F = Fact


def test_inheritance_rejects_a_loss_on_the_arguments_but_not_a_derived_gain():
    eff = (Literal("at", ("cover", "loc_a"), False),)
    before = frozenset({F("at", ("cover", "loc_a")), F("reachable", ("cover",))})
    thrown = judge(eff, before, frozenset())  # the cover left, and out of reach
    assert thrown.ok and not incubate.inheritance(thrown.missing, thrown.unexpected, ("cover", "loc_a"))
    kept = judge(eff, before, frozenset({F("reachable", ("cover",))}))
    assert incubate.inheritance(kept.missing, kept.unexpected, ("cover", "loc_a"))
    gained = judge((Literal("shaken", ("cup",)),), frozenset(), frozenset({F("shaken", ("cup",)), F("prepped", ("cup",))}))
    assert incubate.inheritance(gained.missing, gained.unexpected, ("cup",))
    unmet = judge(eff, before, before)
    assert not incubate.inheritance(unmet.missing, unmet.unexpected, ("cover", "loc_a"))


@pytest.mark.parametrize("rule,met,novel,accepted", [
    ("novel", True, True, True), ("novel", False, True, True), ("novel", True, False, False),
    ("paper", True, True, True), ("paper", False, True, False), ("paper", True, False, False),
    ("code", False, True, True), ("code", True, True, False), ("code", False, False, False),
])
def test_novelty_rules(rule, met, novel, accepted):
    missing = () if met else ("not at(r_btn, loc_e)",)
    change = Change(frozenset({F("pressed", ("r_btn",))}) if novel else frozenset(), frozenset())
    assert incubate.novelty(rule, missing, change) is accepted


def _push():
    return KAction("push", "push", (Param("o", "item"), Param("from", "location")), (Literal("at", ("o", "from")),),
                   (Literal("at", ("o", "from"), False),), (("rate", 7.0),))


def test_lifting_keeps_own_arguments_as_parameters_and_other_entities_as_constants():
    k, model = _push(), load(BURNER)
    objects = model.objects()
    expected = (Literal("at", ("r_btn", "loc_e"), False),)
    observed = frozenset({F("at", ("r_btn", "loc_e")), F("pressed", ("r_btn",)), F("powered", ("burner",))})
    change = Change(frozenset({F("pressed", ("r_btn",)), F("powered", ("burner",))}), frozenset())
    params, effects, specialise = incubate.lift_effects(k, ("r_btn", "loc_e"), expected, observed, change, model, objects)
    assert set(effects) == {Literal("pressed", ("o",)), Literal("powered", ("burner",))}  # never the unmet push effect
    assert specialise
    own_only = Change(frozenset({F("pressed", ("r_btn",))}), frozenset())
    params, effects, specialise = incubate.lift_effects(k, ("r_btn", "loc_e"), expected, observed, own_only, model,
                                                        objects)
    assert effects == (Literal("pressed", ("o",)),) and not specialise
    # the lifted parameter is a button, as the entity it was observed on: never `item`
    assert params == (Param("o", "button"), Param("from", "location"))


def test_a_repeated_argument_cannot_be_lifted_soundly():
    model = load(BURNER)
    k = KAction("cover_obj", "cover_obj", (Param("c", "item"), Param("k", "item"), Param("h", "location")), (),
                (), ())
    change = Change(frozenset({F("pressed", ("r_btn",))}), frozenset())
    *_, specialise = incubate.lift_effects(k, ("r_btn", "r_btn", "loc_e"), (), frozenset(), change, model,
                                           model.objects())
    assert specialise


def test_a_failure_is_judged_on_what_the_base_action_promises():
    kb = _kb()
    kb.add(KAction("push_rate_50", "push", kb["push"].params, kb["push"].pre, kb["push"].eff, (("rate", 50.0),),
                   provenance=Provenance("push", ("rate",), ("50",), "focused")))
    kb.add(KAction("shake_rate_1_r_btn", "shake", (), (), (Literal("shaken", ("r_btn",)), Literal("pressed", ("r_btn",))),
                   (("rate", 1.0),), bound=(("o", "r_btn"),),
                   provenance=Provenance("shake", ("rate",), ("1",), "defocused")))
    a = incubate.diagnose(kb, Step("push", ("cover", "loc_a")), ("not at(cover, loc_a)",))
    b = incubate.diagnose(kb, Step("push_rate_50", ("cover", "loc_a")), ("not at(cover, loc_a)",))
    assert a == b == incubate.Failure("push", ("cover", "loc_a"), ("not at(cover, loc_a)",))  # one failure
    assert incubate.diagnose(kb, Step("cook", ("cup", "burner")), ("cooking(cup)",)) != a
    # a specialised variant is judged on its base arguments
    c = incubate.diagnose(kb, Step("shake_rate_1_r_btn", ()), ("shaken(r_btn)",))
    assert c == incubate.Failure("shake", ("r_btn",), ("shaken(r_btn)",))
    # missing only what it was learned with beyond its parent: not a new failure
    assert incubate.diagnose(kb, Step("shake_rate_1_r_btn", ()), ("pressed(r_btn)",)) is None


def _kb():
    return KnowledgeBase.from_model(load(BURNER))


PLAN = [Step("push", ("cover", "loc_a")), Step("uncover_obj", ("cup", "cover", "loc_a")), Step("shake", ("cup",)),
        Step("prep_food", ("cup",)), Step("put_on_burner", ("cup", "burner")),
        Step("cover_obj", ("cup", "cover", "burner")), Step("cook", ("cup", "burner"))]


def test_focused_list_holds_only_parameterisable_plan_actions_with_each_parameter():
    aeps = incubate.focused_aeps(PLAN, 6, _kb(), 3.0, np.random.default_rng(0))
    assert {(a.action, a.args) for a in aeps} == {("push", ("cover", "loc_a")), ("shake", ("cup",))}
    assert sorted(a.params[0] for a in aeps if a.action == "push") == ["movement_magnitude", "orientation", "rate"]
    assert all(a.mode == "focused" for a in aeps)
    assert {a.position for a in aeps} == {0, 2}


def _button_state():
    return frozenset({F("at", ("r_btn", "loc_e")), F("at", ("l_btn", "loc_d")), F("reachable", ("r_btn",)),
                      F("reachable", ("l_btn",))})


def test_defocused_list_enumerates_other_type_compatible_entities():
    kb = _kb()
    aeps = incubate.defocused_aeps(PLAN, 6, kb, _button_state(), kb.model.objects(), 3.0, np.random.default_rng(0))
    bindings = {(a.action, a.args) for a in aeps}
    assert bindings == {("push", ("r_btn", "loc_e")), ("push", ("l_btn", "loc_d")), ("shake", ("r_btn",)),
                        ("shake", ("l_btn",))}
    assert all(a.mode == "defocused" for a in aeps) and len(aeps) == 12
    # no plan argument is ever substituted
    assert not any(set(a.args) & {"cup", "cover", "burner"} for a in aeps)


def test_learned_steps_of_the_plan_contribute_their_base_action_to_defocused_incubation():
    kb = _kb()
    for name, base in (("push_orientation_180", "push"), ("shake_rate_1", "shake")):
        kb.add(KAction(name, base, kb[base].params, kb[base].pre, kb[base].eff, (("rate", 1.0),),
                       provenance=Provenance(base, ("rate",), ("1",), "focused")))
    plan = [Step("push_orientation_180", ("cover", "loc_a")), *PLAN[1:2], Step("shake_rate_1", ("cup",)), *PLAN[3:]]
    aeps = incubate.defocused_aeps(plan, 6, kb, _button_state(), kb.model.objects(), 3.0, np.random.default_rng(0))
    assert {a.action for a in aeps} == {"push", "shake"} and len(aeps) == 12
    # entities that a novelty adds are candidates too: the agent babbles over what it observes
    objects = {**kb.model.objects(), "m_btn": "button"}
    state = _button_state() | {F("reachable", ("m_btn",))}
    aeps = incubate.defocused_aeps(plan, 6, kb, state, objects, 3.0, np.random.default_rng(0))
    assert ("shake", ("m_btn",)) in {(a.action, a.args) for a in aeps}


def test_the_same_seed_gives_the_same_lists():
    kb = _kb()
    a = incubate.focused_aeps(PLAN, 6, kb, 3.0, np.random.default_rng(5))
    b = incubate.focused_aeps(PLAN, 6, kb, 3.0, np.random.default_rng(5))
    assert a == b
