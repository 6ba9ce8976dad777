"""Budgets that bound (issue 24): every budget is checked before each variant and ends the run
with its own reason; absurd sizes are refused before any work; `Options` holds the API to the
rules the CLI holds its arguments to; the cost of one observation bounds any nesting.

Symbolic backend throughout: what is counted is variants, simulated seconds and the
evaluator's work, never a clock."""

from __future__ import annotations

import math
from dataclasses import fields, replace
from pathlib import Path

import pytest

import cpsdsl
from cpsdsl.cli import build_parser, main
from cpsdsl.cps.options import MAX_DELTA, MAX_SWEEP_POINTS, MAX_TRIALS, Options, bench_size
from cpsdsl.cps.options import RULES as OPTION_RULES
from cpsdsl.diagnostics import InputError, LangError
from conftest import ROOT, records

pytestmark = pytest.mark.physics

HEAVY = str(ROOT / "scenarios" / "heavy_cover.cps")
RULES = str(ROOT / "scenarios" / "kitchen.rules.yaml")


def exit_code(argv: list[str]) -> int:
    """`cpsdsl ARGV`'s exit code, in this process (argparse's refusals exit by SystemExit)."""
    try:
        return main(argv)
    except SystemExit as e:
        return e.code


def run(out: Path | None = None, **options) -> dict:
    model = cpsdsl.load(HEAVY)
    return cpsdsl.run(model, "heavier", options=Options(**options), out=out, backend="symbolic", rules=RULES)


# ---- every budget, before each variant ------------------------------------------------------------

def test_a_simulated_time_budget_stops_within_one_variant_of_it():
    """Δn 1000: one AEP's grid alone is 1001 variants, 4222 simulated seconds (checked between
    AEPs only, a budget of 200 s was overrun twentyfold)."""
    s = run(delta=1000, max_sim_s=60)
    assert s["end"] == "simulated-time budget (60 s) spent" and not s["solved"]
    assert 60 <= s["tac_sim_s"] < 70 and s["variant_executions"] < 30


def test_a_variant_budget_stops_at_exactly_n_variants(tmp_path):
    s = run(tmp_path / "run", max_variants=5)
    assert s["end"] == "variant budget (5) spent" and s["variant_executions"] == 5
    assert len(records(tmp_path / "run", "variant")) == 5
    assert records(tmp_path / "run", "end")[0]["reason"] == "variant budget (5) spent"


def test_no_variant_runs_after_the_last_episode():
    """Nothing found after the last allowed episode could be tried in one."""
    s = run(max_episodes=1)
    assert s["end"] == "episode budget (1) spent" and s["episodes"] == 1 and s["variant_executions"] == 0


def test_a_wall_clock_budget_ends_the_run_with_its_reason():
    s = run(max_wall_s=1e-9)
    assert s["end"] == "wall-clock budget (1e-09 s) spent" and s["variant_executions"] == 0


def test_the_cli_takes_the_new_budgets_for_run_and_bench():
    run_args = build_parser().parse_args(["run", HEAVY, "--max-variants", "7", "--max-wall-s", "30"])
    assert (run_args.max_variants, run_args.max_wall_s) == (7, 30.0)
    bench_args = build_parser().parse_args(["bench", HEAVY, "--out", "x", "--max-variants", "7", "--max-wall-s", "30"])
    assert (bench_args.max_variants, bench_args.max_wall_s) == (7, 30.0)


# ---- one set of rules for Options and the CLI ----------------------------------------------------

# (field, its flag, a value as text) the CLI refuses, and so must Options
REFUSED = [("delta", "--delta", "0"), ("delta", "--delta", str(MAX_DELTA + 1)), ("seed", "--seed", "-1"),
           ("max_sim_s", "--max-sim-s", "nan"), ("max_sim_s", "--max-sim-s", "inf"), ("max_sim_s", "--max-sim-s", "0"),
           ("max_episodes", "--max-episodes", "0"), ("max_variants", "--max-variants", "0"),
           ("max_wall_s", "--max-wall-s", "-1"), ("max_wall_s", "--max-wall-s", "nan"), ("sigma", "--sigma", "0"),
           ("strategy", "--strategy", "nosuch"), ("grid", "--grid", "nosuch"), ("accept", "--accept", "nosuch")]
ACCEPTED = [("delta", "--delta", "1"), ("delta", "--delta", str(MAX_DELTA)), ("max_sim_s", "--max-sim-s", "0.5"),
            ("max_variants", "--max-variants", "1"), ("max_wall_s", "--max-wall-s", "1e-3"),
            ("strategy", "--strategy", "informed-no-probe"), ("grid", "--grid", "code")]


def _value(field: str, text: str):
    if field in ("strategy", "grid", "accept"):
        return text
    return int(text) if field in ("delta", "seed", "max_episodes", "max_variants") else float(text)


@pytest.mark.parametrize("field, flag, text", REFUSED)
def test_options_refuse_what_the_cli_refuses(field, flag, text, capsys):
    with pytest.raises(SystemExit) as e:
        build_parser().parse_args(["run", HEAVY, flag, text])
    assert e.value.code == 2 and flag in capsys.readouterr().err
    with pytest.raises(InputError, match=rf"^Options\({field}="):
        Options(**{field: _value(field, text)})


@pytest.mark.parametrize("field, flag, text", ACCEPTED)
def test_options_accept_what_the_cli_accepts(field, flag, text):
    args = build_parser().parse_args(["run", HEAVY, flag, text])
    assert getattr(Options(**{field: _value(field, text)}), field) == getattr(args, field)


def test_every_field_has_its_rule_and_a_field_set_later_is_held_to_it():
    assert set(OPTION_RULES) == {f.name for f in fields(Options)}
    options = Options()
    with pytest.raises(InputError, match=r"Options\(delta=0\): must be at least 1"):
        options.delta = 0
    with pytest.raises(AttributeError, match="no field `detla`"):
        options.detla = 3
    assert options.delta == 3 and replace(options, max_variants=4).max_variants == 4


def test_options_refuse_an_unknown_planner_before_a_run():
    with pytest.raises(InputError, match="unknown planner `nosuch`"):
        Options(planner="nosuch")


def test_a_nan_budget_no_longer_runs_forever():
    """NaN compares false with everything: as a budget it never ran out."""
    with pytest.raises(InputError, match="must be a number more than 0"):
        Options(max_sim_s=math.nan)


@pytest.mark.parametrize("call, message", [
    (lambda m: Options(delta="3"), r"Options\(delta='3'\): expected an int, not str"),
    (lambda m: Options(incubate=1), r"Options\(incubate=1\): expected True or False"),
    (lambda m: cpsdsl.compile(None), r"compile: expected a Model .*not NoneType"),
    (lambda m: cpsdsl.compile(m, 3), r"novelty: expected a novelty's name or None, not int"),
    (lambda m: cpsdsl.open_world(None), r"open_world: expected a Model"),
    (lambda m: cpsdsl.run(None), r"run: expected a Model"),
    (lambda m: cpsdsl.run(m, options={"delta": 3}), r"run: options must be a cpsdsl.Options, not dict"),
    (lambda m: cpsdsl.load(None), r"load: file: expected str or Path, not NoneType"),
    (lambda m: cpsdsl.loads(b"scenario x"), r"loads: text: expected str, not bytes"),
    (lambda m: cpsdsl.load(HEAVY, path=[3]), r"path: expected str or Path, not int"),
])
def test_a_wrong_typed_api_input_is_named_in_a_type_error(call, message, heavy):
    with pytest.raises(TypeError, match=message):
        call(heavy)


@pytest.fixture(scope="module")
def heavy():
    return cpsdsl.load(HEAVY)


# ---- absurd sizes, refused before any work ---------------------------------------------------------

def test_sweep_points_past_the_cap_are_refused_with_the_size(capsys):
    assert exit_code(["sweep", HEAVY, "--action", "push", "--param", "rate", "--points", "100000000",
                 "--backend", "symbolic", "--rules", RULES]) == 2
    err = capsys.readouterr().err
    assert "argument --points" in err and "100,000,000 points would run 100,000,000 variants" in err
    assert f"at most {MAX_SWEEP_POINTS:,}" in err and "hint:" in err


def test_a_delta_past_the_cap_is_refused_in_run_and_bench(capsys):
    assert exit_code(["run", HEAVY, "--delta", "1000000"]) == 2
    err = capsys.readouterr().err
    assert "argument --delta" in err and "1,000,001 variants of each parameter" in err and f"at most {MAX_DELTA}" in err
    assert exit_code(["bench", HEAVY, "--out", "x", "--delta", "3,1000000"]) == 2
    assert "argument --delta" in capsys.readouterr().err


def test_a_bench_past_the_trial_cap_is_refused_before_it_plans(tmp_path, capsys):
    out = tmp_path / "bench"
    assert exit_code(["bench", HEAVY, "--trials", "10000000", "--out", str(out), "--world-backend", "symbolic",
                 "--rules", RULES]) == 2
    err = capsys.readouterr().err
    assert "--trials 10000000" in err and "plans 10,000,000 trials" in err and f"{MAX_TRIALS:,}" in err
    assert "hint:" in err and not out.exists()
    with pytest.raises(ValueError, match="plans 100,008 trials"):  # the product counts: 8,334 × 3 × 2 × 2
        bench_size(8_334, 3, 2, 2)
    assert bench_size(8_333, 3, 2, 2) == 99_996


# ---- the cost of one observation, however it nests ------------------------------------------------

def crowd(n: int, predicate: str) -> str:
    lines = ["scenario crowd", "use kitchen", "robot panda at (0.0, 0.0)",
             "table at (0.375, 0.0) size (0.55, 0.9) height 0.625"]
    for i in range(n):
        lines += [f"location l{i} = ({0.2 + 0.04 * (i % 10):.2f}, {-0.3 + 0.1 * (i // 10):.2f})",
                  f"entity b{i} : item box(0.02, 0.02, 0.02) mass 0.1 at l{i}"]
    return "\n".join([*lines, predicate, "goal not at(b0, l0)"]) + "\n"


NESTED = "".join(f"exists {v}: item . " for v in "abcdef")


@pytest.mark.parametrize("predicate", [
    f"predicate crowded(o: item) := {NESTED}true",  # no relation under the quantifiers: counted 0, ran for days
    f"predicate crowded(o: item) := {NESTED}not crowded2(o)\npredicate crowded2(o: item) := false",
    "predicate crowded(a: item, b: item, c: item, d: item, e: item, f: item) := true",  # parameters multiply too
    "predicate crowded(o: item) := exists a: item . exists b: item . exists c: item . forall d: location . "
    "exists e: item . near(e, d, 0.1)",
])
def test_nested_quantifiers_are_refused_whatever_their_body(folder, predicate):
    Path("s.cps").write_text(crowd(60, predicate))
    with pytest.raises(LangError) as e:
        cpsdsl.load("s.cps")
    [d] = e.value.diagnostics
    line = crowd(60, predicate).splitlines().index(predicate.splitlines()[0]) + 1
    assert (d.line, d.col) == (line, 11) and "the grounding of `crowded` takes" in d.message
    assert "more than the limit" in d.message and "multiplies the work" in d.hint


def test_a_shallow_quantifier_over_many_entities_stays_allowed(folder):
    Path("s.cps").write_text(crowd(60, "predicate crowded(o: item) := exists a: item . exists b: item . true"))
    assert cpsdsl.load("s.cps").evaluations()["crowded"] == 60 ** 3
