import numpy as np

from kinskel_usd.geometry.closest import closest_points


def _brute_force(vertices, triangles, points):
    from kinskel_usd.geometry.closest import _pair_distances

    corners = vertices[triangles]
    n, t = len(points), len(triangles)
    query, triangle = np.repeat(np.arange(n), t), np.tile(np.arange(t), n)
    _, distance = _pair_distances(points, corners, query, triangle)
    return distance.reshape(n, t).min(axis=1)


def test_long_thin_triangles_are_not_missed():
    # a fan of 40 small triangles near the origin, and one long sliver whose centre is far
    # away but whose edge passes right by the query point
    rng = np.random.default_rng(3)
    small = rng.uniform(-0.2, 0.2, (120, 3)) + [5.0, 0, 0]
    sliver = np.array([[-50.0, 0.3, 0.0], [50.0, 0.3, 0.0], [50.0, 0.31, 0.0]])
    vertices = np.concatenate([small, sliver])
    triangles = np.concatenate([np.arange(120).reshape(40, 3), [[120, 121, 122]]])
    triangle, barycentric, distance = closest_points(vertices, triangles, np.zeros((1, 3)))
    assert triangle[0] == 40
    assert abs(distance[0] - 0.3) < 1e-9
    point = barycentric[0] @ vertices[triangles[40]]
    assert np.allclose(point, [0.0, 0.3, 0.0], atol=1e-9)


def test_equals_brute_force_on_random_soup_and_a_sphere():
    import trimesh

    rng = np.random.default_rng(7)
    soup = rng.normal(size=(300, 3)) * [10, 1, 1]
    soup_triangles = rng.integers(0, 300, (200, 3))
    sphere = trimesh.creation.icosphere(subdivisions=2)
    for vertices, triangles in ((soup, soup_triangles),
                                (np.asarray(sphere.vertices), np.asarray(sphere.faces))):
        points = rng.normal(size=(400, 3)) * 2
        triangle, barycentric, distance = closest_points(vertices, triangles, points)
        assert np.allclose(distance, _brute_force(vertices, triangles, points), atol=1e-12)
        nearest = np.einsum("ij,ijk->ik", barycentric, vertices[triangles[triangle]])
        assert np.allclose(np.linalg.norm(nearest - points, axis=1), distance, atol=1e-12)
        assert np.all(barycentric >= -1e-12) and np.allclose(barycentric.sum(axis=1), 1)


def test_points_on_the_surface_are_at_distance_zero():
    import trimesh

    sphere = trimesh.creation.icosphere(subdivisions=1)
    vertices, triangles = np.asarray(sphere.vertices), np.asarray(sphere.faces)
    centres = vertices[triangles].mean(axis=1)
    triangle, _, distance = closest_points(vertices, triangles, centres)
    assert np.allclose(distance, 0, atol=1e-12)
    assert np.array_equal(triangle, np.arange(len(triangles)))
