import numpy as np
import pytest

from kinskel_usd.errors import BadInputError
from kinskel_usd.geometry.surface import prepare_surface, triangulate
from kinskel_usd.model import Markers, PolygonMesh


def test_triangulate_fans_quads_and_ngons():
    counts = np.array([3, 4, 5])
    indices = np.arange(12)
    triangles, face = triangulate(counts, indices)
    assert triangles.tolist() == [[0, 1, 2], [3, 4, 5], [3, 5, 6], [7, 8, 9], [7, 9, 10], [7, 10, 11]]
    assert face.tolist() == [0, 1, 1, 2, 2, 2]


def test_weld_merges_duplicates_and_maps_every_point_back():
    # two triangles of a square, the shared edge's points duplicated
    points = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [1, 1, 0], [0, 1, 0], [0, 0, 0]], float)
    surface = prepare_surface(points, [3, 3], [0, 1, 2, 3, 4, 5])
    assert len(surface.vertices) == 4
    assert np.allclose(surface.to_input_units(surface.vertices[surface.point_vertex]), points)


def test_degenerate_faces_are_dropped_and_counted():
    points = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [2, 0, 0]], float)
    # second face is collinear (zero area), third repeats a vertex
    surface = prepare_surface(points, [3, 3, 3], [0, 1, 2, 0, 1, 3, 0, 0, 2])
    assert len(surface.triangles) == 1
    assert surface.dropped_triangles == 2
    # the point only used by dropped faces still maps to a vertex
    assert surface.point_vertex.shape == (4,)


def test_scale_is_normalised_and_input_untouched():
    points = np.random.default_rng(0).normal(size=(10, 3)) * 1000
    before = points.copy()
    surface = prepare_surface(points, [3] * 3, [0, 1, 2, 3, 4, 5, 6, 7, 8])
    assert np.array_equal(points, before)
    assert np.isclose(np.linalg.norm(np.ptp(surface.vertices, axis=0)), 1.0)


def test_a_stray_point_no_face_uses_does_not_set_the_scale():
    """An exporter's spare vertex a million units off: the body keeps its size (it had been
    shrunk to a few weld cells, its joints 6.6 % of the height off), and the stray point maps
    to the body's nearest vertex."""
    import trimesh

    sphere = trimesh.creation.icosphere(3)
    points = np.vstack([sphere.vertices, [[1e6, 1e6, 1e6]]])
    faces = np.asarray(sphere.faces)
    surface = prepare_surface(points, np.full(len(faces), 3), faces.ravel())
    assert len(surface.vertices) == len(sphere.vertices) and len(surface.triangles) == len(faces)
    assert np.isclose(np.linalg.norm(np.ptp(surface.vertices, axis=0)), 1.0, rtol=1e-3)
    nearest = sphere.vertices[np.argmin(np.linalg.norm(sphere.vertices - 1e6, axis=1))]
    assert np.allclose(surface.to_input_units(surface.vertices[surface.point_vertex[-1]]), nearest)


def test_polygon_mesh_checks_its_input():
    with pytest.raises(BadInputError, match="not finite"):
        PolygonMesh([[0, 0, np.nan], [1, 0, 0], [0, 1, 0]], [3], [0, 1, 2], name="m")
    with pytest.raises(BadInputError, match="no faces"):
        PolygonMesh([[0, 0, 0]], [], [], name="m")
    with pytest.raises(BadInputError, match="outside"):
        PolygonMesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [3], [0, 1, 5], name="m")
    with pytest.raises(BadInputError, match="fewer than 3"):
        PolygonMesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [2, 1], [0, 1, 2], name="m")


def test_markers_refuse_duplicates_and_bad_shapes():
    with pytest.raises(BadInputError, match="marked twice"):
        Markers(("Hips", "Hips"), [[0, 0, 0], [1, 0, 0]])
    with pytest.raises(BadInputError, match="2 names but 1"):
        Markers(("Hips", "Spine"), [[0, 0, 0]])


def test_triangles_pass_through_triangulation_as_they_are():
    from kinskel_usd.geometry.surface import triangulate

    indices = np.random.default_rng(3).integers(0, 50, 3 * 40)
    triangles, face = triangulate(np.full(40, 3), indices)
    assert (triangles == indices.reshape(-1, 3)).all() and (face == np.arange(40)).all()
    # one quad among them: fans, with the same triangles before it
    triangles, face = triangulate(np.r_[np.full(39, 3), 4], np.r_[indices[:117], 7, 8, 9, 10])
    assert (triangles[:39] == indices[:117].reshape(-1, 3)).all()
    assert triangles[39:].tolist() == [[7, 8, 9], [7, 9, 10]] and face[39:].tolist() == [39, 39]


def test_holes_are_capped_facing_the_way_their_rims_face():
    import trimesh

    from kinskel_usd.geometry.surface import capped, edge_uses, enclosed_volume

    sphere = trimesh.creation.icosphere(subdivisions=3)
    vertices, triangles = np.asarray(sphere.vertices), np.asarray(sphere.faces)
    height = vertices[triangles].mean(axis=1)[:, 2]
    open_both_ends = triangles[(height < 0.8) & (height > -0.8)]
    closed_vertices, closed_triangles = capped(vertices, open_both_ends)
    assert len(closed_vertices) == len(vertices) + 2  # one middle per hole
    assert (edge_uses(closed_triangles)[1] == 2).all()
    # facing out as the rest: the volume is positive and near the sphere's
    volume = enclosed_volume(closed_vertices, closed_triangles)
    assert 0.9 * enclosed_volume(vertices, triangles) < volume < enclosed_volume(vertices, triangles)
    # a closed surface comes back as it was
    same_vertices, same_triangles = capped(vertices, triangles)
    assert same_vertices is vertices and np.array_equal(same_triangles, triangles)
