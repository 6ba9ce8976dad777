"""The house rules of docs/architecture.md, checked: which modules may load which,
and that every registry entry has its implementations.

Imports are measured in a fresh interpreter (`sys.modules` after importing one
module), so a rule breaks as soon as someone adds an import that drags a
stage into another.
"""

import json
import subprocess
import sys

import pytest

from cpsdsl import catalog
from cpsdsl.cps.agent import Options
from cpsdsl.cps import incubate
from cpsdsl.cps.incubate import STRATEGIES, Strategy
from cpsdsl.world import BACKENDS, backend_class

pytestmark = pytest.mark.integration


def loaded_by(module: str) -> set[str]:
    code = f"import json, sys, {module}; print(json.dumps(sorted(m for m in sys.modules if m.startswith('cpsdsl'))))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    return set(json.loads(out)) - {"cpsdsl", module} - {module.rsplit(".", 1)[0]}


LEAVES = {  # a leaf imports nothing else of the project
    "cpsdsl.diagnostics": set(),
    "cpsdsl.relations": set(),
    "cpsdsl.provenance": set(),
    "cpsdsl.io": set(),
    "cpsdsl.lalr": {"cpsdsl.io"},  # the cache file is written whole
    "cpsdsl.events": set(),
    "cpsdsl.model": set(),
    "cpsdsl.catalog": {"cpsdsl.relations"},  # the built-ins: relations live with their implementations
    "cpsdsl.syntax": {"cpsdsl.diagnostics"},  # the lark error translator both readers import, on the wording helpers
}


@pytest.mark.parametrize("module", sorted(LEAVES))
def test_leaf_modules_import_nothing_else_of_the_project(module):
    assert loaded_by(module) == LEAVES[module]


@pytest.mark.parametrize("module", ["cpsdsl.pddl.diff", "cpsdsl.pddl.read", "cpsdsl.pddl.render", "cpsdsl.pddl.validate"])
def test_printing_reading_and_diffing_pddl_need_no_grounding_evaluator_and_no_language(module):
    loaded = loaded_by(module)
    stages = {m.split(".")[1] for m in loaded}
    assert stages <= {"pddl", "diagnostics", "syntax", "lalr", "provenance", "io", "rundir"}, stages
    assert {m for m in loaded if m.startswith("cpsdsl.rundir")} <= {"cpsdsl.rundir", "cpsdsl.rundir.layout"}


@pytest.mark.parametrize("module", ["cpsdsl.rundir.layout", "cpsdsl.rundir.read", "cpsdsl.rundir.write"])
def test_the_run_directory_is_imported_downward_by_everyone(module):
    """Its one home imports only the leaves and PDDL's reader, never the agent, a backend or the language."""
    stages = {m.split(".")[1] for m in loaded_by(module)}
    assert stages <= {"rundir", "io", "events", "diagnostics", "syntax", "lalr", "provenance", "pddl"}, stages


def test_the_language_knows_nothing_of_pddl_the_backends_or_the_agent():
    stages = {m.split(".")[1] for m in loaded_by("cpsdsl.lang.check")}
    assert not stages & {"pddl", "sim", "mujoco", "symbolic", "cps", "bench", "world", "ground"}, stages


def test_pybullet_shares_its_controllers_with_mujoco_but_never_loads_it():
    assert not {m for m in loaded_by("cpsdsl.sim.world") if m.startswith("cpsdsl.mujoco")}


def _installed(backend: str) -> None:
    if backend == "mujoco":
        pytest.importorskip("mujoco", reason="the mujoco backend is an extra: pip install '.[mujoco]'")


@pytest.mark.parametrize("backend", sorted(BACKENDS))
def test_no_backend_knows_the_agent(backend):
    _installed(backend)
    module = BACKENDS[backend].split(":")[0]
    assert not {m for m in loaded_by(module) if m.startswith(("cpsdsl.cps", "cpsdsl.bench", "cpsdsl.lang"))}


@pytest.mark.parametrize("backend", sorted(BACKENDS))
def test_every_backend_implements_every_skill_of_the_catalog(backend):
    _installed(backend)
    world_class = backend_class(backend)
    skills = sys.modules[world_class.__module__.rsplit(".", 1)[0] + (".skills" if backend == "pybullet" else ".world")]
    assert set(skills.SKILLS) == set(catalog.SKILLS)


def test_every_shape_of_the_language_can_be_built_in_pybullet():
    backend_class("pybullet")
    from cpsdsl.sim.scene import URDF

    assert set(URDF) == set(catalog.SHAPES)


@pytest.mark.parametrize("name", sorted(STRATEGIES))
def test_every_strategy_is_built_from_the_options_and_has_the_whole_interface(name):
    strategy = incubate.strategy(Options(strategy=name))
    for method in ("schedule", "variants", "refine", "accept", "promote"):
        assert callable(getattr(strategy, method)), method
    assert strategy.name == name
    assert {m for m in dir(Strategy) if not m.startswith("_")} <= set(dir(strategy))
