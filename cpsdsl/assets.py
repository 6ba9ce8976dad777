"""Bodies read from files: where an `asset` shape's file is found, whether it loads, how big it is.

`asset("duck_vhacd.urdf", scale=0.8)` names a URDF or an OBJ mesh.  Its file is
looked up as `use` looks up modules, but only in folders the scenario's author
or the installation chose (`search_dirs`): a path is relative, and never leads
out of the folder it is found in, so a scenario cannot make `cpsdsl check` read
any file of the machine.  The checker loads the file into a throwaway PyBullet
DIRECT client: a file PyBullet refuses is an error at the shape, with
PyBullet's own reason, and the box PyBullet reports for the loaded body (its
collision margin included, as perception sees it) gives the entity's height
and footprint, which layout, the PDDL initial state and the symbolic backend
use like any other shape's.

PyBullet is imported only when a file is measured, so checking a scenario
without assets loads no simulator.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import re
import sys
import tempfile
from contextlib import contextmanager
from dataclasses import replace
from functools import lru_cache
from pathlib import Path, PurePath
from xml.sax.saxutils import quoteattr

from .diagnostics import did_you_mean
from .model import Asset

SUFFIXES = (".urdf", ".obj")
HULL_SUFFIX = "_vhacd"  # x_vhacd.obj beside x.obj is its convex decomposition: the collision mesh of x.obj
_MESH_NAME = re.compile(r'filename\s*=\s*"([^"]+)"')  # the meshes a URDF names


class AssetError(Exception):
    """A file an asset shape cannot use: the message, what was expected, a hint."""

    def __init__(self, message: str, expected: str | None = None, hint: str | None = None):
        super().__init__(message)
        self.message, self.expected, self.hint = message, expected, hint


def data_dir() -> Path:
    """PyBullet's own models (`pybullet_data`), looked in last."""
    import pybullet_data

    return Path(pybullet_data.getDataPath())


def search_dirs(scenario: Path, modules: tuple[Path, ...] = (), extra: tuple[str, ...] = ()) -> list[Path]:
    """Where an asset's file is looked for, in order: the scenario's folder, the folders of the
    modules it uses, `--path` folders, `CPSDSL_PATH` (and then pybullet_data, which `resolve`
    adds: a scenario without assets imports nothing of PyBullet's)."""
    dirs = [scenario.resolve().parent, *(m.resolve().parent for m in modules), *map(Path, extra)]
    dirs += [Path(p) for p in os.environ.get("CPSDSL_PATH", "").split(os.pathsep) if p]
    return list(dict.fromkeys(d.resolve() for d in dirs))


def resolve(file: str, dirs: list[Path]) -> Path:
    """The file `file` names in the first of `dirs`, then pybullet_data, that has it; AssetError
    if it is absolute, leads out of the folder, is neither a URDF nor an OBJ, or is nowhere."""
    dirs = list(dict.fromkeys([*dirs, data_dir().resolve()]))
    where = "looked in: " + ", ".join(str(d) for d in dirs)
    if PurePath(file).is_absolute() or re.match(r"^[A-Za-z]:", file):
        raise AssetError(f"asset file `{file}` is an absolute path", expected="a path relative to the scenario's folder",
                         hint="put the file beside the scenario, or its folder in CPSDSL_PATH; " + where)
    if os.path.normpath(file).split(os.sep)[0] == os.pardir:
        raise AssetError(f"asset file `{file}` leads out of the folders assets are looked up in",
                         expected="a path inside one of them", hint=where)
    if PurePath(file).suffix.lower() not in SUFFIXES:
        raise AssetError(f"asset file `{file}` is neither a URDF nor an OBJ mesh",
                         expected=" or ".join(f"a `{s}` file" for s in SUFFIXES))
    for d in dirs:
        cand = (d / file).resolve()
        if cand.is_file():
            if not cand.is_relative_to(d):
                raise AssetError(f"asset file `{file}` leads out of {d} (through a link)",
                                 expected="a file inside the folder it is found in")
            return cand
    names = [str(p.relative_to(d)) for d in dirs if d.is_dir() for p in d.glob("*") if p.suffix.lower() in SUFFIXES]
    close = did_you_mean(file, names)
    raise AssetError(f"no asset file `{file}`", hint=where + (f"; {close}" if close else ""))


def collision_mesh(mesh: Path) -> Path:
    """The mesh a body from `mesh` (an OBJ) collides with: its convex decomposition where one lies
    beside it (PyBullet makes one convex hull of every part), else its own convex hull."""
    hull = mesh.with_name(mesh.stem + HULL_SUFFIX + mesh.suffix)
    return hull if hull.is_file() else mesh


def digest(path: Path) -> str:
    """SHA-256 of the file and of every file its body is made of (the meshes a URDF names, an OBJ's
    collision mesh): what the scenario's digest holds instead of where the file lay."""
    h = hashlib.sha256(path.read_bytes())
    if path.suffix.lower() == ".urdf":
        parts = [path.parent / n for n in _MESH_NAME.findall(path.read_text(encoding="utf-8", errors="replace"))]
    else:
        parts = [collision_mesh(path)]
    for part in sorted(set(parts) - {path}):
        if part.is_file():
            h.update(part.read_bytes())
    return h.hexdigest()


def find(file: str, scale: float, dirs: list[Path]) -> Asset:
    """The asset `file` at `scale`: found, loaded once in PyBullet and measured; AssetError if not."""
    path = resolve(file, dirs)
    sha = digest(path)
    extent, offset = _measure(str(path), sha, scale)
    return Asset(file, str(path), sha, scale, extent, offset)


def rescaled(asset: Asset, scale: float) -> Asset:
    """The same file's body at another scale (`duck.size *= 2`), measured again: the collision
    margin in PyBullet's box does not scale with the body."""
    extent, offset = _measure(asset.path, asset.sha256, scale)
    return replace(asset, scale=scale, extent=extent, offset=offset)


def root(file: str, path: str) -> Path:
    """The folder an asset's file `file` was found in, from where it was found (`path`)."""
    return Path(path).parents[len(PurePath(file).parts) - 1]


@lru_cache(maxsize=256)
def _measure(path: str, sha: str, scale: float) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """The size of the box of the body as the scene builds it, and its centre relative to the point
    the file's body is loaded at (cached per file and scale; `sha` makes a changed file a new entry).
    An OBJ is loaded twice: once to find its centre, then as the scene builds it, centred on the
    link's frame (Bullet's box of a mesh shifted off its link's frame is a millimetre larger a side)."""
    with _pybullet_says():  # its banner on import
        import pybullet as p

    client = p.connect(p.DIRECT)
    try:
        lo, hi = _box(p, client, Path(path), scale, (0.0, 0.0, 0.0))
        centre = tuple((hi[i] + lo[i]) / 2 for i in range(3))
        if Path(path).suffix.lower() != ".urdf":
            lo, hi = _box(p, client, Path(path), scale, centre)
        return tuple(hi[i] - lo[i] for i in range(3)), centre
    finally:
        p.disconnect(client)


def _box(p, client: int, path: Path, scale: float, centre: tuple[float, float, float]):
    """The box (lo, hi) of every link of the body loaded at the origin; AssetError with PyBullet's
    reason if it cannot be loaded."""
    with _pybullet_says() as said:
        try:
            body, failure = _load(p, client, path, scale, centre), ""
        except p.error as e:
            body, failure = None, str(e)
    if body is None:
        raise AssetError(f"PyBullet cannot load `{path.name}`: " + _reason(said[0], failure))
    los, his = zip(*(p.getAABB(body, link, physicsClientId=client)
                     for link in range(-1, p.getNumJoints(body, physicsClientId=client))))
    return [min(v[i] for v in los) for i in range(3)], [max(v[i] for v in his) for i in range(3)]


def _load(p, client: int, path: Path, scale: float, centre: tuple[float, float, float]) -> int:
    """The body as the scene builds it: a URDF scaled as a whole; an OBJ in `mesh_urdf`."""
    if path.suffix.lower() == ".urdf":
        return p.loadURDF(str(path), globalScaling=scale, physicsClientId=client)
    with tempfile.TemporaryDirectory(prefix="cpsdsl-asset-") as tmp:
        urdf = Path(tmp) / "mesh.urdf"
        urdf.write_text(mesh_urdf("probe", path, scale, 1.0, (1.0, 1.0, 1.0), centre, (1.0, 1.0, 1.0, 1.0)))
        body = p.loadURDF(str(urdf), physicsClientId=client)
    if p.getMeshData(body, -1, physicsClientId=client)[0] == 0:  # PyBullet keeps a mesh it could not read, empty
        raise p.error("no vertices in the mesh")
    return body


def mesh_urdf(name: str, mesh: Path, scale: float, mass: float, inertia: tuple[float, float, float],
              centre: tuple[float, float, float], rgba: tuple[float, ...]) -> str:
    """A one-link URDF around an OBJ mesh, the point `centre` of the mesh (scaled) at the link's
    frame: the mesh drawn as it is and colliding as `collision_mesh`.  The scene builds an OBJ
    asset with it and the checker measures one with it, so what is measured is what is built."""
    def geometry(file: Path) -> str:
        return f'<origin xyz="{" ".join(f"{-c!r}" for c in centre)}" rpy="0 0 0"/>' \
               f'<geometry><mesh filename={quoteattr(str(file))} scale="{scale!r} {scale!r} {scale!r}"/></geometry>'
    color = " ".join(f"{c:g}" for c in rgba)
    return (f'<?xml version="1.0"?>\n<robot name="{name}">\n  <link name="base">\n'
            f'    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="{mass!r}"/>'
            f'<inertia ixx="{inertia[0]!r}" ixy="0" ixz="0" iyy="{inertia[1]!r}" iyz="0" izz="{inertia[2]!r}"/></inertial>\n'
            f'    <visual>{geometry(mesh)}<material name="{name}_color"><color rgba="{color}"/></material></visual>\n'
            f'    <collision>{geometry(collision_mesh(mesh))}</collision>\n  </link>\n</robot>\n')


@contextmanager
def _pybullet_says():
    """What PyBullet's C code prints while loading (its reason for refusing a file), caught instead of
    shown: `said[0]` once the block is over."""
    said: list[str] = []
    with tempfile.TemporaryFile() as tmp:
        sys.stdout.flush()
        sys.stderr.flush()
        saved = os.dup(1), os.dup(2)
        os.dup2(tmp.fileno(), 1)
        os.dup2(tmp.fileno(), 2)
        try:
            yield said
        finally:
            ctypes.CDLL(None).fflush(None)  # C's own buffers, into the file
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            os.close(saved[0])
            os.close(saved[1])
            tmp.seek(0)
            said.append(tmp.read().decode("utf-8", errors="replace"))


def _reason(printed: str, failure: str) -> str:
    """PyBullet's explanation in one line: what it printed, without its source-file headers."""
    lines = [ln.strip().lstrip(": ") for ln in printed.splitlines()]
    lines = [ln for ln in lines if ln and not re.match(r"^b3(Error|Warning|Printf)\[.*\]:?$", ln)
             and not ln.startswith("pybullet build time")]
    text = "; ".join(dict.fromkeys(lines)) or failure
    return text if len(text) <= 300 else text[:300] + "..."
