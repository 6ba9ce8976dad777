"""The command behaves as Unix tools do (issue 14, CLI manners): files follow the umask,
`--version`, many files to `check`, output folders created, the picture's format from its
suffix, one-line errors with the documented exit codes, plain unwrapped lines into a pipe,
figures as PDF and SVG too.  (SIGTERM saving a run as Ctrl-C does is in test_cps_agent.)"""

from __future__ import annotations

import json
import os
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import pytest

import cpsdsl
from conftest import ROOT

pytestmark = pytest.mark.integration

HEAVY = str(ROOT / "scenarios" / "heavy_cover.cps")


def cli(*args: str, umask: int | None = None, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "cpsdsl", *args], capture_output=True, text=True, timeout=300,
                          preexec_fn=(lambda: os.umask(umask)) if umask is not None else None, **kw)


@pytest.mark.parametrize("umask, mode", [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
def test_written_files_follow_the_umask(tmp_path, umask, mode):
    out = cli("compile", HEAVY, "--out", str(tmp_path / "pddl"), umask=umask)
    assert out.returncode == 0, out.stderr
    for name in ("domain.pddl", "problem.pddl"):
        assert stat.S_IMODE((tmp_path / "pddl" / name).stat().st_mode) == mode


def test_version():
    out = cli("--version")
    assert out.returncode == 0 and out.stdout.strip() == f"cpsdsl {cpsdsl.__version__}"


def test_check_takes_many_files_and_reports_each(tmp_path):
    bad = tmp_path / "bad.cps"
    bad.write_text(Path(HEAVY).read_text().replace("goal not at(cover, loc_a)", "goal not at(cuver, loc_a)"))
    shutil.copytree(ROOT / "domains", tmp_path / "domains")
    files = [str(p) for p in sorted((ROOT / "scenarios").glob("*.cps"))]
    out = cli("check", *files, str(bad), str(ROOT / "domains" / "kitchen.cpsd"))
    assert out.returncode == 1
    assert [line.split(":")[0] for line in out.stdout.splitlines()] == files + [str(ROOT / "domains" / "kitchen.cpsd")]
    assert f"{bad}:" in out.stderr and "unknown object `cuver`" in out.stderr
    assert cli("check", *files).returncode == 0
    missing = cli("check", files[0], str(tmp_path / "nope.cps"))
    assert missing.returncode == 2 and "nope.cps" in missing.stderr and files[0] in missing.stdout


def test_render_creates_folders_and_writes_the_format_its_suffix_names(tmp_path):
    magic = {".png": b"\x89PNG", ".jpg": b"\xff\xd8\xff", ".pdf": b"%PDF", ".svg": b"<?xml"}
    for suffix, head in magic.items():
        path = tmp_path / "new" / "folder" / f"scene{suffix}"
        out = cli("render", HEAVY, "--out", str(path), "--width", "160", "--height", "120")
        assert out.returncode == 0, out.stderr
        assert path.read_bytes().startswith(head), suffix
    bad = cli("render", HEAVY, "--out", str(tmp_path / "scene.gif"))
    assert bad.returncode == 2 and "not `.gif`" in bad.stderr and len(bad.stderr.strip().splitlines()) == 1


def test_report_of_a_missing_directory_says_so(tmp_path):
    out = cli("report", str(tmp_path / "nonexistent"))
    assert out.returncode == 2 and "no such directory" in out.stderr and "no trials" not in out.stderr


def test_report_writes_figures_as_pdf_and_svg_too(tmp_path):
    row = {"scenario": "heavy_cover", "novelty": "heavier", "delta": 3, "seed": 1, "strategy": "paper", "status": "ok",
           "solved": True, "noe": 1, "episodes": 2, "tac_sim_s": 30.0, "wall_s": 4.0,
           "success_actions": ["push_orientation_90"]}
    (tmp_path / "trials.jsonl").write_text("".join(json.dumps(dict(row, trial=i, noe=i + 1)) + "\n" for i in range(4)))
    out = cli("report", str(tmp_path), "--figures", "png,pdf,svg")
    assert out.returncode == 0, out.stderr
    for stem in ("figure2_noe_tac_by_delta", "figure3_success_actions"):
        for suffix in (".png", ".pdf", ".svg"):
            assert (tmp_path / (stem + suffix)).stat().st_size > 1000
    first = (tmp_path / "figure2_noe_tac_by_delta.svg").read_bytes()
    assert cli("report", str(tmp_path), "--figures", "svg").returncode == 0
    assert (tmp_path / "figure2_noe_tac_by_delta.svg").read_bytes() == first  # undated: the same rows, the same bytes
    bad = cli("report", str(tmp_path), "--figures", "png,gif")
    assert bad.returncode == 2 and "unknown format gif" in bad.stderr


def test_piped_output_is_one_line_per_event(tmp_path):
    """Into a pipe the live view is plain text, never wrapped at 80 columns."""
    out = cli("run", HEAVY, "--backend", "symbolic", "--rules", str(ROOT / "scenarios" / "kitchen.rules.yaml"),
              "--out", str(tmp_path / "run"))
    assert out.returncode == 0, out.stderr
    lines = out.stderr.splitlines()
    assert "\x1b[" not in out.stderr  # no colour codes
    [aeps] = [line for line in lines if "focused incubation (round 1)" in line]
    assert len(aeps) > 80 and all(f"[{p}]" in aeps for p in ("rate", "orientation", "movement_magnitude"))


def test_json_names_the_run_directory(tmp_path):
    out = cli("run", HEAVY, "--backend", "symbolic", "--json", "--out", str(tmp_path / "run"))
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["run_dir"] == str(tmp_path / "run")
    assert "run_dir" not in json.loads((tmp_path / "run" / "summary.json").read_text())  # a run dir knows where it is


# ---- issue 27's manners ---------------------------------------------------------------------------

def test_a_mistyped_option_is_answered_with_the_commands_own_usage():
    out = cli("run", HEAVY, "--bogus")
    assert out.returncode == 2 and out.stderr.startswith("usage: cpsdsl run ")
    assert "unrecognized arguments: --bogus" in out.stderr
    out = cli("check", HEAVY, "--nope")
    assert out.returncode == 2 and out.stderr.startswith("usage: cpsdsl check ")


def test_run_says_its_result_on_stdout_and_its_progress_on_stderr(tmp_path):
    out = cli("run", HEAVY, "--backend", "symbolic", "--rules", str(ROOT / "scenarios/kitchen.rules.yaml"),
              "--out", str(tmp_path / "run"))
    assert out.returncode == 0, out.stderr
    assert out.stdout.splitlines() == [out.stdout.splitlines()[0], f"run directory: {tmp_path / 'run'}"]
    assert out.stdout.startswith("solved after 3 failed episode(s)")
    assert "episode 1 plan: push(cover, loc_a)" in out.stderr and "solved after" not in out.stderr


def test_diff_help_says_what_a_and_b_are():
    out = cli("diff", "--help")
    text = " ".join(out.stdout.split())
    assert "a PDDL domain or problem file, or a run directory" in text and "the file or run directory" in text
    assert "unified: a unified diff" in text


def test_the_bench_table_fits_the_terminal():
    import io

    from rich.console import Console

    from cpsdsl.bench import report as rep

    row = {"scenario": "heavy_cover", "novelty": "heavier", "delta": 3, "seed": 1, "strategy": "informed-no-lookahead",
           "status": "ok", "solved": True, "noe": 1, "episodes": 2, "tac_sim_s": 30.0, "wall_s": 4.0,
           "success_actions": ["push_orientation_90"], "trial": 1, "learned": 2, "learned_emitted": 1}
    summary = rep.summarize([row, {**row, "trial": 2}])
    for width, compact in ((100, True), (400, False)):
        buf = io.StringIO()
        Console(file=buf, width=width, force_terminal=False).print(rep.table(summary, width))
        lines = buf.getvalue().splitlines()
        assert max(map(len, lines)) <= width and ("compact" in buf.getvalue()) == compact
        (body,) = [line for line in lines if "heavy_cover" in line]  # one line a group, names whole
        assert "informed-no-lookahead" in body and "83.1" in body  # the paper's aTAC beside ours
