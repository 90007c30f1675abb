"""Object sets: the committed `blocks`, `seen` and `unseen` sets, or a user's folder of meshes.

A kind is everything the world needs to spawn a part: its visual mesh, its collision mesh (one
``o`` group per convex piece), mass and inertia, its bounds in the resting frame (the origin is
the centre of mass, the smallest extent is vertical) and its surface properties.
"""

from __future__ import annotations

import json
import warnings
import zlib
from functools import cache
from importlib.resources import files
from pathlib import Path

import numpy as np

from fagl_bench.config import GripperConfig
from fagl_bench.errors import ObjectSetError, ObjectSetWarning
from fagl_bench.names import BUILTIN_SETS
from fagl_bench.sim.kinds import (
    MESH_SUFFIXES,
    STEEL_DENSITY,
    STEEL_FRICTION,
    ObjectKind,
    ObjectSet,
    UnusableObject,
    cache_dir,
    load_user_mesh,
)
from fagl_bench.sim.meshes import TriMesh, hull_volume, mass_properties, write_obj

__all__ = ["ObjectKind", "ObjectSet", "ObjectSetWarning", "load_object_set", "block_color"]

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


def objects_root() -> Path:
    return Path(str(files("scenarios"))) / "objects"


def load_object_set(spec: str, fit_gripper: bool = False) -> ObjectSet:
    """A built-in set by name (`blocks`, `seen`, `unseen`), or a folder of .urdf / .obj / .stl files
    (with object subfolders: see `user_objects`), or one such file.

    A file that is not a usable part (unreadable, NaN vertices, fewer than 4 triangles, no volume,
    an unloadable URDF) is skipped with an `ObjectSetWarning`, or, where nothing usable is left,
    makes an ObjectSetError that names what was skipped.
    """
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
    from fagl_bench.sim.user_objects import Candidate, find_parts, urdf_kind

    if path.is_file():
        if path.suffix.lower() not in (*MESH_SUFFIXES, ".urdf"):
            raise ObjectSetError(f"{path} is not a mesh (.obj, .stl) or a .urdf file")
        candidates = [Candidate(path, path.stem, path.stem)]
    else:
        candidates = find_parts(path)
    if not candidates:
        raise ObjectSetError(f"{path} holds no .urdf, .obj or .stl files (nor do its subfolders)")
    kinds, skipped = [], []
    for c in candidates:
        try:
            if c.file.suffix.lower() == ".urdf":
                kinds.append(urdf_kind(c.file, path.name, c.name, FIT_LONGEST_M if fit_gripper else None))
            else:
                kinds.append(_mesh_kind(c.file, path.name, fit_gripper, c.name))
        except UnusableObject as exc:
            skipped.append(f"{c.file} {exc}")
    if not kinds:
        more = f"; and {len(skipped) - 3} more" if len(skipped) > 3 else ""
        raise ObjectSetError(
            skipped[0] if path.is_file() else f"{path} holds no usable part: {'; '.join(skipped[:3])}{more}"
        )
    for line in skipped:
        warnings.warn(f"{line}: skipped", ObjectSetWarning, stacklevel=3)
    opening = GripperConfig().max_opening_m
    for kind in kinds:  # the smallest side is what a resting part offers the jaws at best
        if float(kind.extent_m.min()) > opening:
            size = " x ".join(f"{1000 * v:.0f}" for v in kind.extent_m)
            warnings.warn(
                f"'{kind.name}' is {size} mm: no {1000 * opening:.0f} mm jaw closes on it in any resting "
                "pose; --fit-gripper scales it to 8 cm",
                ObjectSetWarning,
                stacklevel=3,
            )
    return ObjectSet(path.name, tuple(kinds))


def _mesh_kind(file: Path, set_name: str, fit_gripper: bool, name: str | None = None) -> ObjectKind:
    mesh, pieces = load_user_mesh(file)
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
    out = cache_dir()
    visual_path, collision_path = out / f"{tag}.obj", out / f"{tag}.collision.obj"
    write_obj(visual_path, {file.stem: visual})
    write_obj(collision_path, {f"{file.stem}_{i}": p for i, p in enumerate(pieces)})
    volume = props.volume if props else hull_vol
    mass = volume * STEEL_DENSITY
    inertia = tuple(float(v) * STEEL_DENSITY for v in np.diag(props.inertia)) if props else None
    return ObjectKind(
        name=file.stem if name is None else name,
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


def block_color(rng: np.random.Generator) -> tuple[float, float, float, float]:
    return (*BLOCK_PALETTE[int(rng.integers(len(BLOCK_PALETTE)))], 1.0)
