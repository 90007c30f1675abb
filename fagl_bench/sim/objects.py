"""Object sets: the committed `blocks`, `seen` and `unseen` sets, or a user's folder of meshes.

A kind is everything the world needs to spawn a part: its visual mesh, its collision mesh (one
``o`` group per convex piece), mass and inertia, its bounds in the resting frame (the origin is
the centre of mass, the smallest extent is vertical) and its surface properties.
"""

from __future__ import annotations

import json
import tempfile
import zlib
from dataclasses import dataclass
from functools import cache, cached_property
from importlib.resources import files
from pathlib import Path

import numpy as np

from fagl_bench.errors import ObjectSetError
from fagl_bench.sim.meshes import TriMesh, hull_volume, mass_properties, read_obj_groups, write_obj

BUILTIN_SETS = ("blocks", "seen", "unseen")
MESH_SUFFIXES = (".obj", ".stl")
STEEL_DENSITY = 7850.0
STEEL_FRICTION = (0.5, 0.002, 0.0005)  # lateral, spinning, rolling
FIT_LONGEST_M = 0.08  # --fit-gripper scales a user mesh so that its longest side is 8 cm
# Saturated, light toy-block colours: every one is brighter in grayscale than the dark tray.
BLOCK_PALETTE = (
    (0.90, 0.30, 0.25),
    (0.95, 0.60, 0.15),
    (0.95, 0.85, 0.25),
    (0.45, 0.75, 0.30),
    (0.30, 0.65, 0.85),
    (0.45, 0.50, 0.90),
    (0.75, 0.45, 0.80),
    (0.95, 0.55, 0.65),
    (0.55, 0.80, 0.75),
    (0.85, 0.75, 0.55),
)


@dataclass(frozen=True)
class ObjectKind:
    """One kind of part. Lengths in metres, in the part's resting frame (origin = centre of mass)."""

    name: str
    set_name: str
    visual_path: Path | None
    collision_path: Path | None
    urdf_path: Path | None
    bounds_m: tuple[tuple[float, float, float], tuple[float, float, float]]
    mass_kg: float
    inertia_diag: tuple[float, float, float] | None
    volume_m3: float
    collision_volume_m3: float
    color: tuple[float, float, float, float] | None  # None: a block drawn per scene, or a URDF's own
    friction: tuple[float, float, float]

    @property
    def extent_m(self) -> np.ndarray:
        lo, hi = np.asarray(self.bounds_m[0]), np.asarray(self.bounds_m[1])
        return hi - lo

    @cached_property
    def points(self) -> np.ndarray | None:
        """Vertices of the collision pieces in the part's frame (None for a URDF kind)."""
        if self.collision_path is None:
            return None
        return np.concatenate([m.vertices for m in read_obj_groups(self.collision_path).values()])

    @property
    def random_color(self) -> bool:
        """True for toy blocks, whose colour is drawn per scene."""
        return self.color is None and self.urdf_path is None

    @property
    def radius_xy_m(self) -> float:
        """Radius of the smallest origin-centred circle that holds the part's footprint at any yaw."""
        lo, hi = np.asarray(self.bounds_m[0][:2]), np.asarray(self.bounds_m[1][:2])
        return float(np.linalg.norm(np.maximum(np.abs(lo), np.abs(hi))))

    def summary(self) -> dict:
        return {
            "name": self.name,
            "set": self.set_name,
            "extent_mm": [round(float(v) * 1000, 1) for v in self.extent_m],
            "mass_g": round(self.mass_kg * 1000, 1),
            "volume_cm3": round(self.volume_m3 * 1e6, 2),
            "collision_volume_cm3": round(self.collision_volume_m3 * 1e6, 2),
            "color": None if self.color is None else list(self.color),
        }


@dataclass(frozen=True)
class ObjectSet:
    name: str
    kinds: tuple[ObjectKind, ...]

    def kind(self, name: str) -> ObjectKind:
        for k in self.kinds:
            if k.name == name:
                return k
        raise ObjectSetError(f"object set '{self.name}' has no kind '{name}'")


def objects_root() -> Path:
    return Path(str(files("scenarios"))) / "objects"


def load_object_set(spec: str, fit_gripper: bool = False) -> ObjectSet:
    """A built-in set by name (`blocks`, `seen`, `unseen`) or a folder of .urdf / .obj / .stl files."""
    if spec in BUILTIN_SETS:
        return _builtin_set(spec)
    path = Path(spec).expanduser()
    if not path.exists():
        raise ObjectSetError(
            f"unknown object set '{spec}': use one of {', '.join(BUILTIN_SETS)} or a folder of .urdf/.obj/.stl files"
        )
    return _user_set(path.resolve(), fit_gripper)


@cache
def _builtin_set(name: str) -> ObjectSet:
    folder = objects_root() / name
    manifest = json.loads((folder / "set.json").read_text())
    friction = manifest["friction"]
    kinds = []
    for k in manifest["kinds"]:
        kinds.append(
            ObjectKind(
                name=k["name"],
                set_name=name,
                visual_path=folder / k["visual"],
                collision_path=folder / k["collision"],
                urdf_path=None,
                bounds_m=(tuple(k["bounds_m"][0]), tuple(k["bounds_m"][1])),
                mass_kg=k["mass_kg"],
                inertia_diag=tuple(k["inertia_diag_kgm2"]),
                volume_m3=k["volume_m3"],
                collision_volume_m3=k["collision_volume_m3"],
                color=None if k["color"] is None else tuple(k["color"]),
                friction=(friction["lateral"], friction["spinning"], friction["rolling"]),
            )
        )
    return ObjectSet(name, tuple(kinds))


def _user_set(path: Path, fit_gripper: bool) -> ObjectSet:
    if path.is_file():
        candidates = [path]
    else:
        candidates = sorted(p for p in path.iterdir() if p.suffix.lower() in (*MESH_SUFFIXES, ".urdf"))
    if not candidates:
        raise ObjectSetError(f"{path} holds no .urdf, .obj or .stl files")
    kinds = []
    for file in candidates:
        if file.suffix.lower() == ".urdf":
            kinds.append(_urdf_kind(file, path.name))
        elif file.suffix.lower() in MESH_SUFFIXES:
            kinds.append(_mesh_kind(file, path.name, fit_gripper))
        else:
            raise ObjectSetError(f"{file} is not a mesh (.obj, .stl) or a .urdf file")
    names = [k.name for k in kinds]
    if len(set(names)) != len(names):
        raise ObjectSetError(f"{path}: two files share a name; kinds are named by file stem")
    return ObjectSet(path.name, tuple(kinds))


@cache
def _cache_dir() -> Path:
    """One temporary folder per process for the recentred copies of user meshes."""
    return Path(tempfile.mkdtemp(prefix="fagl-bench-meshes-"))


def _load_user_mesh(file: Path) -> tuple[TriMesh, list[TriMesh]]:
    """The visual mesh and its convex pieces (an OBJ's ``o`` groups, else the convex hull)."""
    try:
        if file.suffix.lower() == ".obj":
            groups = read_obj_groups(file)
            mesh = _concat(list(groups.values()))
            pieces = list(groups.values()) if len(groups) > 1 else [mesh]
        else:
            import trimesh

            loaded = trimesh.load(file, force="mesh", process=True)
            mesh = TriMesh(np.asarray(loaded.vertices, np.float64), np.asarray(loaded.faces, np.int64))
            pieces = [mesh]
    except Exception as exc:  # noqa: BLE001 - any parse failure means "not a mesh"
        raise ObjectSetError(f"{file} is not a readable mesh ({type(exc).__name__}: {exc})") from None
    if len(mesh.faces) < 4 or not np.isfinite(mesh.vertices).all():
        raise ObjectSetError(f"{file} is not a closed mesh (fewer than 4 triangles)")
    return mesh, pieces


def _concat(meshes: list[TriMesh]) -> TriMesh:
    vertices, faces, offset = [], [], 0
    for m in meshes:
        vertices.append(m.vertices)
        faces.append(m.faces + offset)
        offset += len(m.vertices)
    return TriMesh(np.concatenate(vertices), np.concatenate(faces))


def _mesh_kind(file: Path, set_name: str, fit_gripper: bool) -> ObjectKind:
    mesh, pieces = _load_user_mesh(file)
    longest = float(mesh.extent.max())
    scale = FIT_LONGEST_M / longest if fit_gripper else 1.0
    if not fit_gripper and not (0.005 <= longest <= 0.3):
        raise ObjectSetError(
            f"{file}: its longest side is {longest:g} (read as metres); "
            f"pass --fit-gripper to scale it to {FIT_LONGEST_M} m"
        )
    try:
        props = mass_properties(TriMesh(mesh.vertices * scale, mesh.faces))
        if props.volume <= 0:
            raise ValueError
    except ValueError:  # open or inside-out mesh: fall back on the convex hull
        hull_vol = hull_volume(mesh.vertices * scale)
        props = None
    centre = props.center if props else (mesh.vertices * scale).mean(axis=0)
    visual = TriMesh(mesh.vertices * scale - centre, mesh.faces)
    pieces = [TriMesh(p.vertices * scale - centre, p.faces) for p in pieces]
    tag = f"{zlib.crc32(str(file).encode()):08x}-{scale:.6g}"
    out = _cache_dir()
    visual_path, collision_path = out / f"{tag}.obj", out / f"{tag}.collision.obj"
    write_obj(visual_path, {file.stem: visual})
    write_obj(collision_path, {f"{file.stem}_{i}": p for i, p in enumerate(pieces)})
    volume = props.volume if props else hull_vol
    mass = volume * STEEL_DENSITY
    inertia = tuple(float(v) * STEEL_DENSITY for v in np.diag(props.inertia)) if props else None
    return ObjectKind(
        name=file.stem,
        set_name=set_name,
        visual_path=visual_path,
        collision_path=collision_path,
        urdf_path=None,
        bounds_m=(tuple(visual.vertices.min(axis=0)), tuple(visual.vertices.max(axis=0))),
        mass_kg=mass,
        inertia_diag=inertia,
        volume_m3=volume,
        collision_volume_m3=sum(hull_volume(p.vertices) for p in pieces),
        color=(0.62, 0.63, 0.65, 1.0),
        friction=STEEL_FRICTION,
    )


def _urdf_kind(file: Path, set_name: str) -> ObjectKind:
    """Measure a user URDF by loading it once into a scratch physics client."""
    from fagl_bench.sim.bullet import connect, p

    client = connect()
    try:
        try:
            body = client.loadURDF(str(file))
        except p.error:
            raise ObjectSetError(f"{file} is not a loadable URDF") from None
        lo, hi = client.getAABB(body)
        pos, _ = client.getBasePositionAndOrientation(body)
        mass = sum(client.getDynamicsInfo(body, link)[0] for link in range(-1, client.getNumJoints(body)))
    finally:
        client.disconnect()
    lo_rel = tuple(float(a - b) for a, b in zip(lo, pos))
    hi_rel = tuple(float(a - b) for a, b in zip(hi, pos))
    volume = float(np.prod(np.subtract(hi, lo)))  # an AABB bound: URDFs do not expose their volume
    return ObjectKind(
        name=file.stem,
        set_name=set_name,
        visual_path=None,
        collision_path=None,
        urdf_path=file,
        bounds_m=(lo_rel, hi_rel),
        mass_kg=mass,
        inertia_diag=None,
        volume_m3=volume,
        collision_volume_m3=volume,
        color=None,
        friction=STEEL_FRICTION,
    )


def block_color(rng: np.random.Generator) -> tuple[float, float, float, float]:
    return (*BLOCK_PALETTE[int(rng.integers(len(BLOCK_PALETTE)))], 1.0)
