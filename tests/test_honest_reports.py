"""Reports name the world their numbers come from (issue 27): summary.json's `world`, the run
page's world sentence, and no absolute path of the machine that made the run on the page."""

from __future__ import annotations

import json
import re

import pytest

from cpsdsl.cli import main
from conftest import ROOT

pytestmark = pytest.mark.physics

RULES = ROOT / "scenarios" / "kitchen.rules.yaml"


def test_a_symbolic_run_says_so_with_its_rules_and_its_page_holds_no_absolute_path(tmp_path):
    out = tmp_path / "deep" / "folder" / "run"
    assert main(["run", str(ROOT / "scenarios" / "heavy_cover.cps"), "--backend", "symbolic", "--rules", str(RULES),
                 "--out", str(out), "--report"]) == 0
    world = json.loads((out / "summary.json").read_text())["world"]
    assert world["backend"] == "symbolic" and world["rules_file"] == "kitchen.rules.yaml"
    assert re.fullmatch(r"[0-9a-f]{64}", world["rules_sha256"])
    page = (out / "report.html").read_text()
    assert "World: the symbolic backend" in page and "kitchen.rules.yaml" in page and "not physics" in page
    assert world["rules_sha256"][:12] in page
    for absolute in (str(tmp_path), str(ROOT)):
        assert absolute not in page


def test_the_rules_digest_follows_the_rules_not_the_file_name(tmp_path):
    from cpsdsl.symbolic.rules import load_rules
    from cpsdsl.symbolic.world import SymbolicWorld
    from cpsdsl.lang import load

    model = load(ROOT / "scenarios" / "heavy_cover.cps")
    copy = tmp_path / "other.yaml"
    copy.write_text(RULES.read_text())
    a = SymbolicWorld(model, load_rules(RULES), rules_file=RULES.name).describe()
    b = SymbolicWorld(model, load_rules(copy), rules_file=copy.name).describe()
    c = SymbolicWorld(model, load_rules(RULES)[1:], rules_file=RULES.name).describe()
    assert a["rules_sha256"] == b["rules_sha256"] != c["rules_sha256"]


def test_a_symbolic_bench_never_sets_its_figures_beside_the_papers_without_saying_so(tmp_path, capsys):
    out = tmp_path / "bench"
    assert main(["bench", str(ROOT / "scenarios" / "heavy_cover.cps"), "--trials", "1", "--workers", "1",
                 "--world-backend", "symbolic", "--rules", str(RULES), "--out", str(out)]) == 0
    assert main(["report", str(out)]) == 0
    said = capsys.readouterr().out
    assert "symbolic backend (rules kitchen.rules.yaml)" in said and "NOT comparable" in said
    page = (out / "report.html").read_text()
    assert 'id="world"' in page and "NOT comparable with the paper" in page
    assert json.loads((out / "summary.json").read_text())["world"]["physics"] is False
    for absolute in (str(tmp_path), str(ROOT)):
        assert absolute not in page
