"""A picture of a scene from a fixed camera (TinyRenderer: headless, no GPU)."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pybullet as p

from ..model import Model
from .world import PyBulletWorld

# The picture's camera: in front of the table, to the robot's left, looking at the workspace.
CAMERA_TARGET_AHEAD_M = 0.30  # look-at point this far in front of the arm's base, above the table top
CAMERA_TARGET_UP_M = 0.15
CAMERA_DISTANCE_M = 1.45
CAMERA_YAW_DEG = 50.0
CAMERA_PITCH_DEG = -28.0
CAMERA_FOV_DEG = 50.0
# What a picture may be written as, by its file's suffix: raster formats through Pillow
# (PNG byte-stable: no time stamp, no metadata), vector ones through matplotlib.
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".webp", ".pdf", ".svg")
PILLOW_FORMATS = {".png": "PNG", ".jpg": "JPEG", ".jpeg": "JPEG", ".webp": "WEBP"}


def camera_image(world: PyBulletWorld, width: int = 800, height: int = 600) -> np.ndarray:
    """What the fixed camera sees of `world` now, as an RGB array (height, width, 3); a world with a
    camera of its own (MuJoCo's `picture`, the same shot) takes it itself."""
    own = getattr(world, "picture", None)
    if own is not None:
        return own(width, height)
    model = world.model
    target = (model.robot.x + CAMERA_TARGET_AHEAD_M, model.robot.y, model.table.height + CAMERA_TARGET_UP_M)
    view = p.computeViewMatrixFromYawPitchRoll(
        target, CAMERA_DISTANCE_M, CAMERA_YAW_DEG, CAMERA_PITCH_DEG, 0.0, 2, physicsClientId=world.client
    )
    proj = p.computeProjectionMatrixFOV(CAMERA_FOV_DEG, width / height, 0.05, 5.0, physicsClientId=world.client)
    _, _, rgba, _, _ = p.getCameraImage(
        width, height, view, proj, renderer=p.ER_TINY_RENDERER, flags=p.ER_NO_SEGMENTATION_MASK,
        physicsClientId=world.client,
    )  # no segmentation mask: the same pixels, a tenth faster (recordings take thousands of pictures)
    return np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3]


def render(model: Model, path: str | Path, width: int = 800, height: int = 600) -> Path:
    """Build the settled scene of a world model and write a picture of it to `path`,
    in the format its suffix names (`IMAGE_SUFFIXES`; ValueError for another)."""
    path = Path(path)
    if path.suffix.lower() not in IMAGE_SUFFIXES:
        raise ValueError(f"{path}: a picture is one of {', '.join(IMAGE_SUFFIXES)}, not `{path.suffix or 'no suffix'}`")
    world = PyBulletWorld(model)
    try:
        rgb = camera_image(world, width, height)
    finally:
        world.close()
    path.parent.mkdir(parents=True, exist_ok=True)
    suffix = path.suffix.lower()
    if suffix in PILLOW_FORMATS:
        path.write_bytes(encode(rgb, PILLOW_FORMATS[suffix]))
    else:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        plt.imsave(path, rgb, format=path.suffix[1:].lower().replace("jpg", "jpeg"))
    return path


def png(rgb: np.ndarray) -> bytes:
    """An RGB image as PNG bytes (posters of recordings, `cpsdsl render`)."""
    return encode(rgb, "PNG")


def encode(rgb: np.ndarray, fmt: str) -> bytes:
    """An RGB image in a raster format Pillow writes (PNG, JPEG, WEBP)."""
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(rgb, dtype=np.uint8), "RGB").save(buf, format=fmt)
    return buf.getvalue()
