"""Every learned domain and problem a run writes in any test is held to the strict
`pddl` package and to cpsdsl's own validator, and Fast Downward plans it (a solved
run's plan uses its success actions), whichever test made the run (issue 9:
learned PDDL once came out with undeclared constants and mistyped parameters).
A run directory is one with a trace.jsonl; recorded fixtures copied into a test's
folder (tests/data/pddl/runs, an old run among them) are not runs of this code."""

import json
import os
from pathlib import Path

import pytest
from hypothesis import settings

# The property tests draw the same examples on every run, so CI's verdict is the code's,
# not the draw's; `CPSDSL_HYPOTHESIS=explore pytest ...` searches fresh examples each run
# (how new bugs are found; a failure prints the @reproduce_failure to pin it).
settings.register_profile("repeatable", derandomize=True, database=None, print_blob=True)
settings.register_profile("explore", derandomize=False, print_blob=True)
settings.load_profile(os.environ.get("CPSDSL_HYPOTHESIS", "repeatable"))


def pytest_addoption(parser):
    parser.addoption("--run-slow", action="store_true", default=False,
                     help="also run the tests marked slow (long physics runs; CPSDSL_SLOW=1 does the same)")


TIERS = ("unit", "integration", "physics")  # README, "Tests": what each may start, checked as it runs


def tier(item) -> str | None:
    """The test's tier: its own marker, else its class's, else its module's `pytestmark`."""
    return next((m.name for m in item.iter_markers() if m.name in TIERS), None)


def pytest_collection_modifyitems(config, items):
    """Every test has a tier (a module's `pytestmark`, or the test's own marker), so `-m unit`
    is the fast loop.  The default run (CI's) keeps a bounded subset of the end-to-end physics:
    every test not marked slow.  The slow ones (minutes each) run with --run-slow."""
    untiered = sorted({item.location[0] for item in items if tier(item) is None})
    if untiered:
        raise pytest.UsageError(f"tests without a tier ({', '.join(TIERS)}): {', '.join(untiered)}; "
                                f"give the module a `pytestmark = pytest.mark.TIER` (README, Tests)")
    if config.getoption("--run-slow") or os.environ.get("CPSDSL_SLOW") == "1":
        return
    skip = pytest.mark.skip(reason="slow: run with --run-slow (or CPSDSL_SLOW=1)")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)

ROOT = Path(__file__).resolve().parents[1]  # the checkout: scenarios/, domains/, docs/ (tests import it from here)


def records(out: Path, kind: str | None = None) -> list[dict]:
    """A run directory's trace records, all of them or those of one type."""
    recs = [json.loads(line) for line in (out / "trace.jsonl").read_text().splitlines()]
    return [r for r in recs if kind is None or r["type"] == kind]


def interruptible() -> None:
    """`preexec_fn` for a child a test will Ctrl-C: SIGINT back to its default, since a shell
    starts background jobs with SIGINT ignored and a child would inherit that."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_DFL)



@pytest.fixture
def folder(tmp_path, monkeypatch):
    """A working folder laid out like the repository: `domains/` beside the files a test
    writes (so `use kitchen` resolves), diagnostics labelled relative to it."""
    import shutil

    shutil.copytree(ROOT / "domains", tmp_path / "domains")
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("CPSDSL_PATH", raising=False)
    return tmp_path


_checked: set[Path] = set()
_schema_problems: list[str] = []  # files a run of this process wrote that their JSON Schema refuses


@pytest.fixture(scope="session", autouse=True)
def written_files_follow_their_schemas():
    """Every run directory a test writes in this process is held, as it is written, to the JSON
    Schemas cpsdsl ships (cpsdsl/schemas/): summary.json, each trace record, controllers.yaml.
    Checked there, not by walking folders afterwards, since tests tamper with copies on purpose."""
    import jsonschema
    import yaml

    from cpsdsl import schema
    from cpsdsl.cps import run as run_module

    check = {name: jsonschema.Draft202012Validator(schema.load(name))
             for name in ("summary.schema.json", "trace-record.schema.json", "controllers.schema.json")}
    real = run_module.write_outputs

    def checked(trace, *args, **kwargs):
        real(trace, *args, **kwargs)
        out = trace.out_dir
        if out is None:
            return
        docs = [("summary.json", "summary.schema.json", json.loads((out / "summary.json").read_text()))]
        docs += [(f"trace.jsonl:{i}", "trace-record.schema.json", json.loads(line))
                 for i, line in enumerate((out / "trace.jsonl").read_text().splitlines(), 1)]
        docs.append(("controllers.yaml", "controllers.schema.json", yaml.safe_load((out / "controllers.yaml").read_text())))
        for where, name, doc in docs:
            error = next(iter(check[name].iter_errors(doc)), None)
            if error is not None:
                _schema_problems.append(f"{out / where}: {error.message} (at {list(error.absolute_path)})")

    run_module.write_outputs = checked
    yield
    run_module.write_outputs = real


@pytest.fixture(autouse=True)
def learned_pddl_is_valid(tmp_path_factory):
    yield
    problems, _schema_problems[:] = list(_schema_problems), []
    assert not problems, "written files their JSON Schema refuses:\n" + "\n".join(problems)
    from pddl import parse_domain, parse_problem

    from cpsdsl.pddl.planner import plan
    from cpsdsl.pddl.read import read_file
    from cpsdsl.pddl.validate import check_domain, check_problem

    for domain in sorted(tmp_path_factory.getbasetemp().rglob("domain.learned.pddl")):
        if domain in _checked or not domain.with_name("trace.jsonl").exists():
            continue
        _checked.add(domain)
        problem = domain.with_name("problem.learned.pddl")
        parse_domain(domain)
        d = read_file(domain)
        check_domain(d)
        if problem.exists():
            parse_problem(problem)
            check_problem(read_file(problem), d)
            summary = domain.with_name("summary.json")
            if summary.exists() and json.loads(summary.read_text()).get("solved"):
                steps = {s.name for s in plan(domain.read_text(), problem.read_text(), search="astar(lmcut())").steps}
                assert set(json.loads(summary.read_text())["success_actions"]) <= steps, (domain, steps)


@pytest.fixture(autouse=True)
def tier_is_kept(request):
    """A unit test starts no process (no planner, no CLI, no asset measured in a child) and no
    PyBullet world; an integration test no PyBullet world.  A test that does fails, naming the
    tier to give it, so `-m unit` stays fast and `-m "not physics"` free of physics.  Set up after
    the checks above, so their planning after the test is not held to the test's tier."""
    kind = tier(request.node)
    if kind == "physics":
        yield
        return
    import subprocess

    import pybullet

    broken: list[str] = []

    def refuse(what: str, needs: str):
        def refused(*args, **kwargs):
            broken.append(what)
            pytest.fail(f"a {kind} test {what}: mark it {needs} (tests/conftest.py TIERS)", pytrace=False)
        return refused

    saved = [(pybullet, "connect", pybullet.connect)]
    pybullet.connect = refuse("opened a PyBullet world", "physics")
    if kind == "unit":
        saved.append((subprocess.Popen, "__init__", subprocess.Popen.__init__))
        subprocess.Popen.__init__ = refuse("started a process", "integration")
    try:
        yield
    finally:
        for owner, name, value in saved:
            setattr(owner, name, value)
    assert not broken, broken  # even where the code under test caught the failure
