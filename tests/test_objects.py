import json

import numpy as np
import pytest

from fagl_bench.errors import ObjectSetError
from fagl_bench.sim.meshes import TriMesh, hull_volume, mesh_volume, read_obj_groups, write_obj
from fagl_bench.sim.objects import STEEL_DENSITY, load_object_set

from .test_meshes import box_mesh

BUILTIN = {"seen": 20, "unseen": 6, "blocks": 9}


@pytest.mark.parametrize("name,count", BUILTIN.items())
def test_builtin_sets_have_their_kinds(name, count):
    kinds = load_object_set(name).kinds
    assert len(kinds) == count
    assert len({k.name for k in kinds}) == count


def test_seen_and_unseen_never_share_a_kind():
    seen = {k.name for k in load_object_set("seen").kinds}
    unseen = {k.name for k in load_object_set("unseen").kinds}
    assert not seen & unseen


@pytest.mark.parametrize("name", BUILTIN)
def test_collision_volume_matches_visual_volume(name):
    """Recomputed from the committed files: convex pieces within 15 % of the visual solid."""
    for kind in load_object_set(name).kinds:
        (visual,) = read_obj_groups(kind.visual_path).values()
        pieces = read_obj_groups(kind.collision_path).values()
        visual_volume = mesh_volume(visual)
        collision_volume = sum(hull_volume(p.vertices) for p in pieces)
        assert visual_volume > 0, kind.name
        assert 0.85 <= collision_volume / visual_volume <= 1.15, (kind.name, collision_volume / visual_volume)


@pytest.mark.parametrize("name", ["seen", "unseen"])
def test_workpieces_are_steel_sized_and_graspable(name):
    kinds = load_object_set(name).kinds
    for kind in kinds:
        extent = kind.extent_m
        assert kind.mass_kg == pytest.approx(kind.volume_m3 * STEEL_DENSITY), kind.name
        assert extent.min() <= 0.060, kind.name  # fits an 85 mm jaw with room to spare
        assert 0.015 <= extent.max() <= 0.090, kind.name
        r, g, b, _ = kind.color
        assert min(r, g, b) >= 0.45 and max(r, g, b) <= 0.85 and max(r, g, b) - min(r, g, b) < 0.1, kind.name
    in_range = [0.02 <= k.extent_m.max() <= 0.08 for k in kinds]
    assert np.mean(in_range) >= 0.75  # most are 2-8 cm
    assert len({k.color for k in kinds}) == len(kinds)  # a slight tint per kind


def test_rest_frame_is_centred_on_the_centre_of_mass():
    for kind in load_object_set("seen").kinds:
        from fagl_bench.sim.meshes import mass_properties

        (visual,) = read_obj_groups(kind.visual_path).values()
        np.testing.assert_allclose(mass_properties(visual).center, 0.0, atol=2e-4)


def test_holes_stay_open_in_the_physics_engine(world):
    """A ray down the washer's bore reaches the tray; one through its ring hits the washer."""
    seen = load_object_set("seen")
    for name, bore, ring in (("washer", 0.0, 0.013), ("hex_nut", 0.0, 0.010), ("spur_gear", 0.0, 0.015)):
        world.reset()
        kind = seen.kind(name)
        body = world.add_part(kind, (0.0, 0.0, -kind.bounds_m[0][2] + 0.0005))
        world.settle(240)
        hit_bore = world.client.rayTest([bore, 0, 0.2], [bore, 0, -0.005])[0]
        hit_ring = world.client.rayTest([ring, 0, 0.2], [ring, 0, -0.005])[0]
        assert hit_bore[0] != body, f"{name}: the bore is filled in the collision geometry"
        assert hit_ring[0] == body, f"{name}: the solid ring is missing"


def test_manifest_lists_what_the_folder_holds():
    for name in BUILTIN:
        folder = load_object_set(name).kinds[0].visual_path.parent
        manifest = json.loads((folder / "set.json").read_text())
        for k in manifest["kinds"]:
            assert (folder / k["visual"]).exists() and (folder / k["collision"]).exists()


# --- a user's own folder ------------------------------------------------------------------------


def test_user_folder_of_meshes(tmp_path):
    import trimesh

    trimesh.creation.box(extents=(0.03, 0.02, 0.01)).export(tmp_path / "small_box.stl")
    write_obj(tmp_path / "bar.obj", {"bar": box_mesh(0.06, 0.01, 0.01)})
    objects = load_object_set(str(tmp_path))
    kinds = {k.name: k for k in objects.kinds}
    assert set(kinds) == {"small_box", "bar"}
    np.testing.assert_allclose(kinds["small_box"].extent_m, (0.03, 0.02, 0.01), atol=1e-9)
    assert kinds["bar"].mass_kg == pytest.approx(0.06 * 0.01 * 0.01 * STEEL_DENSITY)


def test_user_mesh_in_millimetres_needs_fit_gripper(tmp_path):
    write_obj(tmp_path / "big.obj", {"big": box_mesh(40.0, 20.0, 10.0)})  # millimetres, read as metres
    with pytest.raises(ObjectSetError, match="--fit-gripper"):
        load_object_set(str(tmp_path))
    kind = load_object_set(str(tmp_path), fit_gripper=True).kinds[0]
    assert kind.extent_m.max() == pytest.approx(0.08)
    np.testing.assert_allclose(kind.extent_m, (0.08, 0.04, 0.02))


def test_user_mesh_spawns_and_rests_on_the_tray(tmp_path, world):
    write_obj(tmp_path / "plate.obj", {"plate": box_mesh(0.05, 0.04, 0.01)})
    kind = load_object_set(str(tmp_path)).kinds[0]
    body = world.add_part(kind, (0.05, 0.0, 0.02))
    world.settle()
    lo, hi = world.bounds(body)
    assert lo[2] == pytest.approx(0.0, abs=0.002) and hi[2] == pytest.approx(0.01, abs=0.002)


def test_user_urdf(tmp_path, world):
    (tmp_path / "cube.urdf").write_text(
        """<robot name="cube"><link name="base">
        <inertial><mass value="0.2"/><inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial>
        <visual><geometry><box size="0.03 0.03 0.03"/></geometry></visual>
        <collision><geometry><box size="0.03 0.03 0.03"/></geometry></collision>
        </link></robot>"""
    )
    kind = load_object_set(str(tmp_path)).kinds[0]
    assert kind.name == "cube" and kind.mass_kg == pytest.approx(0.2)
    body = world.add_part(kind, (0.0, 0.0, 0.05))
    world.settle()
    assert world.pose(body).position[2] == pytest.approx(0.015, abs=0.002)


@pytest.mark.parametrize(
    "make,message",
    [
        (lambda p: p / "missing", "unknown object set"),
        (lambda p: p, "holds no .urdf, .obj or .stl"),
        (lambda p: (p / "junk.obj").write_text("this is not a mesh\n") and p / "junk.obj", "not a readable mesh"),
        (lambda p: (p / "broken.urdf").write_text("<robot>") and p, "not a loadable URDF"),
    ],
)
def test_bad_object_sets_get_clear_errors(tmp_path, make, message):
    with pytest.raises(ObjectSetError, match=message):
        load_object_set(str(make(tmp_path)))


def test_degenerate_mesh_is_rejected(tmp_path):
    write_obj(
        tmp_path / "flat.obj", {"flat": TriMesh(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0.0]]), np.array([[0, 1, 2]]))}
    )
    with pytest.raises(ObjectSetError, match="not a closed mesh"):
        load_object_set(str(tmp_path))


# --- object folders as they ship (one subfolder per object) -------------------------------------

BOLT = (0.06, 0.02, 0.01)  # the bolt's mesh, unscaled; its URDF scales it by one half


def _urdf(mesh: str, scale: str = "1 1 1", inertial: str = "0 0 0", rpy: str = "0 0 0") -> str:
    geometry = f'<geometry><mesh filename="{mesh}" scale="{scale}"/></geometry>'
    return (
        f'<robot name="part"><link name="base"><inertial><origin xyz="{inertial}" rpy="{rpy}"/><mass value="0.05"/>'
        '<inertia ixx="1e-6" iyy="1e-6" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial>'
        f"<visual>{geometry}</visual><collision>{geometry}</collision></link></robot>"
    )


def _nan_obj(path):
    path.parent.mkdir(parents=True, exist_ok=True)
    mesh = box_mesh(0.02, 0.02, 0.02)
    write_obj(path, {"part": TriMesh(np.vstack([mesh.vertices[:-1], [np.nan, 0.0, 0.0]]), mesh.faces)})


def _nested_folder(root):
    """bolt/bolt.urdf (its mesh in bolt/meshes/, scaled by 0.5), gear/model.obj beside its textures, plate.stl."""
    import trimesh

    (root / "bolt" / "meshes").mkdir(parents=True)
    write_obj(root / "bolt" / "meshes" / "bolt.obj", {"bolt": box_mesh(*BOLT)})
    centre = " ".join(str(v / 4) for v in BOLT)  # the centre of the scaled mesh: the URDF's inertial origin
    (root / "bolt" / "bolt.urdf").write_text(_urdf("meshes/bolt.obj", "0.5 0.5 0.5", centre))
    (root / "gear").mkdir()
    write_obj(root / "gear" / "model.obj", {"gear": box_mesh(0.03, 0.03, 0.008)})
    (root / "gear" / "model.mtl").write_text("newmtl material_0\nmap_Kd texture.png\n")
    (root / "gear" / "texture.png").write_bytes(b"\x89PNG\r\n\x1a\n")
    trimesh.creation.box(extents=(0.03, 0.03, 0.008)).export(root / "gear" / "nontextured.stl")  # as YCB ships
    trimesh.creation.box(extents=(0.04, 0.03, 0.01)).export(root / "plate.stl")
    return root


def test_nested_object_folders(tmp_path):
    kinds = {k.name: k for k in load_object_set(str(_nested_folder(tmp_path))).kinds}
    assert sorted(kinds) == ["bolt", "gear", "plate"]
    bolt = kinds["bolt"]
    assert bolt.urdf_path is not None and bolt.mass_kg == pytest.approx(0.05)
    np.testing.assert_allclose(bolt.extent_m, np.multiply(BOLT, 0.5), atol=1e-6)  # the URDF's scale
    np.testing.assert_allclose(bolt.bounds_m[1], np.multiply(BOLT, 0.25), atol=1e-6)  # about the centre of mass
    np.testing.assert_allclose(bolt.bounds_m[0], np.multiply(BOLT, -0.25), atol=1e-6)
    np.testing.assert_allclose(kinds["gear"].extent_m, (0.03, 0.03, 0.008), atol=1e-6)
    assert kinds["gear"].mass_kg == pytest.approx(0.03 * 0.03 * 0.008 * STEEL_DENSITY)
    np.testing.assert_allclose(kinds["plate"].extent_m, (0.04, 0.03, 0.01), atol=1e-6)


def test_a_urdf_and_the_mesh_it_names_are_one_part(tmp_path):
    """pybullet_data's random_urdfs files in one flat folder: 100.urdf names 100.obj."""
    write_obj(tmp_path / "100.obj", {"blob": box_mesh(2.0, 2.0, 2.0)})  # 2 m: only the URDF's scale makes it a part
    (tmp_path / "100.mtl").write_text("newmtl blockmat\n")
    (tmp_path / "100.urdf").write_text(_urdf("100.obj", "0.015 0.015 0.015"))
    (kind,) = load_object_set(str(tmp_path)).kinds
    assert kind.name == "100" and kind.urdf_path is not None
    np.testing.assert_allclose(kind.extent_m, (0.03, 0.03, 0.03), atol=1e-6)


def test_shared_names_take_their_relative_paths(tmp_path):
    """Two resolutions of two YCB objects, and a third object with one: only shared names get longer."""
    for rel in ("002_can/google_16k", "002_can/poisson", "003_box/google_16k", "004_mug/google_16k", "004_mug/poisson"):
        (tmp_path / rel).mkdir(parents=True)
        write_obj(tmp_path / rel / "textured.obj", {"part": box_mesh(0.02, 0.02, 0.02)})
    write_obj(tmp_path / "005_bolt.obj", {"part": box_mesh(0.02, 0.01, 0.01)})
    names = [k.name for k in load_object_set(str(tmp_path)).kinds]
    assert names == [
        "002_can/google_16k",
        "002_can/poisson",
        "003_box",
        "004_mug/google_16k",
        "004_mug/poisson",
        "005_bolt",
    ]


def test_same_name_side_by_side_is_told_apart_by_its_suffix(tmp_path):
    import trimesh

    write_obj(tmp_path / "gear.obj", {"gear": box_mesh(0.02, 0.02, 0.01)})
    trimesh.creation.box(extents=(0.02, 0.02, 0.01)).export(tmp_path / "gear.stl")
    (tmp_path / "gear").mkdir()
    write_obj(tmp_path / "gear" / "model.obj", {"gear": box_mesh(0.03, 0.03, 0.01)})
    names = [k.name for k in load_object_set(str(tmp_path)).kinds]
    assert names == ["gear/model.obj", "gear.obj", "gear.stl"]


def test_unusable_meshes_are_skipped_with_one_warning_each(tmp_path):
    import warnings

    from fagl_bench.errors import ObjectSetWarning

    root = _nested_folder(tmp_path)
    _nan_obj(root / "broken" / "model.obj")
    _nan_obj(root / "rivet" / "meshes" / "rivet.obj")
    (root / "rivet" / "rivet.urdf").write_text(_urdf("meshes/rivet.obj", "0.5 0.5 0.5"))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        kinds = load_object_set(str(root)).kinds
    assert sorted(k.name for k in kinds) == ["bolt", "gear", "plate"]
    lines = sorted(str(w.message) for w in caught if issubclass(w.category, ObjectSetWarning))
    assert len(lines) == 2 and all("\n" not in line and line.endswith("skipped") for line in lines)
    assert "broken/model.obj has NaN or infinite vertices" in lines[0]
    assert "rivet.urdf uses" in lines[1] and "rivet.obj, which has NaN" in lines[1]
    assert issubclass(ObjectSetWarning, UserWarning)


@pytest.mark.parametrize(
    "mesh,reason",
    [
        (None, "NaN or infinite vertices"),
        (box_mesh(0.02, 0.02, 0.0), "encloses no volume"),  # 12 triangles, all in one plane
        (TriMesh(np.eye(3) * 0.02, np.array([[0, 1, 2], [0, 2, 1]])), "fewer than 4 triangles"),
    ],
)
def test_a_folder_with_no_usable_mesh_is_an_error(tmp_path, mesh, reason):
    if mesh is None:
        _nan_obj(tmp_path / "part" / "model.obj")
    else:
        (tmp_path / "part").mkdir()
        write_obj(tmp_path / "part" / "model.obj", {"part": mesh})
    with pytest.raises(ObjectSetError, match=f"holds no usable part: .*part/model.obj .*{reason}") as info:
        load_object_set(str(tmp_path))
    assert "\n" not in str(info.value)


def test_scaled_urdf_spawns_at_its_centre_of_mass_and_rests_at_half_size(tmp_path, world):
    kind = load_object_set(str(_nested_folder(tmp_path))).kind("bolt")
    position = (0.02, -0.01, 0.05)
    body = world.add_part(kind, position)
    # the URDF's inertial origin lies off its link origin, yet the centre of mass is where it was put
    assert world.pose(body).position == pytest.approx(position, abs=1e-9)
    world.settle()
    # 5 mm thick, half of 10 mm: its centre rests 2.5 mm up, plus PyBullet's convex margin (about 1 mm)
    assert 0.0025 <= world.pose(body).position[2] <= 0.0045
    lo, hi = world.bounds(body)  # PyBullet's AABB: the scaled 30 x 10 mm, some 8 mm loose (unscaled: 68 x 28)
    assert hi[0] - lo[0] < 0.05 and hi[1] - lo[1] < 0.024


def test_urdf_inertial_frame_becomes_the_part_frame(tmp_path, world):
    """A turned and offset inertial frame: bounds, spawn position and orientation all refer to it."""
    write_obj(tmp_path / "bar.obj", {"bar": box_mesh(0.04, 0.02, 0.01)})
    (tmp_path / "bar.urdf").write_text(_urdf("bar.obj", inertial="0.02 0.01 0.005", rpy="0 0 0.5"))
    kind = load_object_set(str(tmp_path)).kind("bar")
    c, s = np.cos(0.5), np.sin(0.5)
    corners = box_mesh(0.04, 0.02, 0.01).vertices - (0.02, 0.01, 0.005)
    in_frame = corners @ np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])  # R^T applied to each row
    np.testing.assert_allclose(kind.bounds_m, (in_frame.min(axis=0), in_frame.max(axis=0)), atol=1e-6)
    body = world.add_part(kind, (0.0, 0.0, 0.05))
    pose = world.pose(body)
    assert pose.position == pytest.approx((0.0, 0.0, 0.05), abs=1e-9)
    assert pose.orientation == pytest.approx((0.0, 0.0, 0.0, 1.0), abs=1e-9)


def test_the_cli_says_a_skipped_mesh_in_one_warning_line(tmp_path):
    from typer.testing import CliRunner

    from fagl_bench.cli import app

    root = _nested_folder(tmp_path)
    _nan_obj(root / "broken" / "model.obj")
    result = CliRunner().invoke(app, ["objects", "--set", str(root), "--json"])
    assert result.exit_code == 0, result.output
    warning = [line for line in result.output.splitlines() if line.startswith("warning:")]
    assert len(warning) == 1 and "broken/model.obj has NaN" in warning[0] and warning[0].endswith("skipped")
    assert "Traceback" not in result.output and "ObjectSetWarning" not in result.output
