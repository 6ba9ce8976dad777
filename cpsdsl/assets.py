"""Bodies read from files: where an `asset` shape's file is found, whether it loads, how big it is.

`asset("duck_vhacd.urdf", scale=0.8)` names a URDF or an OBJ mesh.  Its file is
looked up as `use` looks up modules, but only in folders the scenario's author
or the installation chose (`search_dirs`): a path is relative, and never leads
out of the folder it is found in, so a scenario cannot make `cpsdsl check` read
any file of the machine.  The same holds for every file the asset names (a
URDF's meshes and textures, an OBJ's `mtllib`, an MTL's texture maps): each is
resolved against the naming file's own folder, never the current directory,
must stay inside the folder the asset was found in, and is in the digest.

Every file is read and checked here before PyBullet sees it (finite numbers,
faces that name existing vertices, bounded counts and scales, collision
geometry present), because PyBullet crashes on some files and silently
misreads others.  The checked body is then loaded in a child process with a
throwaway PyBullet DIRECT client, so a crash of PyBullet is an error at the
shape, not the death of `cpsdsl check` or of the language server: a file
PyBullet refuses is an error with PyBullet's own reason, and the box PyBullet
reports for the loaded body (its collision margin included, as perception sees
it) gives the entity's height and footprint, which layout, the PDDL initial
state and the symbolic backend use like any other shape's.

PyBullet is imported only in that child, so the checking process loads no simulator.
"""

from __future__ import annotations

import ctypes
import hashlib
import html
import json
import math
import os
import re
import shutil
import struct
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass, replace
from functools import lru_cache
from pathlib import Path, PurePath

from .diagnostics import did_you_mean
from .model import Asset

SUFFIXES = (".urdf", ".obj")
HULL_SUFFIX = "_vhacd"  # x_vhacd.obj beside x.obj is its convex decomposition: the collision mesh of x.obj
MESH_SUFFIXES = (".obj", ".stl")  # the meshes a URDF may name: the formats checked here before PyBullet reads them
SCALE_RANGE = (1e-4, 100.0)  # of an asset, and of a URDF's mesh: 0.001 for a mesh in millimetres, 100 for a 2 m body from 2 cm
MAX_LINKS = 128  # of a URDF (a chain of 2,000 links crashes PyBullet)
MAX_VERTICES, MAX_FACES = 200_000, 400_000  # of one mesh
MAX_FILE_BYTES = 64 << 20  # of any file an asset is made of
MEASURE_TIMEOUT_S = 60.0  # for the child process that loads and measures one body
_SCHEME = re.compile(r"^([A-Za-z][A-Za-z0-9+.-]*):(//)?")  # package://, file://, http:, C:
_MAP = re.compile(r"^(map_\w+|bump|disp|decal|refl|norm)$", re.IGNORECASE)  # an MTL statement naming a texture
_NUMBERS = frozenset({"xyz", "rpy", "size", "radius", "length", "scale", "value", "lower", "upper", "effort",
                      "velocity", "damping", "friction", "rgba", "ixx", "ixy", "ixz", "iyy", "iyz", "izz"})
_RESULT = "cpsdsl-measured: "  # the child's answer, one line among what PyBullet prints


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


@dataclass(frozen=True)
class _Body:
    """An asset's files, checked: every file it is made of (itself first), the largest side of its
    collision geometry at scale 1 without PyBullet's margin (m), and for a URDF the text PyBullet
    loads, each file it names by its checked absolute path (so the current directory plays no part)."""

    parts: tuple[Path, ...]
    side: float
    urdf: str | None


def digest(parts: tuple[Path, ...]) -> str:
    """SHA-256 of the file and of every file its body is made of (`_Body.parts`): what the scenario's
    digest holds instead of where the file lay."""
    h = hashlib.sha256(_read(parts[0]))
    for part in sorted(set(parts) - {parts[0]}):
        h.update(_read(part))
    return h.hexdigest()


def find(file: str, scale: float, dirs: list[Path]) -> Asset:
    """The asset `file` at `scale`: found, its files checked, loaded once in PyBullet and measured;
    AssetError if not."""
    path = resolve(file, dirs)
    asset = Asset(file, str(path), digest(_inspect(path, root(file, str(path))).parts), scale)
    return rescaled(asset, scale)


def rescaled(asset: Asset, scale: float) -> Asset:
    """The same file's body at another scale (`duck.size *= 2`), measured again: the collision
    margin in PyBullet's box does not scale with the body."""
    body = _inspect(Path(asset.path), root(asset.file, asset.path))
    mesh = "" if body.urdf else asset.path
    extent, offset = _measure(Path(asset.path).name, body.urdf or "", mesh, asset.sha256, scale)
    return replace(asset, scale=scale, extent=extent, offset=offset)


def side(asset: Asset) -> float:
    """The largest side of the asset's collision geometry at its scale, without the collision margin
    PyBullet adds to its box (which makes a body of any scale look a few millimetres big)."""
    return _inspect(Path(asset.path), root(asset.file, asset.path)).side * asset.scale


def loadable(asset: Asset) -> str:
    """The text of a URDF asset as PyBullet is to load it: each file it names by its checked path."""
    return _inspect(Path(asset.path), root(asset.file, asset.path)).urdf


def root(file: str, path: str) -> Path:
    """The folder an asset's file `file` was found in, from where it was found (`path`)."""
    return Path(path).parents[len(PurePath(file).parts) - 1]


def _inspect(path: Path, base: Path) -> _Body:
    """The body of the asset at `path`, found in `base`, its files checked; AssetError if one is not
    fit for PyBullet."""
    if path.suffix.lower() == ".urdf":
        return _urdf_body(path, base)
    hull = collision_mesh(path)
    lo, hi, mtls = _mesh(path)
    if hull != path:
        lo, hi, hull_mtls = _mesh(hull)
        mtls += hull_mtls
    _solid(hull, lo, hi)
    return _Body((path, *dict.fromkeys([hull, *_materials(mtls, base)])), max(h - v for v, h in zip(lo, hi)), None)


def _urdf_body(path: Path, base: Path) -> _Body:
    """A URDF's body, checked: its numbers finite, at most MAX_LINKS links, collision geometry present
    and sized, its meshes (OBJ or STL, finite, scaled within SCALE_RANGE) inside `base`."""
    data = _read(path)
    try:
        robot = ET.fromstring(data)
    except ET.ParseError as e:  # PyBullet says why in its words, or else expat does
        _measure(path.name, data.decode("utf-8", errors="replace"), "", "", 1.0)
        raise AssetError(f"`{path.name}` is not well-formed XML: {e}") from None
    links, joints = robot.findall("link"), robot.findall("joint")
    if max(len(links), len(joints)) > MAX_LINKS:
        raise AssetError(f"`{path.name}` has {len(links)} links and {len(joints)} joints",
                         expected=f"at most {MAX_LINKS} links", hint="PyBullet crashes on long chains; merge fixed links")
    for el in (e for part in (*links, *joints) for e in part.iter()):
        for key in sorted(_NUMBERS.intersection(el.keys())):
            values = _numbers(path, el, key)
            if el.tag == "mass" and values[0] < 0:
                raise AssetError(f"`{path.name}`: a negative <mass>", expected="a mass of 0 or more (kg)")
    parts, sides, mtls = [path], [], []
    for link in links:
        name = link.get("name", "?")
        for kind in ("collision", "visual"):
            for geometry in (g for el in link.findall(kind) for g in el.findall("geometry")):
                shape = next(iter(geometry), None)
                if shape is None:
                    raise AssetError(f"`{path.name}`, link `{name}`: a <{kind}> <geometry> without a shape",
                                     expected="one of <box>, <cylinder>, <sphere>, <capsule>, <mesh>")
                if shape.tag == "mesh":
                    mesh = _ref(shape.get("filename", ""), path, base, "mesh")
                    if mesh.suffix.lower() not in MESH_SUFFIXES:
                        raise AssetError(f"`{path.name}`, link `{name}`: mesh `{shape.get('filename')}` is not read by "
                                         "cpsdsl", expected=" or ".join(f"a `{s}` mesh" for s in MESH_SUFFIXES))
                    scale = _numbers(path, shape, "scale", (1.0,))
                    scale = scale * 3 if len(scale) == 1 else scale
                    if len(scale) != 3 or not all(SCALE_RANGE[0] <= k <= SCALE_RANGE[1] for k in scale):
                        raise AssetError(f"`{path.name}`, link `{name}`: mesh scale `{shape.get('scale')}` is not physical",
                                         expected=f"factors in [{SCALE_RANGE[0]:g}, {SCALE_RANGE[1]:g}]")
                    lo, hi, more = _mesh(mesh)
                    parts.append(mesh)
                    mtls += more
                    size = [(h - v) * k for v, h, k in zip(lo, hi, scale)]
                    if kind == "collision":
                        _solid(mesh, lo, hi)
                elif shape.tag in ("box", "cylinder", "sphere", "capsule"):
                    size = _primitive(path, shape)
                    if kind == "collision" and not (size and all(v > 0 for v in size)):
                        raise AssetError(f"`{path.name}`, link `{name}`: a <{shape.tag}> of no size",
                                         expected="positive sizes (m)")
                else:
                    raise AssetError(f"`{path.name}`, link `{name}`: <{shape.tag}> is no geometry PyBullet reads",
                                     expected="one of <box>, <cylinder>, <sphere>, <capsule>, <mesh>")
                if kind == "collision":
                    sides.append(max(size))
    if not sides:
        raise AssetError(f"`{path.name}` has no collision geometry: its body would fall through the table",
                         expected="a <collision> with a <geometry> in at least one link")
    parts += _materials(mtls, base)
    for el in robot.iter():
        if "filename" in el.keys():  # the meshes, and the textures of its materials
            el.set("filename", str(_ref(el.get("filename"), path, base, el.tag)))
            parts.append(Path(el.get("filename")))
    return _Body(tuple(dict.fromkeys(parts)), max(sides), ET.tostring(robot, encoding="unicode"))


def _read(path: Path) -> bytes:
    """The bytes of a file an asset is made of, at most MAX_FILE_BYTES of them."""
    size = path.stat().st_size
    if size > MAX_FILE_BYTES:
        raise AssetError(f"`{path.name}` is {size} bytes", expected=f"at most {MAX_FILE_BYTES >> 20} MiB")
    return path.read_bytes()


def _ref(name: str, owner: Path, base: Path, what: str) -> Path:
    """The file `owner` names as `name`: relative to `owner`'s folder, inside `base`; AssetError if it
    is a URL or absolute, leads out of `base` (through `..` or a link), or is not a file."""
    said = f"`{owner.name}` names {what} `{name}`"
    scheme = _SCHEME.match(name)
    if scheme or PurePath(name).is_absolute() or not name:
        raise AssetError(f"{said}: " + (f"a `{scheme.group(0)}` path" if scheme else "an absolute path" if name else
                                        "no path"), expected=f"a path relative to the folder of `{owner.name}`",
                         hint="cpsdsl resolves no packages or URLs, only files beside the asset")
    path = (owner.parent / name).resolve()
    if not path.is_relative_to(base):
        raise AssetError(f"{said}, which leads out of {base}", expected="a file inside the folder the asset is found in")
    if not path.is_file():
        raise AssetError(f"{said}, which is not a file in {owner.parent}")
    return path


def _numbers(path: Path, el: ET.Element, key: str, default: tuple[float, ...] = ()) -> list[float]:
    """The numbers of attribute `key` of `el` (`default` if it has none); AssetError unless finite."""
    text = el.get(key)
    if text is None:
        return list(default)
    try:
        values = [float(w) for w in text.split()]
    except ValueError:
        values = [math.nan]
    if not values or not all(math.isfinite(v) for v in values):
        raise AssetError(f"`{path.name}`: <{el.tag} {key}=\"{text[:40]}\"> is not a finite number",
                         expected="finite numbers")
    return values


def _primitive(path: Path, shape: ET.Element) -> list[float]:
    """The sides of the box around a URDF's <box>, <sphere>, <cylinder> or <capsule> (m)."""
    if shape.tag == "box":
        return _numbers(path, shape, "size")
    d = [2 * r for r in _numbers(path, shape, "radius")]
    length = _numbers(path, shape, "length")
    if shape.tag == "sphere" or not (d and length):
        return d * 3
    return [*d, *d, length[0] + (d[0] if shape.tag == "capsule" else 0.0)]


def _mesh(path: Path) -> tuple[list[float], list[float], list[tuple[Path, str]]]:
    """The box (lo, hi) of a mesh's vertices and the MTL files an OBJ names (with the OBJ), checked
    (`_parse`), parsed once per version of the file."""
    stat = path.stat()
    lo, hi, mtls = _parse(str(path), stat.st_mtime_ns, stat.st_size)
    return list(lo), list(hi), list(mtls)


@lru_cache(maxsize=64)
def _parse(file: str, mtime_ns: int, size: int) -> tuple[tuple[float, ...], tuple[float, ...], tuple[tuple[Path, str], ...]]:
    """`_mesh` of the file: AssetError for a vertex that is not finite, a face that names a vertex the
    file does not hold, or more than MAX_VERTICES vertices or MAX_FACES faces."""
    path = Path(file)
    data = _read(path)
    if path.suffix.lower() == ".stl":
        return _stl(path, data)
    lo, hi, mtls = [math.inf] * 3, [-math.inf] * 3, []
    count, faces = {"v": 0, "vt": 0, "vn": 0}, 0
    for number, line in enumerate(data.decode("utf-8", errors="replace").splitlines(), 1):
        words = line.split()
        key = words[0] if words else ""
        where = f"`{path.name}`, line {number}"
        if key in count:
            try:
                values = [float(w) for w in words[1:4]]
            except ValueError:
                values = []
            if len(values) < (1 if key == "vt" else 3) or not all(math.isfinite(v) for v in values):
                raise AssetError(f"{where}: `{line.strip()[:60]}` is not a finite point",
                                 expected=f"finite numbers: `{key} X Y{'' if key == 'vt' else ' Z'}`")
            count[key] += 1
            if key == "v":
                lo, hi = [min(a, b) for a, b in zip(lo, values)], [max(a, b) for a, b in zip(hi, values)]
        elif key == "f":
            faces += 1
            for corner in words[1:]:
                for kind, index in zip(("v", "vt", "vn"), corner.split("/")):
                    try:
                        i = int(index) if index or kind == "v" else None
                    except ValueError:
                        i = 0
                    if i is not None and not (1 <= i <= count[kind] or -count[kind] <= i <= -1):
                        raise AssetError(f"{where}: face corner `{corner}` names {kind} {index or '?'}, but only "
                                         f"{count[kind]} are given before it", expected="indices of earlier lines")
            if len(words) < 4:
                raise AssetError(f"{where}: a face of {len(words) - 1} corners", expected="at least 3")
        elif key == "mtllib":
            mtls += [(path, name) for name in words[1:]]
        if count["v"] > MAX_VERTICES or faces > MAX_FACES:
            raise AssetError(f"`{path.name}` has more than {MAX_VERTICES} vertices or {MAX_FACES} faces",
                             hint="a coarser mesh (PyBullet collides with its convex hull anyway)")
    return tuple(lo), tuple(hi), tuple(mtls)


def _stl(path: Path, data: bytes):
    """The box of a binary or ASCII STL mesh, its vertices checked as `_mesh` checks an OBJ's."""
    (n,) = struct.unpack_from("<I", data, 80) if len(data) >= 84 else (-1,)
    if len(data) == 84 + 50 * n:
        points = [t[3 * k:3 * k + 3] for t in struct.iter_unpack("<12fH", data[84:]) for k in (1, 2, 3)]
    else:
        points = [tuple(map(float, ln.split()[1:4])) for ln in data.decode("ascii", errors="replace").splitlines()
                  if ln.strip().startswith("vertex") and len(ln.split()) >= 4]
    if len(points) > MAX_VERTICES:
        raise AssetError(f"`{path.name}` has more than {MAX_VERTICES} vertices", hint="a coarser mesh")
    if not all(math.isfinite(v) for pt in points for v in pt):
        raise AssetError(f"`{path.name}` has a vertex that is not finite", expected="finite coordinates")
    return tuple(min(pt[i] for pt in points) if points else math.inf for i in range(3)), \
        tuple(max(pt[i] for pt in points) if points else -math.inf for i in range(3)), ()


def _materials(mtls: list[tuple[Path, str]], base: Path) -> list[Path]:
    """The MTL files the meshes name (a missing one PyBullet skips, and so does this) and the texture
    maps those name, each inside `base`."""
    found = []
    for owner, name in mtls:
        mtl = _ref(name, owner, base, "material library") if (owner.parent / name).is_file() else None
        if mtl is None:
            continue
        found.append(mtl)
        for line in _read(mtl).decode("utf-8", errors="replace").splitlines():
            words = line.split()
            if words and _MAP.match(words[0]) and len(words) > 1:
                found.append(_ref(words[-1], mtl, base, "texture"))
    return found


def _solid(mesh: Path, lo: list[float], hi: list[float]) -> None:
    """AssetError unless a collision mesh spans some length along every axis (PyBullet would
    give a flat or empty one the shape of its margin)."""
    if lo[0] == math.inf:
        return  # no vertices: PyBullet says so, in its words
    flat = [axis for axis, v, h in zip("xyz", lo, hi) if not h - v > 0]
    if flat:
        raise AssetError(f"the collision mesh `{mesh.name}` is flat along {', '.join(flat)}",
                         expected="a solid: vertices spread along x, y and z")


@lru_cache(maxsize=256)
def _measure(name: str, urdf: str, mesh: str, sha: str, scale: float) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """The size of the box of the body as the scene builds it, and its centre relative to the point the
    file's body is loaded at, from a child process (cached per body and scale; `sha` makes a changed
    file a new entry): the `urdf` text, else the OBJ `mesh`.  AssetError with PyBullet's reason if it
    refuses the body, and when it crashes or takes more than MEASURE_TIMEOUT_S."""
    # removed by this process on every exit, Ctrl-C and SIGTERM too, and by the child when it ends (this one killed)
    with tempfile.TemporaryDirectory(prefix="cpsdsl-asset-", ignore_cleanup_errors=True) as tmp:
        if urdf:
            (Path(tmp) / "body.urdf").write_text(urdf, encoding="utf-8")
        package = str(Path(__file__).resolve().parents[1])
        env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, (package, os.environ.get("PYTHONPATH"))))}
        try:
            proc = subprocess.run([sys.executable, "-c", "from cpsdsl.assets import _child; _child()", tmp],
                                  input=json.dumps({"mesh": mesh, "scale": scale}), capture_output=True,
                                  text=True, cwd=tmp, env=env, timeout=MEASURE_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            raise AssetError(f"PyBullet took more than {MEASURE_TIMEOUT_S:g} s loading `{name}`",
                             hint="a simpler body: fewer links, a coarser mesh") from None
    if proc.returncode < 0:
        raise AssetError(f"PyBullet crashed loading `{name}` (signal {-proc.returncode})",
                         hint="the file passed cpsdsl's checks; a simpler body (fewer links, a coarser mesh) may load")
    printed, said, answer = proc.stdout.rpartition(_RESULT)  # its C code may leave a line unfinished
    if proc.returncode or not said:
        raise AssetError(f"PyBullet could not load `{name}` (exit {proc.returncode}): "
                         + (proc.stderr.strip().splitlines() or ["no answer"])[-1][:300])
    answer = json.loads(answer)
    if "refused" in answer:
        raise AssetError(f"PyBullet cannot load `{name}`: " + _reason(printed + "\n" + proc.stderr, answer["refused"]))
    return tuple(answer["extent"]), tuple(answer["offset"])


def _child() -> None:
    """The measuring process (`_measure`): its folder the last argument, the job on stdin, the answer
    a line on stdout; it removes the folder when it ends, so that not even a killed parent leaves it."""
    tmp = sys.argv[-1]
    try:
        job = json.load(sys.stdin)
        import pybullet as p

        client = p.connect(p.DIRECT)
        try:
            answer = dict(zip(("extent", "offset"), _size(p, client, Path(tmp), job["mesh"], job["scale"])))
        except p.error as e:
            answer = {"refused": str(e)}
        ctypes.CDLL(None).fflush(None)  # what PyBullet's C code printed comes before the answer
        print(_RESULT + json.dumps(answer), flush=True)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _size(p, client: int, tmp: Path, mesh: str, scale: float):
    """The size and centre of the body's box (`_measure`).  An OBJ is loaded twice: once to find its
    centre, then as the scene builds it, centred on the link's frame (Bullet's box of a mesh shifted
    off its link's frame is a millimetre larger a side)."""
    if not mesh:
        lo, hi = _box(p, client, p.loadURDF(str(tmp / "body.urdf"), globalScaling=scale, physicsClientId=client))
        return [h - v for v, h in zip(lo, hi)], [(h + v) / 2 for v, h in zip(lo, hi)]
    lo, hi = _box(p, client, _load(p, client, tmp / "as-is.urdf", Path(mesh), scale, (0.0, 0.0, 0.0)))
    centre = tuple((h + v) / 2 for v, h in zip(lo, hi))
    lo, hi = _box(p, client, _load(p, client, tmp / "centred.urdf", Path(mesh), scale, centre))
    return [h - v for v, h in zip(lo, hi)], list(centre)


def _box(p, client: int, body: int):
    """The box (lo, hi) of every link of the body."""
    los, his = zip(*(p.getAABB(body, link, physicsClientId=client)
                     for link in range(-1, p.getNumJoints(body, physicsClientId=client))))
    return [min(v[i] for v in los) for i in range(3)], [max(v[i] for v in his) for i in range(3)]


def _load(p, client: int, urdf: Path, mesh: Path, scale: float, centre: tuple[float, float, float]) -> int:
    """An OBJ's body as the scene builds it: in `mesh_urdf`, written to `urdf` (a new name for each
    load: PyBullet keeps what it read of a file by its name)."""
    urdf.write_text(mesh_urdf("probe", mesh, scale, 1.0, (1.0, 1.0, 1.0), centre, (1.0, 1.0, 1.0, 1.0)))
    body = p.loadURDF(str(urdf), physicsClientId=client)
    if p.getMeshData(body, -1, physicsClientId=client)[0] == 0:  # PyBullet keeps a mesh it could not read, empty
        raise p.error("no vertices in the mesh")
    return body


def _attribute(text: str) -> str:
    """`text` as the value of a double-quoted XML attribute (what xml.sax.saxutils.quoteattr
    does, whose import brings in urllib.request, http.client and ssl: 0.06-0.15 s of every
    command's start)."""
    text = html.escape(text, quote=True)
    for raw, ref in (("\n", "&#10;"), ("\r", "&#13;"), ("\t", "&#9;")):
        text = text.replace(raw, ref)
    return text


def mesh_urdf(name: str, mesh: Path, scale: float, mass: float, inertia: tuple[float, float, float],
              centre: tuple[float, float, float], rgba: tuple[float, ...]) -> str:
    """A one-link URDF around an OBJ mesh, the point `centre` of the mesh (scaled) at the link's
    frame: the mesh drawn as it is and colliding as `collision_mesh`.  The scene builds an OBJ
    asset with it and the checker measures one with it, so what is measured is what is built."""
    def geometry(file: Path) -> str:
        return f'<origin xyz="{" ".join(f"{-c!r}" for c in centre)}" rpy="0 0 0"/>' \
               f'<geometry><mesh filename="{_attribute(str(file))}" scale="{scale!r} {scale!r} {scale!r}"/></geometry>'
    color = " ".join(f"{c:g}" for c in rgba)
    return (f'<?xml version="1.0"?>\n<robot name="{name}">\n  <link name="base">\n'
            f'    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="{mass!r}"/>'
            f'<inertia ixx="{inertia[0]!r}" ixy="0" ixz="0" iyy="{inertia[1]!r}" iyz="0" izz="{inertia[2]!r}"/></inertial>\n'
            f'    <visual>{geometry(mesh)}<material name="{name}_color"><color rgba="{color}"/></material></visual>\n'
            f'    <collision>{geometry(collision_mesh(mesh))}</collision>\n  </link>\n</robot>\n')


def _reason(printed: str, failure: str) -> str:
    """PyBullet's explanation in one line: what it printed, without its source-file headers."""
    lines = [ln.strip().lstrip(": ") for ln in printed.splitlines()]
    lines = [ln for ln in lines if ln and not re.match(r"^b3(Error|Warning|Printf)\[.*\]:?$", ln)
             and not ln.startswith("pybullet build time")]
    text = "; ".join(dict.fromkeys(lines)) or failure
    return text if len(text) <= 300 else text[:300] + "..."
