"""The package's type hints (issue 27): cpsdsl ships `py.typed`, so its public hints must
resolve at run time (`typing.get_type_hints`, which documentation tools, pydantic-style
validators and IDEs call), and the whole package must pass mypy in the mode pyproject.toml
configures."""

import importlib
import inspect
import subprocess
import sys
import types
import typing

import pytest

from conftest import ROOT

pytestmark = pytest.mark.integration

PUBLIC_MODULES = ["cpsdsl", "cpsdsl.up", "cpsdsl.gym", "cpsdsl.rundir"]


def own_hints(cls: type) -> dict:
    """The hints a class declares itself, resolved in its module.  `get_type_hints(cls)` also
    resolves every base class's, and a third-party base may name a class it imports only for
    type checkers (gymnasium.Env's `spec: EnvSpec`): not ours to fix, so not held against us."""
    module = sys.modules[cls.__module__]
    holder = types.SimpleNamespace(__annotations__=dict(cls.__dict__.get("__annotations__", {})),
                                   __globals__=vars(module))
    return typing.get_type_hints(holder)


def hinted(module_name: str):
    """(name, object) for every public function, class and public method of a module's `__all__`."""
    module = importlib.import_module(module_name)
    for name in module.__all__:
        obj = getattr(module, name)
        if inspect.isfunction(obj):
            yield f"{module_name}.{name}", obj
        elif inspect.isclass(obj) and obj.__module__.startswith("cpsdsl"):
            yield f"{module_name}.{name}", obj
            for attr, member in vars(obj).items():
                if attr.startswith("_") and attr != "__init__":
                    continue
                member = getattr(member, "__func__", member)  # classmethod, staticmethod
                member = getattr(member, "fget", member)  # property
                if inspect.isfunction(member):
                    yield f"{module_name}.{name}.{attr}", member


def test_every_public_module_says_what_it_exports():
    for module_name in PUBLIC_MODULES:
        module = importlib.import_module(module_name)
        assert all(hasattr(module, n) for n in module.__all__), module_name


@pytest.mark.parametrize("module_name", PUBLIC_MODULES)
def test_the_public_type_hints_resolve(module_name):
    if module_name == "cpsdsl.up":
        pytest.importorskip("unified_planning")
    if module_name == "cpsdsl.gym":
        pytest.importorskip("gymnasium")
    unresolved, seen = [], 0
    for name, obj in hinted(module_name):
        seen += 1
        try:
            in_package = all(b.__module__.startswith(("cpsdsl", "builtins")) for b in getattr(obj, "__mro__", ()))
            typing.get_type_hints(obj) if in_package else own_hints(obj)
        except Exception as e:  # noqa: BLE001 -- every failure is listed, whatever it is
            unresolved.append(f"{name}: {type(e).__name__}: {e}")
    assert seen and not unresolved, "\n".join(unresolved)


def test_the_api_hints_name_the_real_classes():
    import cpsdsl

    hints = typing.get_type_hints(cpsdsl.run)
    assert hints["model"] is cpsdsl.Model and hints["return"] == dict[str, typing.Any]
    assert typing.get_type_hints(cpsdsl.diff)["return"] is cpsdsl.Report
    assert typing.get_type_hints(cpsdsl.open_world)["return"] is importlib.import_module("cpsdsl.world").World


def test_resolving_the_hints_loads_nothing_heavy():
    """The hints resolve without the scenario language or PDDL's parser: `import cpsdsl`, then
    the API's hints, loads none of lark, yaml, numpy, rich, pybullet."""
    code = """
import inspect, sys, typing, cpsdsl
for name in cpsdsl.__all__:
    if inspect.isfunction(obj := getattr(cpsdsl, name)):
        typing.get_type_hints(obj)
heavy = {m.split(".")[0] for m in sys.modules} & {"numpy", "lark", "yaml", "pybullet", "rich"}
assert not heavy and "cpsdsl.lang" not in sys.modules, heavy
"""
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr


def test_mypy_finds_no_error_in_the_package(tmp_path):
    """mypy over the whole package, in the mode and with the per-module relaxations that
    pyproject.toml's [tool.mypy] sets and explains (a fresh cache: about 40 s)."""
    pytest.importorskip("mypy")
    proc = subprocess.run([sys.executable, "-m", "mypy", "--cache-dir", str(tmp_path / "cache")], cwd=ROOT,
                          capture_output=True, text=True, timeout=600)
    errors = [line for line in proc.stdout.splitlines() if ": error:" in line]
    assert proc.returncode == 0 and not errors, "\n".join(errors[:40]) or proc.stdout + proc.stderr


# ---- typed provenance ----------------------------------------------------------------------------

def test_provenance_read_back_is_typed_and_written_back_the_same():
    from cpsdsl.provenance import Provenance, typed

    written = Provenance("push", ("orientation",), ("120",), "focused", 3, 0)
    assert typed(dict(written.pairs())) == {"parent": "push", "param": "orientation", "value": 120.0,
                                            "mode": "focused", "episode": 3, "seed": 0}
    several = typed(dict(Provenance("push", ("rate", "side"), ("76.5", "left"), "motion").pairs()))
    assert several["param"] == ["rate", "side"] and several["value"] == [76.5, "left"]  # a choice stays a name
    assert typed({"parent": "push", "param": "rate", "value": "7", "mode": "focused", "episode": "x"})["episode"] == "x"


@pytest.fixture(scope="module")
def learned_run(tmp_path_factory):
    import cpsdsl

    out = tmp_path_factory.mktemp("typed") / "heavy"
    cpsdsl.run(cpsdsl.load(ROOT / "scenarios/heavy_cover.cps"), "heavier", options=cpsdsl.Options(seed=0), out=out,
               backend="symbolic", rules=ROOT / "scenarios/kitchen.rules.yaml")
    return out


def test_read_run_and_diff_give_provenance_numbers_as_numbers(learned_run):
    import cpsdsl
    from cpsdsl.pddl.diff import origin
    from cpsdsl.provenance import format_value, parse_comment

    run = cpsdsl.read_run(learned_run)
    emitted = {a.name for a in run.learned_domain.ir.actions}
    learned = next(e for e in run.of_type("learned") if e.action in emitted)
    prov = run.controllers[learned.action]["provenance"]
    assert prov["episode"] == learned.episode and isinstance(prov["episode"], int) and prov["seed"] == 0
    assert prov["value"] == learned.settings[prov["param"]] and isinstance(prov["value"], float)
    assert "episode: '" in (learned_run / "controllers.yaml").read_text()  # the file keeps its text
    report = cpsdsl.diff(learned_run)
    variant = next(v for v in report.variants if v.name == learned.action)
    assert variant.provenance == prov
    action = next(a for a in run.learned_domain.ir.actions if a.name == learned.action)
    raw = next(parse_comment(line) for line in action.comment if parse_comment(line))  # its `; learned:` line
    assert raw["value"] == format_value(prov["value"])  # the file keeps the text, the reader gives the number
    assert origin(variant.provenance) == f"{raw['param']}={raw['value']}, {raw['mode']}, episode {raw['episode']}, seed 0"


# ---- the generated API reference -----------------------------------------------------------------

def test_the_api_reference_is_what_its_script_writes():
    """docs/reference.md is generated from the signatures and docstrings (`python docs/reference.py`):
    a changed signature or docstring without the page regenerated fails here."""
    pytest.importorskip("unified_planning")
    pytest.importorskip("gymnasium")
    import importlib.util

    spec = importlib.util.spec_from_file_location("reference", ROOT / "docs" / "reference.py")
    reference = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(reference)
    text = reference.page()
    assert (ROOT / "docs" / "reference.md").read_text(encoding="utf-8") == text
    import cpsdsl

    for name in cpsdsl.__all__:  # every public name has its entry, with its signature
        assert f"### `cpsdsl.{name}" in text
    assert "### `cpsdsl.run(model: Model, novelty: str | None = None, *, options: Options | None = None" in text
