"""Generate the committed object sets: 20 seen and 6 unseen metal workpieces, 9 toy blocks.

Run once, commit the output (``scenarios/objects/<set>/``)::

    pip install -e ".[gen]"
    python -m scenarios.generate_objects

Each kind is a parametric CAD-like solid built by constructive solid geometry (manifold3d),
recentred on its centre of mass and laid in a resting pose (its smallest extent vertical). The
visual mesh is the exact solid; the collision mesh is its approximate convex decomposition
(CoACD), one ``o`` group per convex piece, so holes, bores and slots stay open in PyBullet.
Sizes are in metres and follow real proportions (mostly 2-8 cm); every kind fits an 85 mm
parallel-jaw opening in at least one orientation.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from pathlib import Path

import numpy as np

from fagl_bench.sim.meshes import TriMesh, hull_volume, mass_properties, write_obj

try:  # generator-only dependencies (the `gen` extra)
    import coacd
    import manifold3d as m3
except ImportError as exc:  # pragma: no cover - only without the extra
    raise SystemExit("the generator needs the `gen` extra: pip install -e '.[gen]'") from exc

OUT = Path(__file__).resolve().parent / "objects"
STEEL_DENSITY = 7850.0  # kg/m^3
BLOCK_DENSITY = 700.0  # kg/m^3, hardwood toy blocks
SEGMENTS = 40

M = m3.Manifold
CS = m3.CrossSection


# --- primitives -----------------------------------------------------------------------------


def cyl(r: float, h: float, z0: float = 0.0, seg: int = SEGMENTS) -> m3.Manifold:
    """Cylinder of radius r along +Z from z0 to z0 + h."""
    return M.cylinder(h, r, r, seg).translate((0, 0, z0))


def tube(ro: float, ri: float, h: float, z0: float = 0.0, seg: int = SEGMENTS) -> m3.Manifold:
    return cyl(ro, h, z0, seg) - cyl(ri, h + 0.002, z0 - 0.001, seg)


def box(sx: float, sy: float, sz: float, at: tuple[float, float, float] = (0, 0, 0)) -> m3.Manifold:
    """Axis-aligned box of size (sx, sy, sz) centred at `at`."""
    return M.cube((sx, sy, sz), True).translate(at)


def prism(points: list[tuple[float, float]], h: float) -> m3.Manifold:
    """Extrude a simple polygon (counter-clockwise, in XY) along +Z."""
    return M.extrude(CS([points]), h)


def hexagon(across_flats: float, h: float) -> m3.Manifold:
    return M.extrude(CS.circle(across_flats / math.sqrt(3.0), 6), h)


def along_x(solid: m3.Manifold) -> m3.Manifold:
    """Turn a solid built along Z so that it lies along X."""
    return solid.rotate((0, 90, 0))


def toothed_disc(n: int, r_root: float, r_tip: float, h: float, tip_frac: float = 0.35) -> m3.Manifold:
    """A gear-like disc: n trapezoidal teeth between r_root and r_tip."""
    pts = []
    pitch = 2 * math.pi / n
    for k in range(n):
        a0 = k * pitch
        for frac, r in ((0.0, r_root), (0.5 - tip_frac / 2, r_tip), (0.5 + tip_frac / 2, r_tip)):
            a = a0 + frac * pitch
            pts.append((r * math.cos(a), r * math.sin(a)))
        a = a0 + pitch
        pts.append((r_root * math.cos(a - 1e-4), r_root * math.sin(a - 1e-4)))
    return prism(pts, h)


# --- the seen set: 20 workpieces ---------------------------------------------------------------


def hex_nut():
    return hexagon(0.024, 0.013) - cyl(0.008, 0.02, -0.003)


def flange_nut():
    return (cyl(0.016, 0.003) + hexagon(0.021, 0.009).translate((0, 0, 0.003))) - cyl(0.0065, 0.02, -0.005)


def washer():
    return tube(0.018, 0.0085, 0.004)


def hex_bolt():
    return along_x(hexagon(0.016, 0.007) + cyl(0.005, 0.050, 0.007, 24))


def socket_head_screw():
    head = cyl(0.008, 0.010) - M.extrude(CS.circle(0.0035, 6), 0.006).translate((0, 0, 0.0045))
    return along_x(head.translate((0, 0, -0.010)) + cyl(0.005, 0.040, 0.0, 24).translate((0, 0, -0.050)))


def stepped_shaft():
    return along_x(cyl(0.010, 0.030) + cyl(0.0075, 0.030, 0.030) + cyl(0.005, 0.025, 0.060, 24))


def dowel_pin():
    body = cyl(0.006, 0.056, 0.002, 24)
    ends = M.cylinder(0.002, 0.005, 0.006, 24) + M.cylinder(0.002, 0.006, 0.005, 24).translate((0, 0, 0.058))
    return along_x(body + ends)


def spur_gear():
    return toothed_disc(20, 0.0265, 0.030, 0.012) - cyl(0.006, 0.02, -0.004)


def pulley():
    profile = CS(
        [[(0.006, 0.0), (0.028, 0.0), (0.028, 0.004), (0.021, 0.009), (0.028, 0.014), (0.028, 0.018), (0.006, 0.018)]]
    )
    return M.revolve(profile, SEGMENTS)


def bushing():
    return tube(0.015, 0.006, 0.004) + tube(0.010, 0.006, 0.025, 0.004 - 1e-4)


def l_bracket():
    profile = [(0.0, 0.0), (0.050, 0.0), (0.050, 0.005), (0.005, 0.005), (0.005, 0.040), (0.0, 0.040)]
    solid = prism(profile, 0.030).rotate((90, 0, 0))  # legs along X and Z, width along Y
    hole_bottom = cyl(0.003, 0.02, -0.01, 20).translate((0.030, -0.015, 0))
    hole_side = cyl(0.003, 0.02, -0.01, 20).rotate((0, 90, 0)).translate((0.0, -0.015, 0.025))
    return solid - hole_bottom - hole_side


def u_channel():
    profile = [
        (-0.020, 0.0),
        (0.020, 0.0),
        (0.020, 0.025),
        (0.016, 0.025),
        (0.016, 0.004),
        (-0.016, 0.004),
        (-0.016, 0.025),
        (-0.020, 0.025),
    ]
    return prism(profile, 0.070).rotate((0, 90, 0))


def t_slot_nut():
    profile = [
        (-0.010, 0.0),
        (0.010, 0.0),
        (0.010, 0.005),
        (0.006, 0.005),
        (0.006, 0.012),
        (-0.006, 0.012),
        (-0.006, 0.005),
        (-0.010, 0.005),
    ]
    return prism(profile, 0.025).rotate((90, 0, 0)) - cyl(0.003, 0.03, -0.01, 20).translate((0, -0.0125, 0))


def flat_bar_holes():
    bar = box(0.080, 0.020, 0.006, (0, 0, 0.003))
    for x in (-0.028, 0.0, 0.028):
        bar = bar - cyl(0.0035, 0.02, -0.005, 20).translate((x, 0, 0))
    return bar


def pipe_elbow():
    ring = CS.circle(0.0125, 28).translate((0.025, 0.0)) - CS.circle(0.009, 28).translate((0.025, 0.0))
    bend = M.revolve(ring, 48, 90.0)
    return bend.rotate((90, 0, 0))


def tee_fitting():
    outer = along_x(cyl(0.012, 0.060, -0.030)) + cyl(0.012, 0.030, 0.0).rotate((-90, 0, 0))
    inner = along_x(cyl(0.009, 0.064, -0.032)) + cyl(0.009, 0.032, 0.0).rotate((-90, 0, 0))
    return outer - inner


def bearing_housing():
    base = box(0.070, 0.020, 0.010, (0, 0, 0.005))
    boss = cyl(0.018, 0.020, -0.010).rotate((90, 0, 0)).translate((0, 0, 0.022))
    web = box(0.036, 0.020, 0.012, (0, 0, 0.012))
    bore = cyl(0.011, 0.03, -0.015).rotate((90, 0, 0)).translate((0, 0, 0.022))
    holes = cyl(0.003, 0.03, -0.01, 20).translate((-0.028, 0, 0)) + cyl(0.003, 0.03, -0.01, 20).translate((0.028, 0, 0))
    return base + boss + web - bore - holes


def hinge_plate():
    plate = box(0.060, 0.036, 0.003, (0, -0.002, 0.0015))
    knuckle = along_x(cyl(0.005, 0.060, -0.030)).translate((0, 0.018, 0.005)) - along_x(
        cyl(0.002, 0.07, -0.035, 16)
    ).translate((0, 0.018, 0.005))
    holes = sum((cyl(0.0025, 0.02, -0.01, 16).translate((x, -0.006, 0)) for x in (-0.020, 0.0, 0.020)), M())
    return plate + knuckle - holes


def clamp():
    profile = [
        (0.0, 0.0),
        (0.050, 0.0),
        (0.050, 0.008),
        (0.008, 0.008),
        (0.008, 0.032),
        (0.050, 0.032),
        (0.050, 0.040),
        (0.0, 0.040),
    ]
    frame = prism(profile, 0.012)
    screw = cyl(0.003, 0.030, 0.0, 16).rotate((-90, 0, 0)).translate((0.040, 0.008, 0.006))
    return frame + screw


def spacer():
    return along_x(tube(0.009, 0.0045, 0.022))


# --- the unseen set: 6 workpieces ------------------------------------------------------------


def wing_nut():
    hub = cyl(0.009, 0.012)
    wing = prism([(0.007, 0.0), (0.026, 0.004), (0.026, 0.014), (0.007, 0.012)], 0.003).rotate((90, 0, 0))
    wings = wing.translate((0, 0.0015, 0)) + wing.translate((0, 0.0015, 0)).rotate((0, 0, 180))
    return hub + wings - cyl(0.004, 0.03, -0.01, 24)


def eye_bolt():
    ring = M.revolve(CS.circle(0.003, 20).translate((0.011, 0.0)), 40)
    shank = cyl(0.004, 0.035, 0.0, 20).rotate((0, 90, 0)).translate((0.013, 0, 0))
    return ring + shank


def sprocket():
    return toothed_disc(14, 0.024, 0.029, 0.006, tip_frac=0.15) - cyl(0.0075, 0.02, -0.005)


def z_bracket():
    profile = [
        (0.0, 0.0),
        (0.030, 0.0),
        (0.030, 0.025),
        (0.055, 0.025),
        (0.055, 0.030),
        (0.025, 0.030),
        (0.025, 0.005),
        (0.0, 0.005),
    ]
    return prism(profile, 0.025).rotate((90, 0, 0))


def cross_fitting():
    outer = along_x(cyl(0.011, 0.056, -0.028)) + cyl(0.011, 0.056, -0.028).rotate((90, 0, 0))
    inner = along_x(cyl(0.008, 0.06, -0.03)) + cyl(0.008, 0.06, -0.03).rotate((90, 0, 0))
    return outer - inner


def star_knob():
    lobes = CS.circle(0.012, SEGMENTS)
    for k in range(5):
        a = 2 * math.pi * k / 5
        lobes = lobes + CS.circle(0.006, 24).translate((0.014 * math.cos(a), 0.014 * math.sin(a)))
    return M.extrude(lobes, 0.014) + cyl(0.008, 0.012, 0.014) - cyl(0.003, 0.04, -0.01, 16)


# --- the blocks set: 9 toy shapes (colors are drawn per scene) ---------------------------------


def cube():
    return box(0.040, 0.040, 0.040)


def cuboid():
    return box(0.060, 0.030, 0.030)


def cylinder():
    return cyl(0.020, 0.040)


def triangular_prism():
    s = 0.045
    return prism([(0, 0), (s, 0), (s / 2, s * math.sqrt(3) / 2)], 0.040).rotate((90, 0, 0))


def half_cylinder():
    return along_x(cyl(0.022, 0.050, -0.025)) - box(0.06, 0.06, 0.03, (0, 0, -0.015))


def arch():
    return box(0.060, 0.030, 0.035, (0, 0, 0.0175)) - cyl(0.016, 0.04, -0.02).rotate((90, 0, 0))


def hexagonal_prism():
    return hexagon(0.040, 0.035)


def cross_block():
    return box(0.050, 0.016, 0.025) + box(0.016, 0.050, 0.025)


def l_block():
    return prism([(0, 0), (0.050, 0), (0.050, 0.020), (0.020, 0.020), (0.020, 0.050), (0, 0.050)], 0.025)


SETS: dict[str, list[Callable[[], m3.Manifold]]] = {
    "seen": [
        hex_nut,
        flange_nut,
        washer,
        hex_bolt,
        socket_head_screw,
        stepped_shaft,
        dowel_pin,
        spur_gear,
        pulley,
        bushing,
        l_bracket,
        u_channel,
        t_slot_nut,
        flat_bar_holes,
        pipe_elbow,
        tee_fitting,
        bearing_housing,
        hinge_plate,
        clamp,
        spacer,
    ],
    "unseen": [wing_nut, eye_bolt, sprocket, z_bracket, cross_fitting, star_knob],
    "blocks": [cube, cuboid, cylinder, triangular_prism, half_cylinder, arch, hexagonal_prism, cross_block, l_block],
}
CONVEX = {"cube", "cuboid", "cylinder", "triangular_prism", "hexagonal_prism"}
COACD_OPTIONS = {
    "wing_nut": {"preprocess_mode": "off"},  # CoACD's remeshing asserts on the thin wings
    "socket_head_screw": {"threshold": 0.03},
    "bushing": {"threshold": 0.03, "max_convex_hull": 16},
}


# --- explicit convex pieces for thin-walled fittings --------------------------------------------


def tube_wedges(ro: float, ri: float, z0: float, z1: float, seg: int = 8) -> list[np.ndarray]:
    """Corner points of `seg` annular wedges of a tube along Z (each wedge is convex)."""
    wedges = []
    for k in range(seg):
        a0, a1 = 2 * math.pi * k / seg, 2 * math.pi * (k + 1) / seg
        ring = [(r * math.cos(a), r * math.sin(a)) for r in (ri, ro) for a in (a0, a1)]
        wedges.append(np.array([(x, y, z) for x, y in ring for z in (z0, z1)]))
    return wedges


def rotated(points_list: list[np.ndarray], rx: float = 0, ry: float = 0) -> list[np.ndarray]:
    """Rotate point sets like manifold3d's rotate((rx, ry, 0)) (degrees, X then Y)."""
    ax, ay = math.radians(rx), math.radians(ry)
    rot_x = np.array([[1, 0, 0], [0, math.cos(ax), -math.sin(ax)], [0, math.sin(ax), math.cos(ax)]])
    rot_y = np.array([[math.cos(ay), 0, math.sin(ay)], [0, 1, 0], [-math.sin(ay), 0, math.cos(ay)]])
    return [pts @ (rot_y @ rot_x).T for pts in points_list]


def elbow_pieces() -> list[np.ndarray]:
    """The elbow's bend cut into 6 bend steps x 10 wall wedges."""
    pieces = []
    bend, r_bend, ro, ri, seg = 6, 0.025, 0.0125, 0.009, 10
    for i in range(bend):
        t0, t1 = (math.pi / 2) * i / bend, (math.pi / 2) * (i + 1) / bend
        for k in range(seg):
            pts = []
            for t in (t0, t1):
                for a in (2 * math.pi * k / seg, 2 * math.pi * (k + 1) / seg):
                    for r in (ri, ro):
                        rad = r_bend + r * math.cos(a)  # distance from the bend axis (Y before rotation)
                        pts.append((rad * math.cos(t), r * math.sin(a), rad * math.sin(t)))
            pieces.append(np.array(pts))
    # revolve turns around Y then maps Y->Z; reproduce pipe_elbow's frame: revolve, then rotate X 90
    pieces = [p[:, [0, 2, 1]] for p in pieces]
    return rotated(pieces, rx=90)


def tee_pieces() -> list[np.ndarray]:
    main = rotated(tube_wedges(0.012, 0.009, -0.030, 0.030), ry=90)
    branch = rotated(tube_wedges(0.012, 0.009, 0.0095, 0.030), rx=-90)
    return main + branch


def cross_pieces() -> list[np.ndarray]:
    along_x_ = rotated(tube_wedges(0.011, 0.008, -0.028, 0.028), ry=90)
    branch = tube_wedges(0.011, 0.008, 0.0085, 0.028) + tube_wedges(0.011, 0.008, -0.028, -0.0085)
    return along_x_ + rotated(branch, rx=90)


EXPLICIT_PIECES = {"pipe_elbow": elbow_pieces, "tee_fitting": tee_pieces, "cross_fitting": cross_pieces}


# --- processing -------------------------------------------------------------------------------


def to_trimesh(solid: m3.Manifold) -> TriMesh:
    mesh = solid.to_mesh()
    return TriMesh(np.asarray(mesh.vert_properties, dtype=np.float64)[:, :3], np.asarray(mesh.tri_verts, np.int64))


def rest_transform(mesh: TriMesh) -> Callable[[np.ndarray], np.ndarray]:
    """Recentre on the centre of volume and put the largest extent along X, the smallest along Z."""
    centre = mass_properties(mesh).center
    v = mesh.vertices - centre
    order = np.argsort(-(v.max(axis=0) - v.min(axis=0)))
    perm = np.eye(3)[order]
    if np.linalg.det(perm) < 0:
        perm[1] *= -1
    return lambda points: (points - centre) @ perm.T


def decompose(kind: str, mesh: TriMesh) -> list[TriMesh]:
    if kind in CONVEX:
        return [convex_hull(mesh.vertices)]
    options = {"threshold": 0.04, "max_convex_hull": 12, "preprocess_mode": "auto"} | COACD_OPTIONS.get(kind, {})
    parts = coacd.run_coacd(coacd.Mesh(mesh.vertices, mesh.faces), max_ch_vertex=48, resolution=2000, seed=7, **options)
    return [TriMesh(np.asarray(v, np.float64), np.asarray(f, np.int64)) for v, f in parts]


def convex_hull(points: np.ndarray) -> TriMesh:
    from scipy.spatial import ConvexHull

    hull = ConvexHull(points)
    vertices = points[hull.vertices]
    remap = {int(old): new for new, old in enumerate(hull.vertices)}
    faces = np.vectorize(remap.get)(hull.simplices)
    return TriMesh(vertices, _outward(vertices, faces))


def _outward(vertices: np.ndarray, simplices: np.ndarray) -> np.ndarray:
    centre = vertices.mean(axis=0)
    faces = simplices.copy()
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    flip = np.einsum("ij,ij->i", np.cross(b - a, c - a), a - centre) < 0
    faces[flip] = faces[flip][:, ::-1]
    return faces


def coverage(points: np.ndarray, pieces: list[TriMesh], tol: float = 1e-3) -> float:
    """Fraction of points within `tol` of at least one convex piece."""
    from scipy.spatial import ConvexHull

    inside = np.zeros(len(points), dtype=bool)
    for piece in pieces:
        eq = ConvexHull(piece.vertices).equations
        inside |= (points @ eq[:, :3].T + eq[:, 3] <= tol).all(axis=1)
    return float(inside.mean())


def metal_color(index: int, total: int) -> list[float]:
    """Metallic gray with a slight per-kind tint (steel, zinc-plated, blued, brass-ish)."""
    rng = np.random.default_rng(1000 + index)
    base = 0.56 + 0.16 * (index / max(total - 1, 1))
    tint = rng.uniform(-0.035, 0.035, size=3)
    return [round(float(np.clip(base + t, 0.0, 1.0)), 3) for t in tint] + [1.0]


def build_set(name: str) -> list[dict]:
    folder = OUT / name
    folder.mkdir(parents=True, exist_ok=True)
    kinds = []
    builders = SETS[name]
    for i, builder in enumerate(builders):
        kind = builder.__name__
        raw = to_trimesh(builder())
        to_rest = rest_transform(raw)
        mesh = TriMesh(to_rest(raw.vertices), raw.faces)
        if kind in EXPLICIT_PIECES:  # thin-walled fittings: exact wedges beat CoACD here
            pieces = [convex_hull(to_rest(points)) for points in EXPLICIT_PIECES[kind]()]
        else:
            pieces = decompose(kind, mesh)
        props = mass_properties(mesh)
        density = BLOCK_DENSITY if name == "blocks" else STEEL_DENSITY
        header = f"fagl-bench {name}/{kind}, generated by scenarios/generate_objects.py; metres"
        write_obj(folder / f"{kind}.obj", {kind: mesh}, header)
        write_obj(folder / f"{kind}.collision.obj", {f"{kind}_{k}": p for k, p in enumerate(pieces)}, header)
        collision_volume = sum(hull_volume(p.vertices) for p in pieces)
        kinds.append(
            {
                "name": kind,
                "visual": f"{kind}.obj",
                "collision": f"{kind}.collision.obj",
                "bounds_m": [
                    [round(float(x), 6) for x in mesh.vertices.min(axis=0)],
                    [round(float(x), 6) for x in mesh.vertices.max(axis=0)],
                ],
                "volume_m3": props.volume,
                "collision_volume_m3": collision_volume,
                "convex_pieces": len(pieces),
                "mass_kg": props.volume * density,
                "inertia_diag_kgm2": [float(x) * density for x in np.diag(props.inertia)],
                "color": None if name == "blocks" else metal_color(i, len(builders)),
            }
        )
        ratio = collision_volume / props.volume
        covered = coverage(mesh.vertices, pieces)
        print(
            f"{name:7s} {kind:18s} {len(pieces):3d} pieces  extent {np.round(mesh.extent * 1000, 1)} mm  "
            f"mass {props.volume * density * 1000:7.1f} g  collision/visual {ratio:.3f}  covered {covered:.3f}"
        )
        if not (0.85 <= ratio <= 1.15 and covered >= 0.97):
            raise SystemExit(f"{kind}: collision geometry does not match the visual solid")
    friction = (
        {"lateral": 0.6, "spinning": 0.002, "rolling": 0.0005}
        if name == "blocks"
        else {"lateral": 0.5, "spinning": 0.002, "rolling": 0.0005}
    )
    manifest = {
        "set": name,
        "density_kg_m3": BLOCK_DENSITY if name == "blocks" else STEEL_DENSITY,
        "friction": friction,
        "random_colors": name == "blocks",
        "kinds": kinds,
    }
    (folder / "set.json").write_text(json.dumps(manifest, indent=1) + "\n")
    return kinds


def main() -> None:
    coacd.set_log_level("error")
    for name in SETS:
        build_set(name)


if __name__ == "__main__":
    main()
