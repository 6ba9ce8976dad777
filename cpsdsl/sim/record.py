"""Recordings: a video of each episode and babbled variant of a physics world (PyBullet's or
MuJoCo's), from the fixed camera.

A `Recorder` films one world into a run directory's `media/`: `start` opens a
clip (its first frame is the world as it is then), the world's step hook
(`PyBulletWorld.watch`) takes a frame every 1/fps simulated seconds, `stop`
closes it: the video renamed into place, a poster (its last frame, PNG), and
`media/index.json` rewritten.  Every file is written atomically, the index
after every clip, so a run killed at any moment leaves complete clips and an
index of exactly those.  `abort` drops an unfinished clip (an interrupted run).

The camera only reads the scene (`render.camera_image`): a recorded world
steps exactly as an unrecorded one, and one that is not watched pays nothing.

The index, read by the HTML report (docs/run-directory.md):
`{"format": 1, "fps": F, "size": [W, H], "clips": [{"kind", "episode", "action",
"verdict", "file", "poster", "frames", "sim_s"}, ...]}`, clips in the order they
happened (an episode, then the variants babbled after it).
"""

from __future__ import annotations

import importlib.util
import json
import os
import re
import shutil
import signal
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from ..diagnostics import InputError
from ..io import AtomicFile, write_atomic
from ..rundir.layout import MEDIA, MEDIA_FORMAT, MEDIA_INDEX

# (the settings are read by the CLI's parser: PyBullet and imageio are imported by the Recorder only)
VIDEO_FORMATS = ("mp4", "gif", "webp")  # mp4 through imageio-ffmpeg; the animated ones through Pillow
DEFAULT_FPS = 10  # frames per simulated second: a babbled variant of ~7 s is ~70 frames, ~50 kB of MP4
DEFAULT_SIZE = (320, 240)
MAX_PIXELS = 8192  # a side of a picture; 50,000 x 50,000 made the renderer abort (std::bad_alloc)
SIDE_RULE = f"an even number from 16 to {MAX_PIXELS}"  # MP4's colour planes are half size


def good_side(v) -> bool:
    """A width or height a clip can have (SIDE_RULE)."""
    return isinstance(v, int) and 16 <= v <= MAX_PIXELS and v % 2 == 0
MAX_FPS = 60  # a frame every 4 physics steps; a picture costs ~50 ms, and the motion is smooth long before
EXTRA = "pip install 'cpsdsl[record]'"
FILMED = ("pybullet", "mujoco")  # the backends with a camera (`render.camera_image`)


@dataclass(frozen=True)
class Recording:
    """How to record: frames per simulated second, picture size, video format."""

    fps: int = DEFAULT_FPS
    width: int = DEFAULT_SIZE[0]
    height: int = DEFAULT_SIZE[1]
    video: str = "mp4"

    def encoder(self, backend: str = "pybullet") -> tuple["Recording", str]:
        """These settings as they can be recorded here, and a note if the format had to change:
        MP4 needs imageio-ffmpeg's encoder, and without one clips are animated GIFs.
        InputError for a world with nothing to film, or naming the extra when imageio is missing."""
        if backend not in FILMED:
            raise InputError(f"recording films a physics world, {' or '.join(FILMED)} (the {backend} world has nothing to show)")
        if self.video not in VIDEO_FORMATS or not 1 <= self.fps <= MAX_FPS or not all(
                map(good_side, (self.width, self.height))):
            raise InputError(f"recording: {self} is not one: fps 1 to {MAX_FPS}, width and height each "
                             f"{SIDE_RULE}, video one of {', '.join(VIDEO_FORMATS)}")
        if importlib.util.find_spec("imageio") is None:
            raise InputError(f"recording needs imageio and imageio-ffmpeg ({EXTRA})")
        if self.video != "mp4" or _ffmpeg():
            return self, ""
        return Recording(self.fps, self.width, self.height, "gif"), \
            f"no ffmpeg for MP4 ({EXTRA}, or set IMAGEIO_FFMPEG_EXE): recording animated GIFs"


def _ffmpeg() -> bool:
    """Is an ffmpeg executable at hand for imageio (the one imageio-ffmpeg ships, or IMAGEIO_FFMPEG_EXE)?"""
    try:
        import imageio_ffmpeg
        exe = imageio_ffmpeg.get_ffmpeg_exe()
    except (ImportError, RuntimeError):
        return False
    return os.path.isfile(exe) and os.access(exe, os.X_OK) or shutil.which(exe) is not None


def clip_name(kind: str, episode: int, variant: int | None = None) -> str:
    """A clip's file name without suffix: `episode-003`, or `variant-0007` (the run's 7th variant)."""
    return f"episode-{episode:03d}" if kind == "episode" else f"variant-{variant:04d}"


def _order(clip: dict) -> tuple[int, int, int]:
    """Where a clip falls in a run: episode N, then the variants babbled after it, in turn."""
    if clip["kind"] == "episode":
        return clip["episode"], 0, 0
    return clip["episode"], 1, int(re.search(r"variant-(\d+)", clip["file"]).group(1))


def read_index(run_dir: Path) -> dict | None:
    """A run directory's media/index.json, or None if it has none; InputError if it is not one."""
    path = run_dir / MEDIA_INDEX
    if not path.exists():
        return None
    try:
        index = json.loads(path.read_text(encoding="utf-8"))
        ok = isinstance(index, dict) and index.get("format") == MEDIA_FORMAT and isinstance(index.get("fps"), int) \
            and isinstance(index.get("size"), list) and len(index["size"]) == 2 and isinstance(index.get("clips"), list)
        if not ok:
            raise ValueError(f"not a media index of format {MEDIA_FORMAT} (format, fps, size, clips)")
        for clip in index["clips"]:
            _order(clip)
    except (OSError, UnicodeDecodeError, ValueError, KeyError, TypeError, AttributeError) as e:
        raise InputError(f"{path}: {' '.join(str(e).split())}; remove media/ to record afresh") from None
    return index


@contextmanager
def _uninterrupted():
    """Ctrl-C and SIGTERM wait until the block is done (then raise as ever), so an encoder is
    never left half started, half fed or half stopped: ffmpeg runs in its own process group,
    and one abandoned mid-way would write its file after the clip was discarded."""
    if not hasattr(signal, "pthread_sigmask"):  # Windows: no signal masks
        yield
        return
    held = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, held)


@dataclass
class _Clip:
    """The clip being filmed: what it shows, its encoder and its latest frame."""

    entry: dict  # its index entry, filled in as it goes
    video: AtomicFile
    writer: object
    t0: float  # the world's clock when it started
    steps: int = 0  # physics steps since
    last: object = None  # the latest frame (RGB array): the poster


class Recorder:
    """Films `world` (a `PyBulletWorld`) into `run_dir`/media/ as `recording` says (see the module docstring).

    `clips` are clips already in the index (a replay adds to them); `on_frame(frames)` hears
    every frame taken (a progress bar)."""

    def __init__(self, world, run_dir: Path, recording: Recording, clips: list[dict] = (),
                 on_frame: Callable[[int], None] | None = None):
        import imageio.v2 as imageio

        from .render import camera_image, png
        from .scene import STEPS_PER_S

        self._imageio, self._camera, self._png, self._per_s = imageio, camera_image, png, STEPS_PER_S
        self.world = world
        self.run_dir = run_dir
        self.rec = recording
        self.clips = list(clips)
        self.on_frame = on_frame
        self.variants = 0  # variants started so far: the number of the latest
        self._clip: _Clip | None = None

    # -- clips ---------------------------------------------------------------------
    def start(self, kind: str, episode: int, action: str | None = None, variant: int | None = None) -> None:
        """Open a clip of an episode or of a variant of `action`; a clip still open is closed first.
        Variants are numbered in the order they start, unless `variant` says which one it is."""
        self.stop()
        if kind == "variant":
            self.variants = variant if variant is not None else self.variants + 1
        name = clip_name(kind, episode, self.variants)
        entry = {"kind": kind, "episode": episode, "action": action, "verdict": None,
                 "file": f"{MEDIA}/{name}.{self.rec.video}", "poster": f"{MEDIA}/{name}.png", "frames": 0, "sim_s": 0.0}
        with _uninterrupted():
            video = AtomicFile(self.run_dir / entry["file"])
            try:
                self._clip = _Clip(entry, video, self._writer_for(video.tmp), self.world.sim_time)
            except BaseException:
                video.discard()
                raise
        self._frame()
        self.world.watch(self._tick)

    def stop(self, verdict: str | None = None) -> dict | None:
        """Close the open clip (`verdict`: what the agent judged a variant) and index it; its entry, or None."""
        clip = self._clip
        if clip is None:
            return None
        self.world.watch(None)
        with _uninterrupted():
            try:
                clip.writer.close()
                clip.video.commit()
            except BaseException:
                self.abort()
                raise
            self._clip = None
            entry = clip.entry
            entry.update(verdict=verdict, sim_s=round(self.world.sim_time - clip.t0, 6))
            write_atomic(self.run_dir / entry["poster"], self._png(clip.last))
            self._add(entry)
        return entry

    def abort(self) -> None:
        """Drop the open clip, if any: its video is removed and nothing is indexed."""
        self.world.watch(None)
        clip, self._clip = self._clip, None
        if clip is None:
            return
        with _uninterrupted():
            try:
                clip.writer.close()  # ffmpeg finishes and exits before its file goes
            except Exception:  # noqa: BLE001 -- an encoder that failed half-way: its file goes all the same
                pass
            finally:
                clip.video.discard()

    # -- frames --------------------------------------------------------------------
    def _tick(self) -> None:
        """After a physics step: a frame when the clip's next 1/fps simulated seconds are up."""
        clip = self._clip
        clip.steps += 1
        if 1 + clip.steps * self.rec.fps // self._per_s > clip.entry["frames"]:
            self._frame()

    def _frame(self) -> None:
        clip = self._clip
        clip.last = self._camera(self.world, self.rec.width, self.rec.height)
        with _uninterrupted():
            try:
                clip.writer.append_data(clip.last)
            except BaseException:
                self.abort()
                raise
        clip.entry["frames"] += 1
        if self.on_frame is not None:
            self.on_frame(clip.entry["frames"])

    def _writer_for(self, path: Path):
        if self.rec.video == "mp4":  # faststart: a browser plays it before it has all of it
            return self._imageio.get_writer(path, format="FFMPEG", mode="I", fps=self.rec.fps, macro_block_size=2,
                                            ffmpeg_log_level="error", output_params=["-movflags", "+faststart"])
        # Pillow's animated GIF or WebP: each frame's duration in milliseconds, looping forever
        return self._imageio.get_writer(path, mode="I", extension=f".{self.rec.video}", duration=1000 / self.rec.fps,
                                        loop=0)

    # -- the index -----------------------------------------------------------------
    def _add(self, entry: dict) -> None:
        """Put a clip in its place in the index (instead of an earlier film of it) and write the index."""
        for old in [c for c in self.clips if _order(c) == _order(entry)]:
            self.clips.remove(old)
            for f in {old["file"], old["poster"]} - {entry["file"], entry["poster"]}:
                (self.run_dir / f).unlink(missing_ok=True)
        self.clips.append(entry)
        self.clips.sort(key=_order)
        index = {"format": MEDIA_FORMAT, "fps": self.rec.fps, "size": [self.rec.width, self.rec.height],
                 "clips": self.clips}
        write_atomic(self.run_dir / MEDIA_INDEX, json.dumps(index, indent=2) + "\n")
