"""PDDL every tool reads (issue 14): what cpsdsl emits, original and learned, in both dialects,
held to three independent readers -- the strict `pddl` package, tarski and Unified Planning --
and the strips dialect planned by pyperplan, its plans checked by Unified Planning's validator
against the costs dialect (the two dialects have the same plans).

tarski reads a file in one pass and refuses a type whose parent it has not seen yet, which is
why types are printed parents-first.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from pyperplan.planner import HEURISTICS, SEARCHES, search_plan
from tarski.io import PDDLReader as TarskiReader
from unified_planning.io import PDDLReader as UPReader

from cpsdsl.cps.agent import Options
from cpsdsl.cps.run import run_scenario
from cpsdsl.lang import load
from cpsdsl.pddl import ir
from cpsdsl.pddl.compile import compile_model
from cpsdsl.pddl.dialect import DialectError, complements, in_dialect, strips_domain
from cpsdsl.pddl.planner import DEFAULT_PLANNER, Plan, Step, resolve, validate_plan
from cpsdsl.pddl.read import read_file, read_text
from cpsdsl.pddl.render import render_domain, render_problem
from cpsdsl.symbolic.rules import load_rules
from conftest import ROOT, strict_domain, strict_problem

pytestmark = pytest.mark.integration

SCENARIOS = sorted(p.stem for p in (ROOT / "scenarios").glob("*.cps"))


def worlds(name: str) -> list[str | None]:
    model = load(ROOT / "scenarios" / f"{name}.cps")
    return [None] + [n.name for n in model.novelties]


CASES = [(name, world) for name in SCENARIOS for world in worlds(name)]


def write(out: Path, domain: str, problem: str) -> tuple[Path, Path]:
    out.mkdir(parents=True, exist_ok=True)
    (out / "domain.pddl").write_text(domain)
    (out / "problem.pddl").write_text(problem)
    return out / "domain.pddl", out / "problem.pddl"


def strips(domain: str, problem: str) -> tuple[str, str]:
    d, p = read_text(domain), read_text(problem)
    return render_domain(in_dialect(d, "strips")), render_problem(in_dialect(p, "strips", d))


def read_by_every_tool(domain: Path, problem: Path):
    """The three readers accept the pair; Unified Planning's view of it (its problem kind)."""
    strict_domain(domain)
    strict_problem(problem)
    tarski = TarskiReader(raise_on_error=True)
    tarski.parse_domain(str(domain))
    tarski.parse_instance(str(problem))
    return UPReader().parse_problem(str(domain), str(problem))


def pyperplan(domain: Path, problem: Path) -> Plan:
    found = search_plan(str(domain), str(problem), SEARCHES["astar"], HEURISTICS["hmax"])
    assert found is not None, (domain, problem)
    return Plan(tuple(Step(o.name.strip("()").split()[0], tuple(o.name.strip("()").split()[1:])) for o in found),
                float(len(found)), 0.0)


@pytest.fixture(scope="module")
def learned(tmp_path_factory) -> Path:
    """A learned domain from a real run: the burner, symbolic (a defocused press; cook learns powered)."""
    out = tmp_path_factory.mktemp("tools-burner")
    model = load(ROOT / "scenarios" / "burner.cps")
    summary = run_scenario(model, model.default_novelty(), Options(), out, backend="symbolic",
                           world_options={"rules": load_rules(ROOT / "scenarios" / "kitchen.rules.yaml")})
    assert summary["solved"] and summary["learned_emitted"] > 0
    return out


def _negated(f) -> bool:
    return isinstance(f, ir.Not) or any(_negated(c) for c in ir.children(f))


# ---- the costs dialect (what cpsdsl writes) --------------------------------------------------------


@pytest.mark.parametrize("name, world", CASES)
def test_every_scenario_is_read_by_pddl_tarski_and_unified_planning(name, world, tmp_path):
    domain, problem = compile_model(load(ROOT / "scenarios" / f"{name}.cps"), world)
    task = read_by_every_tool(*write(tmp_path, domain, problem))
    assert {a.name for a in task.actions} == {a.name for a in read_text(domain).actions}
    # UP sees negative conditions exactly where the domain or the goal has some (not the walls'), and no costs
    negative = ":negative-preconditions" in ir.requirements(read_text(domain)) or _negated(read_text(problem).goal)
    assert ("NEGATIVE_CONDITIONS" in task.kind.features) == negative and "ACTIONS_COST" not in task.kind.features


def test_the_learned_domain_is_read_by_every_tool_with_its_costs(learned):
    task = read_by_every_tool(learned / "domain.learned.pddl", learned / "problem.learned.pddl")
    assert {"ACTIONS_COST", "NEGATIVE_CONDITIONS"} <= task.kind.features
    costs = task.quality_metrics[0].costs
    assert {str(a.name): int(str(c)) for a, c in costs.items()}["shake_rate_1_r_btn"] == 1


@pytest.mark.parametrize("name, world", CASES[:1] + [c for c in CASES if c[0] == "two_lids"])
def test_types_are_printed_parents_first(name, world):
    text = compile_model(load(ROOT / "scenarios" / f"{name}.cps"), world)[0]
    declared = ["object"]
    for t, parent in read_text(text).types:
        assert parent in declared, (t, parent, declared)
        declared.append(t)


def test_parents_first_is_a_deterministic_order():
    types = [("c", "b"), ("b", "a"), ("a", "object"), ("aa", "object"), ("x", "y"), ("y", "x")]
    first = ir.parents_first(types)
    assert first == (("a", "object"), ("aa", "object"), ("b", "a"), ("c", "b"), ("x", "y"), ("y", "x"))
    assert ir.parents_first(reversed(types)) == first  # the given order does not matter
    assert ir.parents_first(types + types) == first  # nor do duplicates
    # ties are alphabetical among the types whose parent is already printed
    assert ir.parents_first([("z", "object"), ("m", "z"), ("b", "object")]) == \
        (("b", "object"), ("z", "object"), ("m", "z"))


# ---- the strips dialect ------------------------------------------------------------------------------


@pytest.mark.parametrize("name, world", CASES)
def test_the_strips_dialect_of_every_scenario_is_read_and_planned_by_pyperplan(name, world, tmp_path):
    """...and pyperplan's plan, in the complements' world, is a valid plan of the costs dialect: UP's validator says so."""
    domain, problem = compile_model(load(ROOT / "scenarios" / f"{name}.cps"), world)
    if name == "tall_block":  # its goal negates `at`, which no precondition of its domain does
        with pytest.raises(DialectError, match=r"the goal `\(not \(at short loc_a\)\)` has no STRIPS form"):
            strips(domain, problem)
        return
    d, p = write(tmp_path / "strips", *strips(domain, problem))
    task = read_by_every_tool(d, p)
    assert not {"NEGATIVE_CONDITIONS", "ACTIONS_COST"} & task.kind.features
    sd, sp = read_file(d), read_file(p)
    assert not any(isinstance(n, ir.Not) for f in [sp.goal, *(a.pre for a in sd.actions)] for n in ir.walk(f))
    if name == "dead_burner":  # the unsolvable control has no plan in either dialect
        return
    found = pyperplan(d, p)
    validate_plan(domain, problem, found)
    fd = resolve(DEFAULT_PLANNER).solve(read_text(domain), read_text(problem))
    assert len(found.steps) == len(fd.steps)  # the same shortest plans


def test_the_strips_dialect_of_a_learned_domain_drops_the_costs_and_keeps_the_rest(learned, tmp_path):
    domain, problem = (learned / "domain.learned.pddl").read_text(), (learned / "problem.learned.pddl").read_text()
    d, p = write(tmp_path, *strips(domain, problem))
    read_by_every_tool(d, p)
    text = d.read_text()
    pddl_only = "".join(line for line in (text + p.read_text()).splitlines(keepends=True)
                        if not line.lstrip().startswith(";"))
    assert not any(word in pddl_only for word in (":action-costs", "total-cost", "increase", ":metric"))
    assert "without :action-costs, a planner may choose a learned variant's failing parent over it" in text
    learned_ir, strips_ir = read_text(domain), read_text(text)
    assert [a.name for a in strips_ir.actions] == [a.name for a in learned_ir.actions]
    assert [a.comment for a in strips_ir.actions] == [a.comment for a in learned_ir.actions]  # provenance kept
    found = pyperplan(d, p)  # a plan, though not necessarily the one that prefers what was learned
    validate_plan(text, p.read_text(), found)
    validate_plan(domain, problem, Plan(found.steps, sum(_costs(learned_ir)[s.name] for s in found.steps), 0.0))


def _costs(d: ir.DomainIR) -> dict[str, float]:
    return {a.name: next(c.amount for c in ir.conjuncts(a.eff) if isinstance(c, ir.Increase)) for a in d.actions}


def test_complements_track_every_effect_and_every_false_atom():
    d = read_file(ROOT / "tests" / "golden" / "heavy_cover" / "domain.pddl")
    assert complements(d) == {"at": "not-at", "covered": "not-covered"}
    push = next(a for a in strips_domain(d).actions if a.name == "push")
    assert ir.sexpr(push.eff) == "(and (not (at ?o ?from)) (not-at ?o ?from))"
    p = in_dialect(read_file(ROOT / "tests" / "golden" / "heavy_cover" / "problem.pddl"), "strips", d)
    init = {ir.sexpr(f) for f in p.init}
    assert "(covered cup)" in init and "(not-covered cup)" not in init and "(not-covered cover)" in init
    assert not any(f.startswith("(not-at") for f in init)  # cup and cover are at loc_a, the one location
    assert ir.sexpr(p.goal) == "(not-at cover loc_a)" and p.metric is None


def test_constructs_without_a_strips_form_are_refused():
    with pytest.raises(DialectError, match=r"action `move`: `\(not \(= \?from \?to\)\)` has no STRIPS form"):
        in_dialect(read_file(ROOT / "tests" / "data" / "pddl" / "briefcase.pddl"), "strips")


# ---- the command line --------------------------------------------------------------------------------


def cpsdsl(*args) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "cpsdsl", *map(str, args)], capture_output=True, text=True,
                          timeout=120, cwd=ROOT)


def test_compile_and_fmt_pddl_write_the_same_strips_dialect(tmp_path, learned):
    r = cpsdsl("compile", "scenarios/burner.cps", "--dialect", "strips", "--out", tmp_path)
    assert r.returncode == 0, r.stderr
    domain, problem = compile_model(load(ROOT / "scenarios" / "burner.cps"), "needs_button")
    assert ((tmp_path / "domain.pddl").read_text(), (tmp_path / "problem.pddl").read_text()) == strips(domain, problem)
    r = cpsdsl("compile", "scenarios/burner.cps")
    assert r.returncode == 0 and r.stdout == domain + "\n" + problem  # costs: the default, as before
    dom = cpsdsl("fmt-pddl", "--dialect", "strips", learned / "domain.learned.pddl")
    prob = cpsdsl("fmt-pddl", "--dialect", "strips", learned / "problem.learned.pddl", "--domain",
                  learned / "domain.learned.pddl")
    assert dom.returncode == prob.returncode == 0
    assert (dom.stdout, prob.stdout) == strips((learned / "domain.learned.pddl").read_text(),
                                               (learned / "problem.learned.pddl").read_text())


@pytest.mark.parametrize("args, words", [
    (["fmt-pddl", "--dialect", "strips", "tests/golden/burner/problem.pddl"], "needs its domain too (--domain FILE)"),
    (["fmt-pddl", "tests/golden/burner/problem.pddl", "--domain", "tests/golden/burner/domain.pddl"],
     "only a problem in --dialect strips needs its domain"),
    (["fmt-pddl", "--dialect", "strips", "tests/data/pddl/briefcase.pddl"], "has no STRIPS form"),
    (["fmt-pddl", "--dialect", "strips", "tests/golden/burner/domain.pddl", "--domain",
      "tests/golden/burner/domain.pddl"], "is a domain; --domain is for a problem"),
])
def test_dialect_mistakes_exit_2_with_one_line(args, words):
    r = cpsdsl(*args)
    assert r.returncode == 2 and words in r.stderr and r.stderr.count("\n") == 1, r.stderr
