"""A package a lab can depend on (issue 27): the wheel built from the checkout installs
into a fresh virtual environment and works from there (grammar, domain library, templates,
py.typed and the licence inside), and the citation, the licence and the version agree."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest
import yaml

import cpsdsl
from conftest import ROOT

pytestmark = pytest.mark.physics

KEEP = ("cpsdsl", "grammar", "domains", "pyproject.toml", "README.md", "LICENSE")


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    """The wheel of a copy of the checkout (a build writes build/ and egg-info beside its sources)."""
    src = tmp_path_factory.mktemp("src")
    for name in KEEP:
        path = ROOT / name
        if path.is_dir():
            shutil.copytree(path, src / name, symlinks=True, ignore=shutil.ignore_patterns("__pycache__"))
        else:
            shutil.copy(path, src / name)
    out = tmp_path_factory.mktemp("wheel")
    proc = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--quiet", "-w", str(out), str(src)],
                          capture_output=True, text=True, timeout=600)
    if proc.returncode != 0 and "Could not find a version" in proc.stderr:
        pytest.skip(f"no build backend to be had here: {proc.stderr.strip().splitlines()[-1]}")
    assert proc.returncode == 0, proc.stderr
    (whl,) = out.glob("cpsdsl-*.whl")
    return whl


def test_the_wheel_carries_the_data_the_package_reads(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    for needed in ("cpsdsl/py.typed", "cpsdsl/grammar/cps.lark", "cpsdsl/domains/kitchen.cpsd",
                   "cpsdsl/templates/page.css", "cpsdsl/pddl/templates/domain.pddl.j2",
                   "cpsdsl/templates/new/kitchen.cps.j2", "cpsdsl/templates/new/workshop.rules.yaml.j2",
                   "cpsdsl/schemas/summary.schema.json", "cpsdsl/schemas/trace-record.schema.json"):
        assert needed in names, needed
    assert any(n.endswith(".dist-info/licenses/LICENSE") for n in names)
    meta = next(n for n in names if n.endswith(".dist-info/METADATA"))
    text = zipfile.ZipFile(wheel).read(meta).decode()
    assert "License-Expression: MIT" in text and "Provides-Extra: all" in text


def test_the_wheel_installed_in_a_fresh_venv_checks_compiles_and_runs_outside_the_checkout(wheel, tmp_path):
    """pip installs the wheel into a new virtual environment, and its `cpsdsl` command works there
    from a folder that is not the checkout.  The dependencies come from this test's environment
    by a path (a `.pth` line; no network): its site-packages' own `.pth` files are not run, so the
    editable cpsdsl installed there is not seen, and the import is checked to come from the venv."""
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True, timeout=120)
    python = venv / "bin" / "python"
    subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install", "--no-deps", "--quiet",
                    str(wheel)], check=True, timeout=300)
    site = subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                          capture_output=True, text=True, check=True).stdout.strip()
    deps = [p for p in sys.path if p.endswith("site-packages")]
    (Path(site) / "deps-of-the-test-venv.pth").write_text("\n".join(deps) + "\n")
    work = tmp_path / "work"
    work.mkdir()
    shutil.copy(ROOT / "scenarios" / "heavy_cover.cps", work)  # `use kitchen`: the installed domain library
    shutil.copy(ROOT / "scenarios" / "kitchen.rules.yaml", work)
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "CPSDSL_PATH")}
    where = subprocess.run([str(python), "-c", "import cpsdsl; print(cpsdsl.__file__)"], cwd=work, env=env,
                           capture_output=True, text=True, check=True).stdout
    assert Path(where.strip()).is_relative_to(venv)
    command = venv / "bin" / "cpsdsl"  # the console script pip wrote from [project.scripts]
    for args in (["check", "heavy_cover.cps"], ["compile", "heavy_cover.cps", "--out", "pddl"],
                 ["run", "heavy_cover.cps", "--backend", "symbolic", "--rules", "kitchen.rules.yaml", "--out", "run"]):
        proc = subprocess.run([str(command), *args], cwd=work, env=env, capture_output=True, text=True, timeout=300)
        assert proc.returncode == 0, proc.stderr
    assert "(define (domain" in (work / "pddl" / "domain.pddl").read_text()
    assert proc.stdout.startswith("solved") and (work / "run" / "domain.learned.pddl").is_file()


def test_citation_licence_changelog_and_version_agree():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    citation = yaml.safe_load((ROOT / "CITATION.cff").read_text())
    assert project["version"] == cpsdsl.__version__ == citation["version"]
    assert project["license"] == citation["license"] == "MIT"
    assert (ROOT / "LICENSE").read_text().startswith("MIT License")
    assert citation["cff-version"] == "1.2.0" and citation["authors"] and citation["title"]
    (paper,) = [r for r in citation["references"] if "Behavior Babbling" in r["title"]]
    assert paper["authors"][0]["family-names"] == "Gizzi"
    assert "## Unreleased" in (ROOT / "CHANGELOG.md").read_text()
    extras = project["optional-dependencies"]
    assert extras["all"] == [f"cpsdsl[{','.join(k for k in extras if k not in ('all', 'test'))}]"]
