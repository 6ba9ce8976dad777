"""The IR validator: every rule on a broken and a good domain, real domains and problems validate clean."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest

from cpsdsl.cps.kb import KnowledgeBase
from cpsdsl.lang import load
from cpsdsl.pddl import ir
from cpsdsl.pddl.compile import compile_model, domain_ir
from cpsdsl.pddl.read import read_file, read_text
from cpsdsl.pddl.validate import InvalidPDDL, check_domain, check_problem, domain_problems, problem_problems
from conftest import ROOT, strict_domain

pytestmark = pytest.mark.unit

DATA = Path(__file__).parent / "data" / "pddl"
SCENARIOS = [ROOT / "scenarios" / f"{n}.cps" for n in ("burner", "heavy_cover", "light_cover")]

A, Not, And, Eq = ir.Atom, ir.Not, ir.And, ir.Eq
TYPES = (("item", "object"), ("button", "item"), ("container", "item"), ("heater", "item"), ("location", "object"))
PREDICATES = (
    ("at", (("?o", "item"), ("?l", "location"))),
    ("covered", (("?c", "container"),)),
    ("pressed", (("?b", "button"),)),
    ("powered", (("?h", "heater"),)),
    ("handempty", ()),
)
FUNCTIONS = (("total-cost", ()), ("dist", (("?l", "location"),)))
PARAMS = (("?o", "item"), ("?b", "button"), ("?c", "container"), ("?l", "location"), ("?m", "location"))


def act(pre=None, eff=None, name="a", params=PARAMS) -> ir.ActionIR:
    return ir.ActionIR(name, params, pre, eff)


def domain(*actions, **fields) -> ir.DomainIR:
    """A kitchen domain with `actions`; requirements computed unless given."""
    d = ir.DomainIR("kitchen", (), TYPES, (("burner", "heater"),), PREDICATES, FUNCTIONS, actions or (act(),))
    d = replace(d, **fields)
    return d if "requirements" in fields else replace(d, requirements=ir.requirements(d))


def cost(amount=1.0) -> ir.Increase:
    return ir.Increase(A("total-cost"), amount)


# (rule, good domain, broken domain, the one problem the broken one has)
CASES = [
    ("name-not-a-constant",
     domain(act(eff=A("pressed", ("?b",)))),
     domain(act(eff=A("pressed", ("b",)))),
     "action a: (pressed b): `b` is neither a parameter of the action nor a declared constant; did you mean `?b`?"),
    ("constant",
     domain(act(eff=A("powered", ("burner",)))),
     domain(act(eff=A("powered", ("stove",)))),
     "action a: (powered stove): `stove` is neither a parameter of the action nor a declared constant"),
    ("unbound-variable",
     domain(act(pre=A("at", ("?o", "?l")))),
     domain(act(pre=A("at", ("?o", "?x")))),
     "action a: (at ?o ?x): `?x` is neither a parameter of the action nor bound by an enclosing quantifier"),
    ("exists-binds",
     domain(act(pre=ir.Exists((("?d", "container"),), A("covered", ("?d",))))),
     domain(act(pre=ir.Exists((("?d", "container"),), A("covered", ("?e",))))),
     "action a: (covered ?e): `?e` is neither a parameter of the action nor bound by an enclosing quantifier"),
    ("quantifier-scope-ends",
     domain(act(pre=And((ir.Exists((("?d", "container"),), A("covered", ("?d",))), A("covered", ("?c",)))))),
     domain(act(pre=And((ir.Exists((("?d", "container"),), A("covered", ("?d",))), A("covered", ("?d",)))))),
     "action a: (covered ?d): `?d` is neither a parameter of the action nor bound by an enclosing quantifier"),
    ("forall-when-effect",
     domain(act(eff=ir.Forall((("?d", "container"),), ir.When(A("covered", ("?d",)), Not(A("at", ("?d", "?l"))))))),
     domain(act(eff=ir.Forall((("?d", "container"),), ir.When(A("covered", ("?e",)), Not(A("at", ("?d", "?l"))))))),
     "action a: (covered ?e): `?e` is neither a parameter of the action nor bound by an enclosing quantifier"),
    ("increase-fluent",
     domain(act(eff=ir.Increase(A("dist", ("?l",)), 1.0))),
     domain(act(eff=ir.Increase(A("dist", ("?x",)), 1.0))),
     "action a: (dist ?x): `?x` is neither a parameter of the action nor bound by an enclosing quantifier"),
    ("increase-amount",
     domain(act(eff=ir.Increase(A("total-cost"), A("dist", ("?m",))))),
     domain(act(eff=ir.Increase(A("total-cost"), A("dist", ("?y",))))),
     "action a: (dist ?y): `?y` is neither a parameter of the action nor bound by an enclosing quantifier"),
    ("equality",
     domain(act(pre=Not(Eq("?l", "?m")))),
     domain(act(pre=Not(Eq("?l", "?z")))),
     "action a: (= ?l ?z): `?z` is neither a parameter of the action nor bound by an enclosing quantifier"),
    ("predicate-declared",
     domain(act(eff=A("pressed", ("?b",)))),
     domain(act(eff=A("presed", ("?b",)))),
     "action a: (presed ?b): `presed` is not a declared predicate"),
    ("predicate-arity",
     domain(act(pre=A("handempty"))),
     domain(act(pre=A("handempty", ("?b",)))),
     "action a: (handempty ?b): `handempty` takes 0 argument(s), 1 given"),
    ("function-declared",
     domain(act(eff=cost())),
     domain(act(eff=cost()), functions=()),
     "action a: (total-cost): `total-cost` is not a declared function"),
    ("function-arity",
     domain(act(eff=ir.Increase(A("dist", ("?l",)), 1.0))),
     domain(act(eff=ir.Increase(A("dist"), 1.0))),
     "action a: (dist): `dist` takes 1 argument(s), 0 given"),
    ("function-is-not-a-predicate",
     domain(act(pre=A("handempty"))),
     domain(act(pre=A("total-cost"))),
     "action a: (total-cost): `total-cost` is not a declared predicate"),
    ("parameter-type",
     domain(act(eff=A("pressed", ("?o",)), params=(("?o", "button"),))),
     domain(act(eff=A("pressed", ("?o",)), params=(("?o", "item"),))),
     "action a: (pressed ?o): `?o` is of type `item`, but argument 1 of `pressed` must be of type `button`"),
    ("subtype-admissible",
     domain(act(pre=A("at", ("?c", "?l")))),
     domain(act(pre=A("at", ("?l", "?l")))),
     "action a: (at ?l ?l): `?l` is of type `location`, but argument 1 of `at` must be of type `item`"),
    ("constant-type",
     domain(act(eff=A("powered", ("burner",)))),
     domain(act(eff=A("pressed", ("burner",)))),
     "action a: (pressed burner): `burner` is of type `heater`, but argument 1 of `pressed` must be of type `button`"),
    ("quantified-variable-type",
     domain(act(pre=ir.Exists((("?d", "container"),), A("covered", ("?d",))))),
     domain(act(pre=ir.Exists((("?d", "item"),), A("covered", ("?d",))))),
     "action a: (covered ?d): `?d` is of type `item`, but argument 1 of `covered` must be of type `container`"),
    ("fluent-type",
     domain(act(eff=ir.Increase(A("dist", ("?m",)), 1.0))),
     domain(act(eff=ir.Increase(A("dist", ("?o",)), 1.0))),
     "action a: (dist ?o): `?o` is of type `item`, but argument 1 of `dist` must be of type `location`"),
    ("parameter-type-declared",
     domain(act(params=(("?b", "button"),))),
     domain(act(params=(("?b", "buton"),))),
     "action a: parameter `?b`: type `buton` is not declared"),
    ("quantified-type-declared",
     domain(act(pre=ir.Forall((("?d", "container"),), A("covered", ("?d",))))),
     domain(act(pre=ir.Forall((("?d", "cup"),), A("covered", ("?d",))))),
     "action a: (forall (?d - cup) (covered ?d)): quantified variable `?d`: type `cup` is not declared"),
    ("parameter-is-a-variable",
     domain(act(eff=A("pressed", ("?b",)), params=(("?b", "button"),))),
     domain(act(eff=A("pressed", ("b",)), params=(("b", "button"),))),
     "action a: parameter `b` is not a variable; write `?b`"),
    ("parameters-distinct",
     domain(act(params=(("?b", "button"), ("?c", "button")))),
     domain(act(params=(("?b", "button"), ("?b", "button")))),
     "action a: parameter `?b` appears 2 times"),
    ("actions-distinct",
     domain(act(name="a"), act(name="b")),
     domain(act(name="a"), act(name="a")),
     "action a: defined 2 times"),
    ("constant-type-declared",
     domain(constants=(("burner", "heater"),)),
     domain(constants=(("burner", "stove"),)),
     "constant `burner`: type `stove` is not declared"),
    ("type-parent-declared",
     domain(types=TYPES + (("cup", "container"),)),
     domain(types=TYPES + (("cup", "vessel"),)),
     "type `cup`: parent `vessel` is not a declared type"),
    ("types-acyclic",
     domain(types=TYPES + (("cup", "container"),)),
     domain(types=TYPES + (("cup", "cup"),)),
     "type `cup` is its own ancestor"),
    ("types-declared-once",
     domain(types=TYPES + (("cup", "container"), ("cup", "container"))),
     domain(types=TYPES + (("cup", "container"), ("cup", "item"))),
     "type `cup` is declared 2 times, differently"),
    ("predicate-type-declared",
     domain(predicates=PREDICATES + (("hot", (("?h", "heater"),)),)),
     domain(predicates=PREDICATES + (("hot", (("?h", "stove"),)),)),
     "predicate `hot`: parameter `?h`: type `stove` is not declared"),
    ("predicates-declared-once",
     domain(predicates=PREDICATES + (("handempty", ()),)),
     domain(predicates=PREDICATES + (("handempty", (("?o", "item"),)),)),
     "predicate `handempty` is declared 2 times, differently"),
    ("no-increase-in-a-condition",
     domain(act(eff=cost())),
     domain(act(pre=cost())),
     "action a: (increase (total-cost) 1): not allowed in a condition"),
    ("no-when-in-a-condition",
     domain(act(eff=ir.When(A("handempty"), A("pressed", ("?b",))))),
     domain(act(pre=ir.When(A("handempty"), A("pressed", ("?b",))))),
     "action a: (when (handempty) (pressed ?b)): not allowed in a condition"),
    ("no-exists-in-an-effect",
     domain(act(eff=ir.Forall((("?d", "container"),), A("covered", ("?d",))))),
     domain(act(eff=ir.Exists((("?d", "container"),), A("covered", ("?d",))))),
     "action a: (exists (?d - container) (covered ?d)): not allowed in an effect"),
    ("effects-negate-atoms",
     domain(act(eff=Not(A("handempty")))),
     domain(act(eff=Not(Not(A("handempty"))))),
     "action a: (not (not (handempty))): an effect can only negate an atom"),
    ("requirements-cover-what-is-used",
     domain(act(pre=Not(A("handempty"))), requirements=(":strips", ":typing", ":negative-preconditions")),
     domain(act(pre=Not(A("handempty"))), requirements=(":strips", ":typing")),
     "requirement `:negative-preconditions` is used but not declared"),
    ("requirements-no-more-than-used",
     domain(act(pre=A("handempty")), requirements=(":typing", ":strips")),
     domain(act(pre=A("handempty")), requirements=(":strips", ":typing", ":equality")),
     "requirement `:equality` is declared but not among those the domain uses (:strips :typing)"),
]


@pytest.mark.parametrize("rule, good, bad, problem", CASES, ids=[c[0] for c in CASES])
def test_rule_rejects_the_broken_domain_and_accepts_the_good_one(rule, good, bad, problem):
    assert domain_problems(good) == []
    assert domain_problems(bad) == [problem]


def test_the_error_names_every_problem_one_line_each():
    bad = domain(act(eff=And((A("pressed", ("o",)), A("pressed", ("?o",)))), name="push_orientation_60", params=(("?o", "item"),)))
    with pytest.raises(InvalidPDDL) as e:
        check_domain(bad)
    assert e.value.problems == [
        "action push_orientation_60: (pressed o): `o` is neither a parameter of the action nor a declared constant; did you mean `?o`?",
        "action push_orientation_60: (pressed ?o): `?o` is of type `item`, but argument 1 of `pressed` must be of type `button`",
    ]
    assert str(e.value) == "\n".join(e.value.problems)
    assert check_domain(domain(act(eff=A("pressed", ("?b",))))) is None


def test_an_untyped_domain_skips_type_admissibility():
    untyped = ir.DomainIR(
        "t", (":strips",), (), (("k", "object"),), (("p", (("?x", "object"),)),), (),
        (act(eff=And((A("p", ("?x",)), A("p", ("k",)))), params=(("?x", "object"),)),),
    )
    assert domain_problems(untyped) == []
    assert domain_problems(replace(untyped, requirements=(":strips", ":typing"))) == [
        "requirement `:typing` is declared but not among those the domain uses (:strips)"
    ]


def test_increase_needs_action_costs():
    d = domain(act(eff=cost()), requirements=(":strips", ":typing"))
    assert ":action-costs" in ir.requirements(d)
    assert domain_problems(d) == ["requirement `:action-costs` is used but not declared"]
    assert domain_problems(replace(d, requirements=ir.requirements(d))) == []


def test_composite_requirements_cover_their_parts_but_are_not_the_computed_list():
    d = domain(act(pre=ir.Or((Eq("?l", "?m"), ir.Exists((("?d", "container"),), A("covered", ("?d",)))))), requirements=(":typing", ":adl"))
    assert domain_problems(d, exact_requirements=False) == []
    assert domain_problems(d) == [
        "requirement `:adl` is declared but not among those the domain uses "
        "(:disjunctive-preconditions :equality :existential-preconditions :strips :typing)"
    ]


# --------------------------------------------------------------------------
# Problems


def problem(init=(), goal=None, **fields) -> ir.ProblemIR:
    p = ir.ProblemIR("p1", "kitchen", (("cup", "container"), ("btn", "button"), ("loc", "location")), tuple(init), goal or A("handempty"))
    return replace(p, **fields)


PROBLEM_CASES = [
    ("object-known",
     problem([A("at", ("cup", "loc"))]),
     problem([A("at", ("mug", "loc"))]),
     "init: (at mug loc): `mug` is neither an object of the problem nor a constant of the domain"),
    ("domain-constant",
     problem([A("powered", ("burner",))]),
     problem([A("powered", ("stove",))]),
     "init: (powered stove): `stove` is neither an object of the problem nor a constant of the domain"),
    ("object-type-declared",
     problem(objects=(("cup", "container"),)),
     problem(objects=(("cup", "mug"),)),
     "object `cup`: type `mug` is not declared"),
    ("object-not-a-constant",
     problem(objects=(("cup", "container"),)),
     problem(objects=(("burner", "heater"),)),
     "object `burner` is also a constant of the domain"),
    ("objects-declared-once",
     problem(objects=(("cup", "container"), ("cup", "container"))),
     problem(objects=(("cup", "container"), ("cup", "item"))),
     "object `cup` is declared 2 times, differently"),
    ("init-predicate-declared",
     problem([A("covered", ("cup",))]),
     problem([A("coverd", ("cup",))]),
     "init: (coverd cup): `coverd` is not a declared predicate"),
    ("init-arity",
     problem([A("covered", ("cup",))]),
     problem([A("covered", ("cup", "loc"))]),
     "init: (covered cup loc): `covered` takes 1 argument(s), 2 given"),
    ("init-type",
     problem([A("pressed", ("btn",))]),
     problem([A("pressed", ("cup",))]),
     "init: (pressed cup): `cup` is of type `container`, but argument 1 of `pressed` must be of type `button`"),
    ("init-numeric",
     problem([ir.InitNum(A("total-cost"), 0.0), ir.InitNum(A("dist", ("loc",)), 3.0)]),
     problem([ir.InitNum(A("cost"), 0.0)]),
     "init: (cost): `cost` is not a declared function"),
    ("init-ground-atoms-only",
     problem([A("handempty")]),
     problem([Not(A("handempty"))]),
     "init: (not (handempty)): the initial state holds only atoms and numeric values"),
    ("goal-formula",
     problem(goal=And((Not(A("pressed", ("btn",))), ir.Exists((("?d", "container"),), A("covered", ("?d",)))))),
     problem(goal=And((Not(A("pressed", ("btn",))), ir.Exists((("?d", "container"),), A("covered", ("?e",)))))),
     "goal: (covered ?e): `?e` is not bound by an enclosing quantifier"),
    ("goal-type",
     problem(goal=A("at", ("cup", "loc"))),
     problem(goal=A("at", ("loc", "loc"))),
     "goal: (at loc loc): `loc` is of type `location`, but argument 1 of `at` must be of type `item`"),
    ("goal-is-a-condition",
     problem(goal=A("handempty")),
     problem(goal=cost()),
     "goal: (increase (total-cost) 1): not allowed in a condition"),
    ("domain-name",
     problem(domain="kitchen"),
     problem(domain="kichen"),
     "problem p1 is for domain `kichen`, not `kitchen`"),
]


@pytest.mark.parametrize("rule, good, bad, message", PROBLEM_CASES, ids=[c[0] for c in PROBLEM_CASES])
def test_problem_rule_rejects_the_broken_problem_and_accepts_the_good_one(rule, good, bad, message):
    d = domain()
    assert problem_problems(good, d) == []
    assert problem_problems(bad, d) == [message]


def test_check_problem_raises_with_every_problem():
    with pytest.raises(InvalidPDDL) as e:
        check_problem(problem([A("covered", ("mug",)), A("pressed", ("cup",))]), domain())
    assert str(e.value).splitlines() == [
        "init: (covered mug): `mug` is neither an object of the problem nor a constant of the domain",
        "init: (pressed cup): `cup` is of type `container`, but argument 1 of `pressed` must be of type `button`",
    ]
    assert check_problem(problem(), domain()) is None


# --------------------------------------------------------------------------
# Real domains: the scenarios, their knowledge bases, and the PDDL fixtures


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_scenario_domains_and_problems_validate_clean(path):
    model = load(str(path))
    assert domain_problems(domain_ir(model)) == []
    kb = KnowledgeBase.from_model(model)
    assert domain_problems(kb.domain(forced=model.actions[0].name, costs=True)) == []
    for novelty in [None, *(n.name for n in model.novelties)]:
        domain_text, problem_text = compile_model(model, novelty)
        d, p = read_text(domain_text), read_text(problem_text)
        assert domain_problems(d) == []
        assert problem_problems(p, d) == []


def _strict_domains() -> dict[str, ir.DomainIR]:
    """Fixture domains cpsdsl's reader reads and the strict `pddl` package accepts, by path under DATA."""
    out = {}
    for path in sorted(DATA.rglob("*.pddl")):
        try:
            d = read_file(path)
            if not isinstance(d, ir.DomainIR):
                continue
            strict_domain(path)
        except Exception:  # one of bad/ (malformed on purpose)
            continue
        if isinstance(d, ir.DomainIR):
            out[str(path.relative_to(DATA))] = d
    return out


STRICT = _strict_domains()
# A recorded learning run whose learned domain has the bug this module exists for.
KNOWN_INVALID = {
    "runs/burner/domain.learned.pddl": [
        "action push_orientation_120: (pressed ?o): `?o` is of type `item`, but argument 1 of `pressed` must be of type `button`",
        "action push_orientation_60: (pressed ?o): `?o` is of type `item`, but argument 1 of `pressed` must be of type `button`",
    ],
}


def test_the_fixtures_checked_are_the_expected_ones():
    assert {"blocksworld.pddl", "briefcase.pddl", "gripper.pddl", "kitchen.pddl", "runs/burner/domain.learned.pddl"} <= STRICT.keys()


@pytest.mark.parametrize("name", sorted(STRICT))
def test_fixture_domains_validate_clean(name):
    """Hand-written domains may declare more requirements than they use (`:adl`), nothing else."""
    d = STRICT[name]
    known = KNOWN_INVALID.get(name, [])
    assert domain_problems(d, exact_requirements=False) == known
    assert all(p.startswith("requirement `") for p in domain_problems(d) if p not in known)


@pytest.mark.parametrize("name", ["blocksworld", "briefcase", "gripper", "logistics"])
def test_fixture_problems_validate_against_their_domain(name):
    d = read_file(DATA / f"{name}.pddl")
    for path in sorted(DATA.glob(f"{name}-p1*.pddl")):
        assert problem_problems(read_file(path), d) == [], path.name
