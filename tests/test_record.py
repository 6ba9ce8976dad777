"""Recordings (`cpsdsl run --record`) and replays (`cpsdsl replay`), in real physics.

A recording films every episode and babbled variant into media/ without changing
the run: the same seed gives the same trace and learned domain with and without
it.  The videos are read back with imageio (frame count, size), the index is held
to the contract the HTML report reads, and a replay of a run made without
--record must come out as its trace says, pixel for pixel as the recording did.
The runs are the heavy cover with the informed strategy (solved in two episodes,
three variants, the last one learned) at a small size and frame rate.
"""

import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import imageio.v2 as imageio
import numpy as np
import pytest
from PIL import Image, ImageSequence

from conftest import ROOT, interruptible, records
from test_run_directory import SPEC_TABLES, written_files

pytestmark = pytest.mark.physics

HEAVY = str(ROOT / "scenarios" / "heavy_cover.cps")
FAST = ["--fps", "1", "--size", "64x48"]  # a frame per simulated second: the tests pay for physics, not pictures
RUN = ["run", HEAVY, "--seed", "0", "--strategy", "informed", "--json"]
WALL = {"planning_wall_s", "reset_wall_s", "incubation_wall_s", "wall_s"}
CLIP_KEYS = ["kind", "episode", "action", "verdict", "file", "poster", "frames", "sim_s"]
STEPS_PER_S = 240


def cli(*args, env=None, **kw) -> subprocess.CompletedProcess:
    proc = subprocess.run([sys.executable, "-m", "cpsdsl", *map(str, args)], cwd=ROOT, capture_output=True, text=True,
                          timeout=600, env=env, **kw)
    assert "Traceback" not in proc.stderr, proc.stderr
    return proc


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """The same run twice: filmed, and not."""
    base = tmp_path_factory.mktemp("record")
    for name, extra in (("filmed", ["--record", *FAST]), ("plain", [])):
        proc = cli(*RUN, "--out", base / name, *extra)
        assert proc.returncode == 0, proc.stderr
    return base / "filmed", base / "plain"


def frames_in(sim_s: float, fps: int) -> int:
    """A frame at the start of a clip and one every 1/fps simulated seconds after it."""
    return 1 + round(sim_s * STEPS_PER_S) * fps // STEPS_PER_S


def read_video(path: Path) -> list[np.ndarray]:
    with imageio.get_reader(path) as reader:
        return [np.asarray(frame) for frame in reader]


def test_a_recording_does_not_change_the_run(runs):
    filmed, plain = runs
    assert (filmed / "trace.jsonl").read_bytes() == (plain / "trace.jsonl").read_bytes()
    assert (filmed / "domain.learned.pddl").read_bytes() == (plain / "domain.learned.pddl").read_bytes()
    assert "push_orientation_180" in (plain / "domain.learned.pddl").read_text()  # something was learned
    a, b = (json.loads((d / "summary.json").read_text()) for d in runs)
    assert {k: v for k, v in a.items() if k not in WALL} == {k: v for k, v in b.items() if k not in WALL}
    assert not (plain / "media").exists()


def test_the_index_lists_every_episode_and_variant_in_the_order_they_happened(runs):
    filmed, _ = runs
    index = json.loads((filmed / "media" / "index.json").read_text())
    assert list(index) == ["format", "fps", "size", "clips"]
    assert (index["format"], index["fps"], index["size"]) == (1, 1, [64, 48])
    trace = records(filmed)
    expected = []  # (kind, episode, action, verdict, sim_s) from the trace, in its order
    for r in trace:
        if r["type"] == "episode":
            steps = [a["sim_s"] for a in trace if a["type"] == "action" and a["episode"] == r["episode"]]
            expected.append(("episode", r["episode"], None, None, sum(steps)))
        elif r["type"] == "variant":
            expected.append(("variant", r["episode"], r["aep"].split("(")[0], r["verdict"], r["sim_s"]))
    clips = index["clips"]
    assert all(list(c) == CLIP_KEYS for c in clips)
    assert [(c["kind"], c["episode"], c["action"], c["verdict"]) for c in clips] == [e[:4] for e in expected]
    assert [c["sim_s"] for c in clips] == pytest.approx([e[4] for e in expected], abs=1e-5)
    assert [c["verdict"] for c in clips].count("accepted") == 1 and len(clips) == 2 + 3
    for c in clips:
        assert c["frames"] == frames_in(c["sim_s"], 1)
        assert re.fullmatch(r"media/(episode-\d{3}|variant-\d{4})\.mp4", c["file"])
        assert c["poster"] == c["file"].removesuffix(".mp4") + ".png"


def test_every_clip_is_an_mp4_of_its_frames_and_a_poster_of_the_last(runs):
    filmed, _ = runs
    clips = json.loads((filmed / "media" / "index.json").read_text())["clips"]
    for c in clips:
        frames = read_video(filmed / c["file"])
        assert len(frames) == c["frames"], c["file"]
        assert {f.shape for f in frames} == {(48, 64, 3)}
        poster = imageio.imread(filmed / c["poster"])
        assert poster.shape == (48, 64, 3)
        off = [np.abs(poster.astype(int) - f.astype(int)).mean() for f in (frames[-1], frames[len(frames) // 2])]
        assert off[0] < 6 and off[0] < off[1]  # MP4 is lossy, but the last frame is the poster, mid-push is not
    written = {p.relative_to(filmed).as_posix() for p in (filmed / "media").iterdir()}
    assert written == {"media/index.json"} | {c[k] for c in clips for k in ("file", "poster")}  # no temporary left


def test_the_media_folder_is_as_docs_run_directory_says(runs):
    filmed, plain = runs
    numbered = {re.sub(r"[0-9]+", lambda m: "N" * len(m.group()), name) for name in SPEC_TABLES["Recordings: media/"]}
    assert written_files(filmed) - written_files(plain) == numbered  # as written_files spells them: `.mpN`
    index = json.loads((filmed / "media" / "index.json").read_text())
    assert SPEC_TABLES["Recordings: media//index.json"] == set(index) | set(CLIP_KEYS)


def test_without_ffmpeg_clips_are_animated_gifs(tmp_path):
    env = {**os.environ, "IMAGEIO_FFMPEG_EXE": str(tmp_path / "no-ffmpeg")}  # as when no ffmpeg is found
    proc = cli("run", HEAVY, "--max-episodes", "1", "--no-incubation", "--out", tmp_path / "run", "--record",
               "--fps", "2", "--size", "80x60", "--json", env=env)
    assert proc.returncode == 1 and "recording animated GIFs" in proc.stderr and "cpsdsl[record]" in proc.stderr
    clip, = json.loads((tmp_path / "run" / "media" / "index.json").read_text())["clips"]
    assert clip["file"] == "media/episode-001.gif" and clip["frames"] == frames_in(clip["sim_s"], 2)
    frames = read_video(tmp_path / "run" / clip["file"])
    assert frames[0].shape[:2] == (60, 80) and 1 < len(frames) <= clip["frames"]
    with Image.open(tmp_path / "run" / clip["file"]) as gif:  # GIF merges a still frame into the one before it
        durations = [frame.info["duration"] for frame in ImageSequence.Iterator(gif)]
    assert sum(durations) == clip["frames"] * 1000 / 2  # ... so its time, not its count, is that of the frames


@pytest.fixture
def unfilmed(runs, folder):
    """A copy of the plain run, and its scenario as a file with a comment more (what it says unchanged)."""
    shutil.copytree(runs[1], folder / "run")
    scenario = folder / "heavy_cover.cps"
    scenario.write_text("# a comment changes nothing\n" + Path(HEAVY).read_text())
    return folder / "run", scenario


def test_replay_films_an_episode_and_a_variant_as_the_run_had_them(runs, unfilmed):
    run, scenario = unfilmed
    filmed = json.loads((runs[0] / "media" / "index.json").read_text())["clips"]
    for what, k in (("--episode", "2"), ("--variant", "push_orientation_180")):
        proc = cli("replay", run, what, k, "--scenario", scenario, *FAST)
        assert proc.returncode == 0 and "as the trace has it" in proc.stderr, proc.stderr
    clips = json.loads((run / "media" / "index.json").read_text())["clips"]
    want = [c for c in filmed if c["kind"] == "episode" and c["episode"] == 2 or c["verdict"] == "accepted"]
    assert clips == want and [c["kind"] for c in clips] == ["variant", "episode"]  # in the order of the run
    for c in clips:  # the same pictures: PNG is lossless and byte-stable
        assert (run / c["poster"]).read_bytes() == (runs[0] / c["poster"]).read_bytes()
        assert len(read_video(run / c["file"])) == c["frames"]


def test_replay_refuses_a_changed_scenario_and_a_trace_it_cannot_reproduce(runs, unfilmed):
    run, scenario = unfilmed
    heavier = scenario.read_text().replace("cover.mass = 6.0", "cover.mass = 6.5")
    scenario.write_text(heavier)
    proc = cli("replay", run, "--episode", "1", "--scenario", scenario, *FAST)
    assert proc.returncode == 1 and "changed since the run" in proc.stderr
    trace = run / "trace.jsonl"  # a step that came out otherwise, as the trace tells it
    trace.write_text(trace.read_text().replace('"sim_s": 7.125,', '"sim_s": 7.5,', 1))
    proc = cli("replay", run, "--episode", "1", *FAST)
    assert proc.returncode == 1 and "differs from the trace at push(cover, loc_a)" in proc.stderr
    assert "sim_s 7.125 instead of 7.5" in proc.stderr
    assert not list((run / "media").iterdir())  # nothing kept of a replay that is not the run


def test_recording_needs_a_physics_world_and_replay_needs_a_run(tmp_path):
    proc = cli("run", HEAVY, "--backend", "symbolic", "--record", "--out", tmp_path / "s")
    assert proc.returncode == 2 and "--record: recording films a physics world, pybullet or mujoco" in proc.stderr
    proc = cli("run", HEAVY, "--fps", "5", "--out", tmp_path / "s")
    assert proc.returncode == 2 and "add --record" in proc.stderr
    proc = cli("run", HEAVY, "--record", "--size", "321x240", "--out", tmp_path / "s")
    assert proc.returncode == 2 and "even number" in proc.stderr
    proc = cli("replay", tmp_path / "nothing", "--episode", "1")
    assert proc.returncode == 2 and "no such run directory" in proc.stderr


@pytest.mark.parametrize("signum, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_an_interrupted_recording_saves_the_run_and_only_whole_clips(tmp_path, signum, code):
    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "cpsdsl", *RUN, "--out", str(out), "--record", *FAST], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=interruptible)
    deadline = time.time() + 120
    while time.time() < deadline and not (out / "media" / "index.json").exists():
        time.sleep(0.2)  # the first clip is done: the run is filming the next
    proc.send_signal(signum)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == code and "Traceback" not in err, err
    assert json.loads((out / "summary.json").read_text())["interrupted"] is True
    clips = json.loads((out / "media" / "index.json").read_text())["clips"]
    assert clips and all(len(read_video(out / c["file"])) == c["frames"] for c in clips)
    written = {p.relative_to(out).as_posix() for p in (out / "media").iterdir()}
    assert written == {"media/index.json"} | {c[k] for c in clips for k in ("file", "poster")}


def test_the_python_api_records_as_the_cli_does(tmp_path):
    import cpsdsl

    model, rec = cpsdsl.load(HEAVY), cpsdsl.Recording(fps=1, width=64, height=48)
    options = cpsdsl.Options(seed=0, strategy="informed")
    for kw, message in (({"backend": "symbolic", "out": tmp_path / "s"}, "films a physics world"),
                        ({}, "give `out`"),
                        ({"out": tmp_path / "odd", "record": cpsdsl.Recording(width=321)}, "even number")):
        with pytest.raises(cpsdsl.InputError, match=message):
            cpsdsl.run(model, "heavier", options=options, **{"record": rec, **kw})
    summary = cpsdsl.run(model, "heavier", options=options, record=rec, out=tmp_path / "api")
    index = json.loads((tmp_path / "api" / "media" / "index.json").read_text())
    assert summary["solved"] and len(index["clips"]) == summary["episodes"] + summary["variant_executions"]
    assert all((tmp_path / "api" / c["file"]).is_file() for c in index["clips"])
