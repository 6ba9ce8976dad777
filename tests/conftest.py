"""Every learned domain and problem a run writes in any test is held to the strict
`pddl` package and to cpsdsl's own validator, and Fast Downward plans it (a solved
run's plan uses its success actions), whichever test made the run (issue 9:
learned PDDL once came out with undeclared constants and mistyped parameters).
A run directory is one with a trace.jsonl; recorded fixtures copied into a test's
folder (tests/data/pddl/runs, an old run among them) are not runs of this code."""

import copy
import functools
import hashlib
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
from hypothesis import settings

# The property tests draw the same examples on every run, so CI's verdict is the code's,
# not the draw's; `CPSDSL_HYPOTHESIS=explore pytest ...` searches fresh examples each run
# (how new bugs are found; a failure prints the @reproduce_failure to pin it).
settings.register_profile("repeatable", derandomize=True, database=None, print_blob=True)
settings.register_profile("explore", derandomize=False, print_blob=True)
settings.load_profile(os.environ.get("CPSDSL_HYPOTHESIS", "repeatable"))

# Every test's folder (pytest's, tmp_path's) on a RAM disk where the machine has one: a run fsyncs
# each trace record it appends and each file it writes (cpsdsl/io.py: an interrupted run leaves
# whole records), and on this machine's disk an fsync took 5-7 ms against 0.13 ms in /dev/shm
# (test_symbolic, test_rest and test_run_directory waited 13.75 s of their 2 minutes for 2715 of
# them: docs/results.md).  The files, the renames and the modes are the same; only a power cut,
# which no test makes, would tell them apart.  Set before pytest makes its folder; its own
# clean-up (the last three sessions kept) holds there too.  Not where /dev/shm is small (a
# container's is 64 MiB by default; one session's folders took 55 MB here).
def _roomy(folder: str, need: int = 2 * 2**30) -> bool:
    """`folder` is writable and has `need` bytes free."""
    try:
        st = os.statvfs(folder)
    except OSError:
        return False
    return os.access(folder, os.W_OK) and st.f_bavail * st.f_frsize >= need


if _roomy("/dev/shm"):
    os.environ.setdefault("PYTEST_DEBUG_TEMPROOT", "/dev/shm")


# The modules whose tests take longest, longest first (module totals of the last idle full run's junit,
# docs/results.md "The test suite's time"): with `--dist loadscope` they are handed out first, so
# the last module a worker takes is a short one.  xdist's own order, by number of tests, handed
# these few-test modules out last, and one worker ran the last of them alone.  Only the order
# changes; a module left out keeps xdist's order after these.
LONGEST_FIRST = ("test_cps_agent", "test_bench_ray", "test_cps_rules", "test_pddl_tools", "test_bench",
                 "test_pool", "test_scenario_library", "test_browser", "test_record", "test_planners",
                 "test_informed", "test_motion", "test_sim_physics", "test_knowledge_files", "test_types",
                 "test_exit_codes", "test_lang_errors", "test_cli_manners", "test_mujoco_engines",
                 "test_symbolic", "test_assets", "test_rest_physics", "test_fmt", "test_motion_worlds",
                 "test_repro_hardening")


def pytest_configure(config):
    """Under `--dist loadscope` the modules go out in `longest_first`'s order, not by test count.
    The session (pytest's first process, before any worker starts) compiles cpsdsl's bytecode
    once where PYTHONDONTWRITEBYTECODE is set (as on this machine): Python still reads a
    `__pycache__` it finds, but writes none, so every one of the suite's hundreds of cpsdsl
    processes (CLI runs, bench and pool workers, Ray tasks) compiled the package's modules from
    source again (0.2-0.6 s each; test_repro_hardening's processes spent 10 % less CPU with
    them compiled).  Git ignores `__pycache__`; a stale file is never read (Python checks the
    source's size and mtime)."""
    if getattr(config.option, "dist", "no") == "loadscope":
        config.option.loadscopereorder = False
    if sys.dont_write_bytecode and not hasattr(config, "workerinput"):
        import compileall

        compileall.compile_dir(ROOT / "cpsdsl", quiet=2)


@pytest.hookimpl(wrapper=True)
def pytest_collection(session):
    """While the test modules are collected, pytest keeps their assert-rewritten code in
    `tests/__pycache__` even where PYTHONDONTWRITEBYTECODE is set: rewriting all of them took
    about 10 s of every collection (each worker's, each `-m unit`), and pytest reads what it
    kept whenever the module is unchanged, so the second run of the inner loop skips it."""
    saved, sys.dont_write_bytecode = sys.dont_write_bytecode, False
    try:
        return (yield)
    finally:
        sys.dont_write_bytecode = saved


@pytest.hookimpl(optionalhook=True)
def pytest_configure_node(node):
    """(pytest-xdist, in the controller) Tell each worker to sort its collection: a worker's own
    options say `--dist no`."""
    node.workerinput["longest_first"] = node.config.option.dist == "loadscope"


def longest_first(items) -> None:
    """Sort `items` (stably) by module: those of LONGEST_FIRST in its order, then the others by
    their number of tests, most first (xdist's own order); a module's tests stay in theirs."""
    from collections import Counter

    module = [Path(item.nodeid.split("::")[0]).stem for item in items]
    count = Counter(module)
    rank = {name: i for i, name in enumerate(LONGEST_FIRST)}
    order = sorted(range(len(items)), key=lambda k: (rank.get(module[k], len(rank)), -count[module[k]]))
    items[:] = [items[k] for k in order]


def pytest_addoption(parser):
    parser.addoption("--run-slow", action="store_true", default=False,
                     help="also run the tests marked slow (long physics runs; CPSDSL_SLOW=1 does the same)")


TIERS = ("unit", "integration", "physics")  # README, "Tests": what each may start, checked as it runs


def tier(item) -> str | None:
    """The test's tier: its own marker, else its class's, else its module's `pytestmark`."""
    return next((m.name for m in item.iter_markers() if m.name in TIERS), None)


def one_tier_each(items) -> None:
    """Each test carries its tier as its own marker, and the modules and classes none, so `-m
    unit` selects the unit tests alone: without this, `-m` sees a unit module's `pytestmark`
    on every test in it, and a test marked integration or physics there ran in `-m unit` too."""
    for item in items:
        if not any(m.name in TIERS for m in item.own_markers):
            item.add_marker(tier(item))
    for node in {parent for item in items for parent in item.listchain()[:-1]}:
        node.own_markers[:] = [m for m in node.own_markers if m.name not in TIERS]


@pytest.hookimpl(tryfirst=True)  # before `-m` deselects: it reads the tiers as settled here
def pytest_collection_modifyitems(config, items):
    """Every test has a tier (a module's `pytestmark`, or the test's own marker), so `-m unit`
    is the fast loop.  The default run (CI's) keeps a bounded subset of the end-to-end physics:
    every test not marked slow.  The slow ones (minutes each) run with --run-slow."""
    untiered = sorted({item.location[0] for item in items if tier(item) is None})
    if untiered:
        raise pytest.UsageError(f"tests without a tier ({', '.join(TIERS)}): {', '.join(untiered)}; "
                                f"give the module a `pytestmark = pytest.mark.TIER` (README, Tests)")
    one_tier_each(items)
    if getattr(config, "workerinput", {}).get("longest_first"):
        longest_first(items)  # every worker sorts alike, so their collections stay the same
    if config.getoption("--run-slow") or os.environ.get("CPSDSL_SLOW") == "1":
        return
    skip = pytest.mark.skip(reason="slow: run with --run-slow (or CPSDSL_SLOW=1)")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)

ROOT = Path(__file__).resolve().parents[1]  # the checkout: scenarios/, domains/, docs/ (tests import it from here)


@functools.cache
def _strict_parser(kind: str):
    from pddl.parser.domain import DomainParser
    from pddl.parser.problem import ProblemParser

    return {"domain": DomainParser, "problem": ProblemParser}[kind]()


def _strict(kind: str, source: str | Path):
    """The strict `pddl` package's reading of a domain or problem, from a path or from its text.
    Its grammar is built once: `pddl.parse_domain` builds Lark's tables again for every file
    (0.8 s each, 13 s of collecting test_pddl_validate alone).  The transformer, whose state the
    reading fills (the predicates, constants and types seen), starts afresh for each text, so
    nothing one file declared is taken as declared in the next.  The package sets
    sys.tracebacklimit to 0 when it raises, which would cut every later traceback to one line."""
    text = source.read_text() if isinstance(source, Path) else source
    parser = _strict_parser(kind)
    parser._transformer.__init__()
    try:
        return parser(text)
    finally:
        sys.__dict__.pop("tracebacklimit", None)


def strict_domain(source: str | Path):
    return _strict("domain", source)


def strict_problem(source: str | Path):
    return _strict("problem", source)


def lower_names(longest: int):
    """Hypothesis names `[a-z][a-z0-9_]{0,longest-1}`: the names `st.from_regex` draws, built from
    their two parts instead, which draws them about six times faster (a unit test's whole time)."""
    import string

    from hypothesis import strategies as st

    return st.builds(str.__add__, st.sampled_from(string.ascii_lowercase),
                     st.text(string.ascii_lowercase + string.digits + "_", max_size=longest - 1))


def records(out: Path, kind: str | None = None) -> list[dict]:
    """A run directory's trace records, all of them or those of one type."""
    recs = [json.loads(line) for line in (out / "trace.jsonl").read_text().splitlines()]
    return [r for r in recs if kind is None or r["type"] == kind]


def working_in(folder: Path) -> list[str]:
    """The pids of processes whose working folder is in `folder` (a planner's scratch folder,
    a translator's): what a test that kills something counts to see nothing was left behind."""
    out = []
    for d in Path("/proc").iterdir():
        try:
            if d.name.isdigit() and os.readlink(d / "cwd").startswith(str(folder)):
                out.append(d.name)
        except OSError:
            pass
    return out


def interruptible() -> None:
    """`preexec_fn` for a child a test will Ctrl-C: SIGINT back to its default, since a shell
    starts background jobs with SIGINT ignored and a child would inherit that."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_DFL)



def main_in_process(args: list[str], cwd: Path = ROOT, timeout_s: int = 120) -> subprocess.CompletedProcess:
    """`cpsdsl ARGS` through `cli.main` in this process, from `cwd` (the checkout), stdout and
    stderr captured; an alarm ends a case that hangs.  For the cases whose point is the command
    and not the process: each command keeps a test that starts it as one."""
    import contextlib
    import io
    import signal

    from cpsdsl.cli import main

    def hung(signum, frame):
        raise TimeoutError(f"cpsdsl {' '.join(args)}: still running after {timeout_s} s")

    out, err = io.StringIO(), io.StringIO()
    handlers = {sig: signal.getsignal(sig) for sig in (signal.SIGTERM, signal.SIGALRM)}
    signal.signal(signal.SIGALRM, hung)
    signal.alarm(timeout_s)
    try:
        with contextlib.chdir(cwd), contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = main(args)
            except SystemExit as e:  # argparse's usage errors
                code = e.code
    except TimeoutError as e:
        pytest.fail(str(e))
    finally:
        signal.alarm(0)
        for sig, handler in handlers.items():
            signal.signal(sig, handler)
    return subprocess.CompletedProcess(args, code, out.getvalue(), err.getvalue())


@pytest.fixture
def folder(tmp_path, monkeypatch):
    """A working folder laid out like the repository: `domains/` beside the files a test
    writes (so `use kitchen` resolves), diagnostics labelled relative to it."""
    import shutil

    shutil.copytree(ROOT / "domains", tmp_path / "domains")
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("CPSDSL_PATH", raising=False)
    return tmp_path


@pytest.fixture(scope="session", autouse=True)
def own_temp_folder(tmp_path_factory):
    """The session's temporary files (Fast Downward's scratch folders, a world's saved state, a
    child process's, a Ray cluster's) go to a folder of the session's own in the temp folder, so
    a test that counts what is left there (tests/test_pool.py) sees only its own: with
    pytest-xdist each worker has one, and other programs on the machine write to /tmp too.  A
    short path, not under pytest's: Ray's socket paths under it must stay within 107 bytes."""
    import shutil
    import tempfile

    tmp_path_factory.getbasetemp()  # pytest's own folder stays where it was (see PYTEST_DEBUG_TEMPROOT above)
    folder = Path(tempfile.mkdtemp(prefix="cpsdsl-tests-"))
    saved = os.environ.get("TMPDIR")
    os.environ["TMPDIR"], tempfile.tempdir = str(folder), None
    yield folder
    if saved is None:
        os.environ.pop("TMPDIR", None)
    else:
        os.environ["TMPDIR"] = saved
    tempfile.tempdir = None
    shutil.rmtree(folder, ignore_errors=True)


_factory: list = []  # the session's tmp_path_factory, for `shared_run`'s folders under pytest's own


@pytest.fixture(scope="session", autouse=True)
def session_folders(tmp_path_factory):
    _factory[:] = [tmp_path_factory]
    yield
    _factory.clear()


_shared: dict[tuple, tuple[dict, Path]] = {}  # a run's key -> its summary and run directory, per process


def shared_run(scenario: str | Path, novelty: str | None, options, backend: str = "pybullet",
               rules: str | Path | None = None, into: Path | None = None) -> tuple[dict, Path]:
    """`run_scenario` of (scenario, novelty, options, backend, rules), made once per test process
    and read by every test that asks for the same: a run is a pure function of those (the seed is
    in `options`), so several tests that only read one need not pay for it again; `--dist
    loadscope` keeps a module's tests in one process, so a module's share it.  The summary is a
    copy each time; `into` gets a copy of the run directory, for a test that changes its files or
    reads them from its own folder.  A test of determinism runs again itself, never through here.
    The run lands under pytest's folder, so the after-test checks below hold it like any other."""
    from cpsdsl.cps.run import run_scenario
    from cpsdsl.lang import load

    path = Path(scenario) if Path(scenario).is_absolute() else ROOT / scenario
    rules_path = None if rules is None else (Path(rules) if Path(rules).is_absolute() else ROOT / rules)
    digest = hashlib.sha256(path.read_bytes() + (rules_path.read_bytes() if rules_path else b"")).hexdigest()
    key = (str(path), digest, novelty, repr(options), backend, str(rules_path))
    if key not in _shared:
        out = _factory[0].mktemp(f"shared-{path.stem}")
        world_options = None
        if rules_path is not None:
            from cpsdsl.symbolic.rules import load_rules

            world_options = {"rules": load_rules(rules_path)}
        summary = run_scenario(load(path), novelty, options, out, backend=backend, world_options=world_options)
        _shared[key] = (summary, out)
    summary, out = _shared[key]
    if into is not None:
        import shutil

        out = Path(shutil.copytree(out, into, dirs_exist_ok=True))
    return copy.deepcopy(summary), out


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


_listed: dict[str, tuple[int, tuple[str, ...], bool]] = {}  # folder -> (mtime, its folders, holds a learned domain)
_SETTLED_NS = 2_000_000_000  # a folder changed this recently may change again within its mtime's granularity


def learned_domains(root: Path) -> list[Path]:
    """Every domain.learned.pddl under `root`, as `root.rglob` finds them, without listing again a
    folder listed after an earlier test whose mtime has not moved since (a file created, renamed or
    removed in it moves it; one changed in place is not a new run).  A folder that had changed
    less than `_SETTLED_NS` before it was listed is listed again next time."""
    now = time.time_ns()
    found, stack = [], [str(root)]
    while stack:
        folder = stack.pop()
        try:
            mtime = os.stat(folder).st_mtime_ns
        except OSError:
            _listed.pop(folder, None)
            continue
        entry = _listed.get(folder)
        if entry is None or entry[0] != mtime:
            subfolders, holds = [], False
            try:
                with os.scandir(folder) as it:
                    for e in it:
                        if e.is_dir(follow_symlinks=False):
                            subfolders.append(e.path)
                        elif e.name == "domain.learned.pddl":
                            holds = True
            except OSError:
                continue
            entry = (mtime, tuple(subfolders), holds)
            if now - mtime > _SETTLED_NS:
                _listed[folder] = entry
            else:
                _listed.pop(folder, None)
        if entry[2]:
            found.append(Path(folder, "domain.learned.pddl"))
        stack.extend(entry[1])
    return sorted(found)


_planned: dict[bytes, frozenset[str]] = {}  # digest of a (domain, problem) pair -> its plan's actions
_valid: set[bytes] = set()  # digests of domain texts and (domain, problem) pairs that passed the parsers


@pytest.fixture(autouse=True)
def learned_pddl_is_valid(tmp_path_factory):
    """After each test, every run directory it left (under the session's temp folder) is checked
    once.  Run directories of one scenario and seed hold the same texts, so the parsers and Fast
    Downward see each distinct text once (remembered by digest); each directory's own
    summary is still held to the plan."""
    yield
    problems, _schema_problems[:] = list(_schema_problems), []
    assert not problems, "written files their JSON Schema refuses:\n" + "\n".join(problems)
    from cpsdsl.pddl.planner import plan
    from cpsdsl.pddl.read import read_file
    from cpsdsl.pddl.validate import check_domain, check_problem

    for domain in learned_domains(tmp_path_factory.getbasetemp()):
        if domain in _checked or not domain.with_name("trace.jsonl").exists():
            continue
        _checked.add(domain)
        problem = domain.with_name("problem.learned.pddl")
        domain_text = domain.read_text()
        key = hashlib.sha256(domain_text.encode()).digest()
        if key not in _valid:
            strict_domain(domain)
            check_domain(read_file(domain))
            _valid.add(key)
        if problem.exists():
            problem_text = problem.read_text()
            pair = hashlib.sha256(b"%s\0%s" % (domain_text.encode(), problem_text.encode())).digest()
            if pair not in _valid:
                strict_problem(problem)
                check_problem(read_file(problem), read_file(domain))
                _valid.add(pair)
            summary = domain.with_name("summary.json")
            if summary.exists() and json.loads(summary.read_text()).get("solved"):
                if pair not in _planned:
                    _planned[pair] = frozenset(s.name for s in plan(domain_text, problem_text, search="astar(lmcut())").steps)
                steps = _planned[pair]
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
        import multiprocessing.process

        saved.append((subprocess.Popen, "__init__", subprocess.Popen.__init__))
        subprocess.Popen.__init__ = refuse("started a process", "integration")
        # a worker of multiprocessing's 'spawn' (a bench's trials, a run's rollouts) is a process
        # too, started without subprocess.Popen
        saved.append((multiprocessing.process.BaseProcess, "start", multiprocessing.process.BaseProcess.start))
        multiprocessing.process.BaseProcess.start = refuse("started a process", "integration")
    try:
        yield
    finally:
        for owner, name, value in saved:
            setattr(owner, name, value)
    assert not broken, broken  # even where the code under test caught the failure
