"""A user's folder of objects: which files are parts, what each is called, and URDF parts.

The folder given is a flat set: every .urdf in it is a part, and so is every .obj / .stl that no
URDF names (by its file stem, as before). Below it, each subfolder is searched in turn:

- a subfolder with exactly one .urdf is one part, named after the subfolder; every mesh in it
  and below it is that URDF's own (pybullet_data's ``random_urdfs/100/100.urdf``);
- otherwise its meshes are parts, except that a ``model.obj`` or ``textured.obj`` (YCB, Google
  Scanned Objects), or the .obj of one stem saved in several formats, stands for the folder alone;
- a subfolder whose whole tree yields one part names that part after itself (the topmost such
  folder: ``Mug/meshes/model.obj`` is ``Mug``).

A mesh that a URDF names (``<mesh filename=...>``) is never a part of its own. Names stay unique:
where several parts would share one, each of them takes its path relative to the folder given
(``ycb/002_master_chef_can/google_16k`` is ``002_master_chef_can/google_16k``), and the file's
own path with its suffix where even that is shared (``a.obj`` and ``a.stl`` side by side).
Folders whose name starts with ``.`` or ``__`` are not searched.
"""

from __future__ import annotations

import warnings
import xml.etree.ElementTree as ET
import zlib
from collections import Counter
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from fagl_bench.errors import ObjectSetError
from fagl_bench.sim.kinds import (
    MESH_SUFFIXES,
    STEEL_FRICTION,
    ObjectKind,
    UnusableObject,
    cache_dir,
    load_user_mesh,
)

PREFERRED_MESHES = ("model.obj", "textured.obj")
PART_SUFFIXES = (*MESH_SUFFIXES, ".urdf")


@dataclass(frozen=True)
class Candidate:
    """A file that will be one part, its name, and the longer names that tell it apart."""

    file: Path
    name: str
    rel: str  # path relative to the folder given, without suffix (a folder's own path for a folder part)


def find_parts(root: Path) -> list[Candidate]:
    """The parts in `root` and its subfolders, in file-path order, with unique names."""
    folders = _folders(root)
    urdfs = [f for folder in folders for f in _part_files(folder) if f.suffix.lower() == ".urdf"]
    claimed = {mesh for urdf in urdfs for mesh in urdf_meshes(urdf)}
    found = sorted(_scan(root, root, claimed, frozenset()), key=lambda c: c.file)
    return _unique(found, root)


def _subfolders(folder: Path, ancestors: frozenset[Path]) -> list[Path]:
    """Subfolders to search (links followed, but never back into a folder above)."""
    subs = [d for d in sorted(folder.iterdir()) if d.is_dir() and not d.name.startswith((".", "__"))]
    return [d for d in subs if d.resolve() not in ancestors | {folder.resolve()}]


def _folders(folder: Path, ancestors: frozenset[Path] = frozenset()) -> list[Path]:
    inner = ancestors | {folder.resolve()}
    return [folder] + [f for sub in _subfolders(folder, ancestors) for f in _folders(sub, inner)]


def _part_files(folder: Path) -> list[Path]:
    return [f for f in sorted(folder.iterdir()) if f.suffix.lower() in PART_SUFFIXES and f.is_file()]


def _scan(folder: Path, root: Path, claimed: set[Path], ancestors: frozenset[Path]) -> list[Candidate]:
    top = folder == root
    files = _part_files(folder)
    urdfs = [f for f in files if f.suffix.lower() == ".urdf"]
    meshes = [f for f in files if f.suffix.lower() != ".urdf" and f.resolve() not in claimed]
    rel = folder.relative_to(root).as_posix()
    if not top and len(urdfs) == 1:
        return [Candidate(urdfs[0], folder.name, rel)]
    own = sorted(urdfs + meshes) if top or urdfs else _object_meshes(meshes)
    found = [Candidate(f, f.stem, f.relative_to(root).with_suffix("").as_posix()) for f in own]
    inner = ancestors | {folder.resolve()}
    for sub in _subfolders(folder, ancestors):
        found += _scan(sub, root, claimed, inner)
    if not top and len(found) == 1:
        return [replace(found[0], name=folder.name, rel=rel)]
    return found


def _object_meshes(meshes: list[Path]) -> list[Path]:
    """The meshes of a subfolder without a URDF that are parts (one where it ships one object)."""
    for preferred in PREFERRED_MESHES:
        hits = [m for m in meshes if m.name.lower() == preferred]
        if hits:
            return hits[:1]
    if len(meshes) > 1 and len({m.stem for m in meshes}) == 1:  # one object in several formats
        return ([m for m in meshes if m.suffix.lower() == ".obj"] or meshes)[:1]
    return meshes


def _unique(found: list[Candidate], root: Path) -> list[Candidate]:
    names = Counter(c.name for c in found)
    found = [c if names[c.name] == 1 else replace(c, name=c.rel) for c in found]
    names = Counter(c.name for c in found)
    found = [c if names[c.name] == 1 else replace(c, name=c.file.relative_to(root).as_posix()) for c in found]
    shared = sorted(n for n, count in Counter(c.name for c in found).items() if count > 1)
    if shared:  # cannot happen for files of one tree: a last guard
        raise ObjectSetError(f"{root}: two parts share the name {shared[0]!r}")
    return found


# --- URDF parts -----------------------------------------------------------------------------------


def _locate(base: Path, filename: str) -> Path | None:
    """The file a URDF's ``filename`` attribute names (relative, absolute, file:// or package://)."""
    name = filename.removeprefix("file://")
    tries = [Path(name)] if Path(name).is_absolute() else [base / name]
    if name.startswith("package://"):
        rest = Path(name.removeprefix("package://"))
        tries = [d / r for d in (base, *list(base.parents)[:3]) for r in (rest, Path(*rest.parts[1:]))]
    return next((t.resolve() for t in tries if t.is_file()), None)


def urdf_meshes(urdf: Path) -> set[Path]:
    """The mesh files a URDF names, resolved (none if it is not readable XML)."""
    try:
        tree = ET.parse(urdf)
    except (ET.ParseError, OSError):
        return set()
    found = (_locate(urdf.parent, m.get("filename", "")) for m in tree.iter("mesh") if m.get("filename"))
    return {f for f in found if f is not None}


def _origin(element: ET.Element) -> tuple[np.ndarray, np.ndarray]:
    from scipy.spatial.transform import Rotation

    origin = element.find("origin")
    xyz = np.zeros(3) if origin is None else np.array([float(v) for v in origin.get("xyz", "0 0 0").split()])
    rpy = np.zeros(3) if origin is None else np.array([float(v) for v in origin.get("rpy", "0 0 0").split()])
    return xyz, Rotation.from_euler("xyz", rpy).as_matrix()  # URDF rpy: about fixed x, then y, then z


def _set_origin(element: ET.Element, xyz: np.ndarray, rot: np.ndarray) -> None:
    from scipy.spatial.transform import Rotation

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # gimbal lock: the angles still give the same rotation
        rpy = Rotation.from_matrix(rot).as_euler("xyz")
    origin = element.find("origin")
    if origin is None:
        origin = ET.SubElement(element, "origin")
    origin.set("xyz", " ".join(f"{v:.9g}" for v in xyz))
    origin.set("rpy", " ".join(f"{v:.9g}" for v in rpy))


def _parent(joint: ET.Element) -> str | None:
    parent = joint.find("parent")
    return None if parent is None else parent.get("link")


def _centred_urdf(file: Path) -> Path:
    """`file`, or a copy whose base link frame is its inertial frame.

    `World.add_part` puts the base link frame at the position asked for, while a kind's bounds,
    and every pose read back, are about the centre of mass; a copy with the inertial origin moved
    to the link origin (its shapes and joints moved the other way, its files named absolutely)
    makes the two one frame.
    """
    try:
        return _centre(file)
    except (ET.ParseError, OSError, ValueError):
        return file  # PyBullet will say whether it is a loadable URDF


def _centre(file: Path) -> Path:
    tree = ET.parse(file)
    robot = tree.getroot()
    children = {c.get("link") for c in robot.iter("child")}
    base = next((link for link in robot.findall("link") if link.get("name") not in children), None)
    inertial = None if base is None else base.find("inertial")
    if inertial is None:
        return file
    t_i, r_i = _origin(inertial)
    if np.allclose(t_i, 0.0) and np.allclose(r_i, np.eye(3)):
        return file
    moved = [*base.findall("visual"), *base.findall("collision")]
    moved += [j for j in robot.findall("joint") if _parent(j) == base.get("name")]
    for element in moved:
        t, r = _origin(element)
        _set_origin(element, r_i.T @ (t - t_i), r_i.T @ r)
    _set_origin(inertial, np.zeros(3), np.eye(3))
    for element in robot.iter():
        located = _locate(file.parent, element.get("filename", "")) if element.get("filename") else None
        if located is not None:
            element.set("filename", str(located))
    copy = cache_dir() / f"{zlib.crc32(str(file).encode()):08x}-{file.stem}.urdf"
    tree.write(copy)
    return copy


def _shape_points(shape) -> tuple[np.ndarray, float] | None:
    """Points in the part's frame whose bounds, grown by the radius, bound one collision shape."""
    from scipy.spatial.transform import Rotation

    from fagl_bench.sim.bullet import p

    geometry, dims, mesh_file, pos, orn = shape[2], np.asarray(shape[3]), shape[4].decode(), shape[5], shape[6]
    if geometry == p.GEOM_BOX:
        local, radius = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * dims / 2, 0.0
    elif geometry == p.GEOM_SPHERE:
        local, radius = np.zeros((1, 3)), float(dims[0])
    elif geometry == p.GEOM_CAPSULE:
        local, radius = np.array([[0, 0, -dims[0] / 2], [0, 0, dims[0] / 2]]), float(dims[1])
    elif geometry == p.GEOM_MESH and Path(mesh_file).suffix.lower() in MESH_SUFFIXES and Path(mesh_file).is_file():
        try:
            mesh, _ = load_user_mesh(Path(mesh_file))
        except UnusableObject as exc:
            raise UnusableObject(f"uses {mesh_file}, which {exc}") from None
        local, radius = mesh.vertices * dims, 0.0
    elif geometry == p.GEOM_PLANE:
        raise UnusableObject("collides as an infinite plane")
    else:  # a URDF cylinder (PyBullet makes it a mesh of its own) or a mesh format read only by PyBullet
        return None
    return local @ Rotation.from_quat(orn).as_matrix().T + np.asarray(pos), radius


def urdf_kind(file: Path, set_name: str, name: str, fit_longest_m: float | None = None) -> ObjectKind:
    """Measure a user URDF, loaded once (`_probe`), by its base's collision shapes (`_bounds`, the
    URDF's own scale included). With `fit_longest_m` (--fit-gripper) the kind is scaled, after that,
    so its longest side is that long: meshes, collision shapes and joint frames by PyBullet's
    globalScaling, mass by s^3 and inertia by s^5."""
    urdf = _centred_urdf(file)
    shapes, loose, dynamics = _probe(urdf)
    lo_rel, hi_rel, points = _bounds(shapes, loose)
    if not np.isfinite([*lo_rel, *hi_rel]).all():
        raise UnusableObject("has collision geometry of no finite size")
    scale = fit_longest_m / float(np.max(np.subtract(hi_rel, lo_rel))) if fit_longest_m else 1.0
    lo_rel, hi_rel = tuple(v * scale for v in lo_rel), tuple(v * scale for v in hi_rel)
    volume = float(np.prod(np.subtract(hi_rel, lo_rel)))  # an AABB bound: URDFs do not expose their volume
    return ObjectKind(
        name=name,
        set_name=set_name,
        visual_path=None,
        collision_path=None,
        urdf_path=urdf,
        bounds_m=(lo_rel, hi_rel),
        mass_kg=sum(mass for mass, _ in dynamics) * scale**3,
        inertia_diag=None,
        volume_m3=volume,
        collision_volume_m3=volume,
        color=None,
        friction=STEEL_FRICTION,
        scale=scale,
        link_dynamics=dynamics if scale != 1.0 else (),
        shape_points=tuple(tuple(float(v) * scale for v in point) for point in np.unique(points, axis=0)),
    )


def _probe(urdf: Path) -> tuple[list, tuple[tuple, tuple], tuple]:
    """Its base's collision shapes, PyBullet's (loose) AABB about it, each link's (mass, inertia)."""
    from fagl_bench.sim.bullet import _quiet, connect, p

    client = connect()
    try:
        try:
            with _quiet():  # PyBullet prints what it cannot find or parse on standard output
                body = client.loadURDF(str(urdf))
        except p.error:
            raise UnusableObject("is not a loadable URDF") from None
        shapes = client.getCollisionShapeData(body, -1)
        lo, hi = client.getAABB(body)
        pos, _ = client.getBasePositionAndOrientation(body)
        links = [client.getDynamicsInfo(body, link) for link in range(-1, client.getNumJoints(body))]
        dynamics = tuple((float(info[0]), tuple(float(v) for v in info[2])) for info in links)
    finally:
        client.disconnect()
    if not shapes:
        raise UnusableObject("has no collision geometry")
    loose = tuple(np.subtract(lo, pos).tolist()), tuple(np.subtract(hi, pos).tolist())
    return shapes, loose, dynamics


def _bounds(shapes: list, loose: tuple[tuple, tuple]) -> tuple[tuple, tuple, np.ndarray]:
    """The base's bounds from its shapes' dimensions and meshes, with the points tight world bounds
    turn (a sphere's grown along each axis); the loose AABB, and no points, where a shape has no file."""
    measured = [_shape_points(s) for s in shapes]
    if any(m is None for m in measured):
        return loose[0], loose[1], np.zeros((0, 3))
    lo_rel = tuple(float(v) for v in np.min([pts.min(axis=0) - r for pts, r in measured], axis=0))
    hi_rel = tuple(float(v) for v in np.max([pts.max(axis=0) + r for pts, r in measured], axis=0))
    axes = np.vstack([np.eye(3), -np.eye(3)])
    points = np.vstack([(pts[:, None] + r * axes[None]).reshape(-1, 3) if r else pts for pts, r in measured])
    return lo_rel, hi_rel, points
