"""Triangle meshes: OBJ reading and writing, volumes, mass properties.

A collision OBJ keeps every convex piece as its own ``o`` group, because PyBullet builds one
convex hull per group for a moving body (a single merged mesh would fill every hole).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial import ConvexHull


@dataclass(frozen=True)
class TriMesh:
    """Vertices (N, 3) in metres and triangles (M, 3) as vertex indices."""

    vertices: np.ndarray
    faces: np.ndarray

    @property
    def extent(self) -> np.ndarray:
        return self.vertices.max(axis=0) - self.vertices.min(axis=0)


def write_obj(path: Path, groups: dict[str, TriMesh], header: str = "") -> None:
    """Write one or more meshes to an OBJ file, each as its own ``o`` group."""
    lines = [f"# {line}" for line in header.splitlines()]
    offset = 1
    for name, mesh in groups.items():
        lines.append(f"o {name}")
        lines.extend(f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in mesh.vertices)
        lines.extend(f"f {a + offset} {b + offset} {c + offset}" for a, b, c in mesh.faces)
        offset += len(mesh.vertices)
    path.write_text("\n".join(lines) + "\n")


def read_obj_groups(path: Path) -> dict[str, TriMesh]:
    """Read an OBJ file into one mesh per ``o`` group (a file without groups is one group)."""
    vertices: list[list[float]] = []
    groups: dict[str, list[list[int]]] = {}
    current = "default"
    for raw in Path(path).read_text().splitlines():
        parts = raw.split()
        if not parts:
            continue
        if parts[0] == "o" or parts[0] == "g":
            current = " ".join(parts[1:]) or f"group{len(groups)}"
        elif parts[0] == "v":
            vertices.append([float(x) for x in parts[1:4]])
        elif parts[0] == "f":
            idx = [int(token.split("/")[0]) for token in parts[1:]]
            idx = [i - 1 if i > 0 else len(vertices) + i for i in idx]
            face_list = groups.setdefault(current, [])
            face_list.extend([idx[0], idx[k], idx[k + 1]] for k in range(1, len(idx) - 1))
    if not vertices or not groups:
        raise ValueError(f"{path} holds no triangles")
    all_vertices = np.asarray(vertices, dtype=np.float64)
    result = {}
    for name, faces in groups.items():
        faces_arr = np.asarray(faces, dtype=np.int64)
        used, inverse = np.unique(faces_arr, return_inverse=True)
        result[name] = TriMesh(all_vertices[used], inverse.reshape(-1, 3))
    return result


def mesh_volume(mesh: TriMesh) -> float:
    """Signed-tetrahedron volume of a closed, outward-oriented mesh."""
    a, b, c = (mesh.vertices[mesh.faces[:, k]] for k in range(3))
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def hull_volume(points: np.ndarray) -> float:
    """Volume of the convex hull of a point set."""
    return float(ConvexHull(points).volume)


@dataclass(frozen=True)
class MassProperties:
    volume: float  # m^3
    center: np.ndarray  # (3,) centre of volume, m
    inertia: np.ndarray  # (3, 3) inertia tensor about the centre for unit density, m^5


def mass_properties(mesh: TriMesh) -> MassProperties:
    """Volume, centroid and unit-density inertia tensor of a closed mesh.

    Integrates over the signed tetrahedra (origin, a, b, c) of every face (the canonical
    covariance method; see Tonon 2004 / Blow & Binstock 2004).
    """
    a, b, c = (mesh.vertices[mesh.faces[:, k]] for k in range(3))
    det = np.einsum("ij,ij->i", a, np.cross(b, c))  # 6 * signed tet volume
    volume = det.sum() / 6.0
    if abs(volume) < 1e-15:
        raise ValueError("mesh encloses no volume")
    center = (det[:, None] * (a + b + c)).sum(axis=0) / (24.0 * volume)
    # Covariance of each tetrahedron about the origin: det/120 * (sum v v^T + (sum v)(sum v)^T)
    s = a + b + c
    cov = (
        np.einsum("i,ij,ik->jk", det, a, a)
        + np.einsum("i,ij,ik->jk", det, b, b)
        + np.einsum("i,ij,ik->jk", det, c, c)
        + np.einsum("i,ij,ik->jk", det, s, s)
    ) / 120.0
    cov -= volume * np.outer(center, center)  # move to the centroid
    inertia = np.trace(cov) * np.eye(3) - cov
    return MassProperties(float(volume), center, inertia)
