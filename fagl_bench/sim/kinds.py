"""A kind of part and a set of kinds, and reading one of the user's mesh files.

A kind is everything the world needs to spawn a part: its visual mesh, its collision mesh (one
``o`` group per convex piece), mass and inertia, its bounds in the resting frame (the origin is
the centre of mass, the smallest extent is vertical) and its surface properties. The built-in sets
are loaded by `objects.py`, a user's folder is searched by `user_objects.py`; both build kinds here.
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass
from functools import cache, cached_property
from pathlib import Path

import numpy as np

from fagl_bench.errors import ObjectSetError
from fagl_bench.sim.meshes import TriMesh, hull_volume, read_obj_groups

MESH_SUFFIXES = (".obj", ".stl")
STEEL_DENSITY = 7850.0
STEEL_FRICTION = (0.5, 0.002, 0.0005)  # lateral, spinning, rolling


class UnusableObject(ObjectSetError):
    """A file that cannot be a part. Its message reads after the file's name: "is not a ..."."""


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
    # a URDF kind fitted to the gripper: PyBullet's globalScaling, and each link's mass and
    # inertia at scale 1 (scaled by s^3 and s^5 when spawned, as a solid of the same density)
    scale: float = 1.0
    link_dynamics: tuple[tuple[float, tuple[float, float, float]], ...] = ()
    shape_points: tuple[tuple[float, float, float], ...] = ()  # a URDF kind's collision points, part frame

    @property
    def extent_m(self) -> np.ndarray:
        lo, hi = np.asarray(self.bounds_m[0]), np.asarray(self.bounds_m[1])
        return hi - lo

    @cached_property
    def points(self) -> np.ndarray | None:
        """Vertices of the collision pieces in the part's frame (a URDF kind's measured collision
        points; None for one whose shapes could not be read)."""
        if self.collision_path is None:
            return np.asarray(self.shape_points) if self.shape_points else None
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


@cache
def cache_dir() -> Path:
    """One temporary folder per process for the recentred copies of user meshes and URDFs."""
    return Path(tempfile.mkdtemp(prefix="fagl-bench-meshes-"))


def load_user_mesh(file: Path) -> tuple[TriMesh, list[TriMesh]]:
    """The visual mesh and its convex pieces (an OBJ's ``o`` groups, else the convex hull)."""
    try:
        if file.suffix.lower() == ".obj":
            groups = read_obj_groups(file)
            mesh = concat(list(groups.values()))
            pieces = list(groups.values()) if len(groups) > 1 else [mesh]
        else:
            import trimesh

            loaded = trimesh.load(file, force="mesh", process=True)
            mesh = TriMesh(np.asarray(loaded.vertices, np.float64), np.asarray(loaded.faces, np.int64))
            pieces = [mesh]
    except Exception as exc:  # noqa: BLE001 - any parse failure means "not a mesh"
        raise UnusableObject(f"is not a readable mesh ({type(exc).__name__}: {exc})") from None
    if not np.isfinite(mesh.vertices).all():
        raise UnusableObject("has NaN or infinite vertices")
    if len(mesh.faces) < 4:
        raise UnusableObject("is not a closed mesh (fewer than 4 triangles)")
    if not hull_volume_or_zero(mesh.vertices) > 0:
        raise UnusableObject("encloses no volume (its points lie in one plane)")
    flat = [i for i, piece in enumerate(pieces) if len(pieces) > 1 and not hull_volume_or_zero(piece.vertices) > 0]
    if flat:
        raise UnusableObject(f"has a convex piece (o group {flat[0] + 1}) that encloses no volume")
    return mesh, pieces


def hull_volume_or_zero(points: np.ndarray) -> float:
    try:
        return hull_volume(points)
    except Exception:  # noqa: BLE001 - Qhull fails on flat or too few points: no volume
        return 0.0


def concat(meshes: list[TriMesh]) -> TriMesh:
    vertices, faces, offset = [], [], 0
    for m in meshes:
        vertices.append(m.vertices)
        faces.append(m.faces + offset)
        offset += len(m.vertices)
    return TriMesh(np.concatenate(vertices), np.concatenate(faces))
