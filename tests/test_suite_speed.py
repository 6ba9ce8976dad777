"""The suite's own speed-ups in tests/conftest.py (issue 26): the longest modules handed out
first under `--dist loadscope`, a run that several tests read made once per worker, and the
strict `pddl` parser built once."""

from types import SimpleNamespace

import pytest

from cpsdsl.cps.agent import Options
from conftest import LONGEST_FIRST, ROOT, longest_first, shared_run, strict_domain

pytestmark = pytest.mark.unit


def test_every_module_named_longest_first_exists_once():
    assert len(set(LONGEST_FIRST)) == len(LONGEST_FIRST)
    missing = [name for name in LONGEST_FIRST if not (ROOT / "tests" / f"{name}.py").is_file()]
    assert not missing, f"conftest.LONGEST_FIRST names modules that are gone: {missing}"


def test_the_listed_modules_go_first_in_their_order_then_the_others_by_number_of_tests():
    first, second = LONGEST_FIRST[1], LONGEST_FIRST[0]
    ids = ["tests/test_few.py::a", f"tests/{first}.py::x", "tests/test_many.py::a", "tests/test_many.py::b",
           f"tests/{second}.py::y", f"tests/{first}.py::z", "tests/test_many.py::c", "tests/test_few.py::b"]
    items = [SimpleNamespace(nodeid=i) for i in ids]
    longest_first(items)
    assert [i.nodeid for i in items] == [
        f"tests/{second}.py::y", f"tests/{first}.py::x", f"tests/{first}.py::z",
        "tests/test_many.py::a", "tests/test_many.py::b", "tests/test_many.py::c",
        "tests/test_few.py::a", "tests/test_few.py::b"]


@pytest.mark.integration
def test_a_shared_run_is_made_once_and_copied_where_a_test_asks(tmp_path):
    args = ("scenarios/heavy_cover.cps", "heavier", Options(seed=0))
    kw = {"backend": "symbolic", "rules": "scenarios/kitchen.rules.yaml"}
    summary, out = shared_run(*args, **kw)
    stamp = (out / "trace.jsonl").stat().st_mtime_ns
    summary["solved"] = "changed by a test"  # a copy: the next reader sees the run's
    again, same = shared_run(*args, **kw, into=tmp_path / "mine")
    assert again["solved"] is True and same == tmp_path / "mine"
    assert shared_run(*args, **kw)[1] == out and (out / "trace.jsonl").stat().st_mtime_ns == stamp  # not run again
    for name in ("trace.jsonl", "domain.learned.pddl", "summary.json"):
        assert (same / name).read_bytes() == (out / name).read_bytes()
    other, elsewhere = shared_run("scenarios/heavy_cover.cps", "heavier", Options(seed=1), **kw)
    assert elsewhere != out and other["seed"] == 1


def test_the_strict_parser_built_once_forgets_what_the_last_file_declared():
    """The `pddl` package's transformer keeps what a reading declared: a parser used again
    would take `c` as declared in the second domain (measured), which on its own it refuses."""
    declares = ("(define (domain a) (:requirements :strips) (:constants c) (:predicates (p ?x))"
                " (:action go :parameters () :precondition (p c) :effect (not (p c))))")
    undeclared = declares.replace("(domain a)", "(domain b)").replace(" (:constants c)", "")
    assert strict_domain(declares).name == "a"
    with pytest.raises(Exception, match="c"):
        strict_domain(undeclared)
    assert strict_domain(declares).constants  # and the first reads again as it did
