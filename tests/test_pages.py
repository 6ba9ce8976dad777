"""The HTML pages of a run and of a bench (`cpsdsl report`, `cpsdsl run --report`), and the live
view's run line and plain lines.  Runs on the symbolic backend (about a second each); the pages
in a real browser: tests/test_browser.py."""

from __future__ import annotations

import base64
import hashlib
import json
import re
import shutil
import subprocess
import sys
from html import unescape
from pathlib import Path

import pytest

import cpsdsl
from cpsdsl.bench import report as rep
from cpsdsl.bench.rows import record, start_files
from cpsdsl.cli import main
from cpsdsl.pages import RECORD_HINT, write_run_page
from cpsdsl.pddl.diff import compare_domains
from cpsdsl.view import duration, run_line
from conftest import ROOT, records
from test_bench import row

pytestmark = pytest.mark.physics

RULES = ROOT / "scenarios" / "kitchen.rules.yaml"
BURNER = ROOT / "scenarios" / "burner.cps"
HEAVY = ROOT / "scenarios" / "heavy_cover.cps"


def burner_run(out: Path) -> Path:
    """The burner, informed: every kind of record (defocused babbling, refine, look-ahead,
    bound variants, a resolved incubation and a revised precondition) in about a second."""
    summary = cpsdsl.run(cpsdsl.load(BURNER), "needs_button", options=cpsdsl.Options(strategy="informed"),
                         out=out, backend="symbolic", rules=RULES)
    assert summary["solved"]
    return out


@pytest.fixture(scope="module")
def burner(tmp_path_factory) -> Path:
    return burner_run(tmp_path_factory.mktemp("pages") / "burner")


@pytest.fixture
def run_copy(burner, tmp_path) -> Path:
    return Path(shutil.copytree(burner, tmp_path / "burner"))


def record_stand_in(run: Path, still=None) -> list[dict]:
    """A media/ folder as `cpsdsl run --record` writes it, made here: a real H.264 MP4 and PNG
    poster for each episode and each variant of the trace (`still`, a 240 x 320 picture, or a
    plain colour, with a bar that moves), and media/index.json listing them in the order the run
    met them."""
    iio = pytest.importorskip("imageio.v2")
    pytest.importorskip("imageio_ffmpeg")
    import numpy as np

    media = run / "media"
    media.mkdir()
    clips = []
    for n, e in enumerate(r for r in records(run) if r["type"] in ("episode", "variant")):
        kind = "episode" if e["type"] == "episode" else "variant"
        frames = [np.array(still, np.uint8) if still is not None else np.full((240, 320, 3), (60, 90, 160), np.uint8)
                  for _ in range(6)]
        for i, f in enumerate(frames):
            f[228:236, 8:8 + 60 * i] = (255, 200, 0) if kind == "episode" else (200, 80, 255)
        name = f"{kind}-{n:03d}"
        iio.mimwrite(media / f"{name}.mp4", frames, fps=10, codec="libx264", pixelformat="yuv420p")
        iio.imwrite(media / f"{name}.png", frames[0])
        clips.append({"kind": kind, "episode": e["episode"], "action": None, "verdict": e.get("verdict"),
                      "file": f"media/{name}.mp4", "poster": f"media/{name}.png", "frames": 6, "sim_s": 0.6})
    (media / "index.json").write_text(json.dumps({"format": 1, "fps": 10, "size": [320, 240], "clips": clips}))
    return clips


def page(run: Path, out: Path | None = None) -> str:
    return write_run_page(run, out).read_text(encoding="utf-8")


def element(html: str, ident: str) -> str:
    """The markup of the element with id `ident`, up to the next element of its kind with an id."""
    start = html.index(f'id="{ident}"')
    tag = html.rfind("<", 0, start)
    name = re.match(r"<(\w+)", html[tag:]).group(1)
    end = html.find(f"</{name}>", start)
    return html[tag:end]


# ---- a run --------------------------------------------------------------------------------------------

def test_the_run_page_shows_the_whole_run(burner):
    html = page(burner)
    summary = json.loads((burner / "summary.json").read_text())
    run = cpsdsl.read_run(burner)
    # the scenario and its novelty
    assert "burner <span class=\"why\">in</span> needs_button" in html
    assert "the burner only heats once the right button has been pressed" in html
    assert html.count('class="novelty"') >= 2 and "redefine powered(h: heater) := latched pressed(r_btn)" in html
    # each episode on the timeline and with its failure
    episodes = [r["episode"] for r in records(burner, "episode")]
    assert re.findall(r'<a href="#episode-(\d+)"', element(html, "timeline")) == [str(n) for n in episodes]
    failed = [element(html, f"episode-{n}") for n in episodes[:-1]]
    assert all("failed" in e and "a<sub>f</sub> = <code>cook</code>" in e for e in failed)
    assert "badge solved" in element(html, f"episode-{episodes[-1]}")
    # each incubation, its AEP lists and every variant, with its parameter, value and verdict
    for inc in {r["incubation"] for r in records(burner, "incubation")}:
        assert f'id="incubation-{inc}"' in html
    for aeps in records(burner, "aep_list"):
        assert f"round {aeps['round']}</b>" in html and all(f"<code>{a}</code>" in html for a in aeps["aeps"])
    for e in run.of_type("variant"):
        cells = element(html, f"variant-{e.line}")
        assert f"<code>{e.param}</code>" in cells and f">{e.value}<" in cells and f"badge {e.verdict}" in cells
    # the learned actions, the semantic diff and the revised preconditions
    for e in run.of_type("learned"):
        assert f'id="learned-{e.action}"' in html
    diff = compare_domains(run.domain.ir, run.learned_domain.ir, "a", "b")
    assert diff.variants and all(f"<code>+ {v.name}</code>" in html for v in diff.variants)
    revised = element(html, "revised")
    assert "<code>cook</code>" in revised and "<code>powered(h)</code>" in revised
    # the numbers of summary.json
    assert all(f"<code>{k}</code>" in element(html, "summary") for k in summary)
    # not recorded: no video, and how to get them
    assert "<video" not in html and RECORD_HINT in unescape(html)


def test_the_page_is_self_contained_and_only_its_own_script_runs(burner):
    html = page(burner)
    assert not re.search(r"""(src|href)=["']?(https?:)?//""", html)  # nothing from the network
    assert "<link" not in html and html.count("<script>") == 1
    script = html.split("<script>", 1)[1].split("</script>", 1)[0]
    digest = base64.b64encode(hashlib.sha256(script.encode()).digest()).decode()
    csp = re.search(r'http-equiv="Content-Security-Policy" content="([^"]+)"', html).group(1)
    assert f"script-src 'sha256-{digest}'" in csp and "default-src 'none'" in csp


def test_the_same_run_gives_the_same_page_wherever_it_is(burner, tmp_path):
    first = page(burner)
    assert page(burner) == first
    moved = Path(shutil.copytree(burner, tmp_path / "elsewhere" / "burner"))
    assert page(moved) == first  # the directory's name is shown, not where it is
    assert str(tmp_path) not in first and str(burner.parent) not in first


def test_user_text_cannot_inject_markup(folder):
    text = (HEAVY.read_text().replace("scenario heavy_cover", "# <script>alert('comment')</script>\nscenario heavy_cover")
            .replace('"the cover is twelve', '"<img src=x onerror=alert(1)> the cover is twelve'))
    Path("evil.cps").write_text(text)
    cpsdsl.run(cpsdsl.load("evil.cps"), "heavier", out="run", backend="symbolic", rules=RULES)
    summary = json.loads(Path("run/summary.json").read_text())
    Path("run/summary.json").write_text(json.dumps({**summary, "scenario": "<script>alert('name')</script>"}))
    html = page(Path("run"))
    assert "<script>alert" not in html and "<img src=x" not in html
    assert "&lt;script&gt;alert(&#39;comment&#39;)&lt;/script&gt;" in html
    assert "&lt;script&gt;alert(&#39;name&#39;)&lt;/script&gt;" in html
    assert "&lt;img src=x onerror=alert(1)&gt; the cover" in html


def test_recorded_clips_are_embedded_at_their_episode_and_variant(run_copy, tmp_path):
    clips = record_stand_in(run_copy)
    html = page(run_copy)
    run = cpsdsl.read_run(run_copy)
    variants = iter(run.of_type("variant"))
    for c in clips:
        where = element(html, f"episode-{c['episode']}" if c["kind"] == "episode" else f"variant-{next(variants).line}")
        assert (f'<video controls preload="metadata" poster="{c["poster"]}" src="{c["file"]}"') in where
    assert RECORD_HINT not in unescape(html)
    elsewhere = page(run_copy, tmp_path / "pages" / "run.html")  # --out: the links follow the page
    assert f'src="../burner/{clips[0]["file"]}"' in elsewhere


def test_a_clip_the_trace_disagrees_with_is_left_out_and_said(run_copy):
    clips = record_stand_in(run_copy)
    index = run_copy / "media" / "index.json"
    variant = next(i for i, c in enumerate(clips) if c["kind"] == "variant")
    clips[variant]["verdict"] = "rejected" if clips[variant]["verdict"] == "accepted" else "accepted"
    (run_copy / clips[0]["file"]).unlink()
    index.write_text(json.dumps({"format": 1, "fps": 10, "size": [320, 240], "clips": clips}))
    html = page(run_copy)
    assert f"media/index.json: {clips[variant]['file']}: {clips[variant]['verdict']}, but variant 1" in html
    assert f"not found: {clips[0]['file']}" in html
    assert html.count("<video") == len(clips) - 2


@pytest.mark.parametrize("index, said", [
    ("{not json", "not a media index"),
    ('{"format": 2, "clips": []}', "not a media index of format 1"),
    ('{"format": 1, "clips": [{"kind": "episode"}]}', "clip 1: `episode` missing"),
    ('{"format": 1, "clips": [{"kind": "episode", "episode": 1, "action": null, "verdict": null, "file": '
     '"../../etc/passwd", "poster": "media/a.png", "frames": 1, "sim_s": 1}]}', "is not a path under media/"),
])
def test_a_bad_media_index_still_gives_the_page_and_says_why(run_copy, index, said, capsys):
    (run_copy / "media").mkdir()
    (run_copy / "media" / "index.json").write_text(index)
    assert main(["report", str(run_copy)]) == 0
    html = (run_copy / "report.html").read_text()
    assert said in html and "no videos shown" in html and "<video" not in html
    assert str(run_copy) not in html


# ---- the command ----------------------------------------------------------------------------------------

def test_report_tells_a_run_from_a_bench_and_refuses_anything_else(burner, tmp_path, capsys):
    assert main(["report", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "neither a run directory (no trace.jsonl) nor a bench directory (no trials.jsonl)" in err
    assert "Traceback" not in err
    killed = tmp_path / "killed"
    killed.mkdir()
    shutil.copy(burner / "trace.jsonl", killed)
    assert main(["report", str(killed)]) == 2
    assert "not a finished run directory" in capsys.readouterr().err
    assert main(["report", str(burner), "--out", str(tmp_path)]) == 2
    assert "a directory; give the page's file name" in capsys.readouterr().err
    out = tmp_path / "deep" / "run.html"
    assert main(["report", str(burner), "--out", str(out)]) == 0
    assert capsys.readouterr().out == f"wrote {out}\n" and "needs_button" in out.read_text()


def test_a_piped_run_prints_plain_lines_and_its_page(tmp_path):
    """`cpsdsl run ... 2>&1 | cat`: one plain, unwrapped line per event, the run line as each
    episode starts; --report writes the page as the run ends."""
    r = subprocess.run([sys.executable, "-m", "cpsdsl", "run", str(HEAVY), "--backend", "symbolic", "--rules",
                        str(RULES), "--out", str(tmp_path / "run"), "--report"],
                       capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    lines = r.stderr.splitlines()
    assert "\x1b[" not in r.stderr  # no colours, no cursor movement
    assert lines[0].startswith("run: episode 1/60 · NOE 0 · learned 0 · sim 0.0/20000 s · wall ")
    assert any(re.fullmatch(r"run: episode 2/60 · NOE 1 · learned 0 · sim [\d.]+/20000 s · wall .+ · ETA ≤ .+ "
                            r"\(budget\)", x) for x in lines)
    assert "  episode 1 failed: a_f = push(cover, loc_a)" in lines
    assert "    variant push(cover, loc_a)[orientation] = 120.0: accepted" in lines
    assert "  learned push_orientation_120 (focused)" in lines
    assert "  focused incubation (round 1): 3 AEPs  push(cover, loc_a)[movement_magnitude], push(cover, loc_a)[rate], " \
           "push(cover, loc_a)[orientation]" in lines  # longer than 80 columns, not wrapped
    assert re.fullmatch(r"run: episode 4/60 · NOE 3 · learned 2 · sim [\d.]+/20000 s · wall [^·]+", lines[-1])
    result = r.stdout.splitlines()  # the result on stdout, the progress on stderr (issue 27)
    assert result[0].startswith("solved after 3 failed episode(s)")
    assert result[-1] == f"run directory: {tmp_path / 'run'}; page: {tmp_path / 'run' / 'report.html'}"
    assert "push_orientation_120" in (tmp_path / "run" / "report.html").read_text()


def test_the_run_line_estimates_when_the_budget_would_be_spent():
    p = {"episode": 1, "max_episodes": 60, "noe": 0, "learned": 0, "sim_s": 0.0, "max_sim_s": 20000.0}
    assert run_line(p, 0.5) == "episode 1/60 · NOE 0 · learned 0 · sim 0.0/20000 s · wall 0.5 s"  # no pace yet
    p.update(episode=11, noe=10, learned=3, sim_s=500.0)
    assert run_line(p, 100.0).endswith("· wall 1m 40s · ETA ≤ 8m 20s (budget)")  # 10 of 60 episodes in 100 s
    p.update(sim_s=15000.0)
    assert run_line(p, 100.0).endswith("· ETA ≤ 33.3 s (budget)")  # the simulated seconds run out first
    assert "ETA" not in run_line(p, 100.0, eta=False)
    assert (duration(59.94), duration(61), duration(7260)) == ("59.9 s", "1m 01s", "2h 01m")


# ---- a bench ---------------------------------------------------------------------------------------------

def test_the_bench_page_has_table_iv_the_figures_and_every_trial(tmp_path, capsys):
    rows = [row(s, d, i, noe=1 + i % 3, tac=60.0 + 10 * i) for s in ("heavy_cover", "light_cover")
            for d in (3, 5) for i in range(3)] + [row("burner", 3, 0, status="timeout")]
    start_files(tmp_path, [])
    for r in rows:
        record(tmp_path, r)
    (tmp_path / "runs" / "heavy_cover-paper-d3-t0").mkdir(parents=True)
    (tmp_path / "runs" / "heavy_cover-paper-d3-t1").mkdir()
    (tmp_path / "runs" / "heavy_cover-paper-d3-t1" / "report.html").write_text("a run's page")
    out = tmp_path / "pages" / "bench.html"
    assert main(["report", str(tmp_path), "--out", str(out)]) == 0
    assert "Table IV" in capsys.readouterr().out  # the console's table, as before
    assert not (tmp_path / "report.html").exists()  # --out: the page there instead
    html = out.read_text()
    summary = rep.summarize(rows)
    for g in summary["groups"]:
        cells = (("<td>" if c in rep.TEXT_COLUMNS else '<td class="n">') + v + "</td>"
                 for c, v in zip(rep.TABLE_COLUMNS, rep.table_cells(g)))
        assert "".join(cells) in html
    assert "<td class=\"n\">1.23</td>" in html and "<td class=\"n\">83.1</td>" in html  # the paper's, beside ours
    assert html.count('<img src="data:image/svg+xml;base64,') == 2
    trials = html.split('id="trials"', 1)[1]
    assert trials.count("<tr>") == len(rows) + 1 and 'class="sortable"' in trials
    assert '<a href="../runs/heavy_cover-paper-d3-t0/"><code>heavy_cover-paper-d3-t0</code></a>' in trials
    assert '<a href="../runs/heavy_cover-paper-d3-t1/report.html">' in trials
    assert "<code>heavy_cover-paper-d3-t2</code></td>" in trials  # no run directory: no link
    assert 'data-sort="70.0"' in trials and "killed after 9 s" in trials
    assert str(tmp_path) not in html
