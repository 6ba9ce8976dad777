"""A picture of a scene from a fixed camera (TinyRenderer: headless, no GPU)."""

from __future__ import annotations

import struct
import zlib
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
# What a picture may be written as, by its file's suffix: PNG by cpsdsl's own encoder
# (byte-stable), the rest through matplotlib (Pillow for JPEG and WebP).
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".webp", ".pdf", ".svg")


def camera_image(world: PyBulletWorld, width: int = 800, height: int = 600) -> np.ndarray:
    """What the fixed camera sees of `world` now, as an RGB array (height, width, 3)."""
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
    if path.suffix.lower() == ".png":
        path.write_bytes(png(rgb))
    else:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        plt.imsave(path, rgb, format=path.suffix[1:].lower().replace("jpg", "jpeg"))
    return path


def png(rgb: np.ndarray) -> bytes:
    """Encode an RGB image as PNG (zlib only, so no imaging library is needed)."""
    h, w, _ = rgb.shape
    raw = b"".join(b"\x00" + rgb[y].tobytes() for y in range(h))

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    header = struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b"")
