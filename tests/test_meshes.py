import numpy as np
import pytest

from fagl_bench.sim.meshes import TriMesh, hull_volume, mass_properties, mesh_volume, read_obj_groups, write_obj


def box_mesh(sx, sy, sz, offset=(0.0, 0.0, 0.0)) -> TriMesh:
    corners = np.array([[x, y, z] for x in (0, sx) for y in (0, sy) for z in (0, sz)], dtype=float) + offset
    # outward-oriented triangles of the 6 faces (corner index = 4x + 2y + z)
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    faces = [tri for a, b, c, d in quads for tri in ((a, b, c), (a, c, d))]
    return TriMesh(corners, np.array(faces))


def test_box_mass_properties_match_the_closed_form():
    sx, sy, sz = 0.04, 0.02, 0.01
    props = mass_properties(box_mesh(sx, sy, sz, offset=(0.1, -0.2, 0.3)))
    assert props.volume == pytest.approx(sx * sy * sz)
    np.testing.assert_allclose(props.center, [0.1 + sx / 2, -0.2 + sy / 2, 0.3 + sz / 2], atol=1e-12)
    v = sx * sy * sz
    expected = np.diag([v * (sy**2 + sz**2) / 12, v * (sx**2 + sz**2) / 12, v * (sx**2 + sy**2) / 12])
    np.testing.assert_allclose(props.inertia, expected, rtol=1e-9, atol=1e-18)


def test_inside_out_mesh_has_negative_volume():
    mesh = box_mesh(1, 1, 1)
    flipped = TriMesh(mesh.vertices, mesh.faces[:, ::-1])
    assert mesh_volume(flipped) == pytest.approx(-1.0)
    assert hull_volume(mesh.vertices) == pytest.approx(1.0)


def test_obj_groups_round_trip(tmp_path):
    a, b = box_mesh(1, 1, 1), box_mesh(2, 1, 1, offset=(5, 0, 0))
    write_obj(tmp_path / "two.obj", {"a": a, "b": b}, header="test")
    groups = read_obj_groups(tmp_path / "two.obj")
    assert list(groups) == ["a", "b"]
    assert mesh_volume(groups["a"]) == pytest.approx(1.0)
    assert mesh_volume(groups["b"]) == pytest.approx(2.0)


def test_obj_without_triangles_is_rejected(tmp_path):
    (tmp_path / "empty.obj").write_text("# nothing here\nv 0 0 0\n")
    with pytest.raises(ValueError):
        read_obj_groups(tmp_path / "empty.obj")
