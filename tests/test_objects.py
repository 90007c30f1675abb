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
