"""Rays against triangle surfaces: crossings, entering, shared edges counted once."""
import numpy as np
import trimesh

from kinskel_usd.geometry.rays import RayCaster


def _box():
    box = trimesh.creation.box(extents=(2.0, 2.0, 2.0))
    return np.asarray(box.vertices), np.asarray(box.faces)


def test_a_ray_through_a_box_enters_then_leaves():
    rays = RayCaster(*_box())
    distances, entering = rays.crossings(np.array([0.3, 0.2, -5.0]), np.array([0, 0, 1.0]))
    assert np.allclose(distances, [4.0, 6.0]) and entering.tolist() == [True, False]
    # distances are in the units of the direction
    distances, _ = rays.crossings(np.array([0.3, 0.2, -5.0]), np.array([0, 0, 2.0]))
    assert np.allclose(distances, [2.0, 3.0])


def test_a_ray_along_a_shared_edge_counts_each_crossing_once():
    rays = RayCaster(*_box())
    # the box's faces are split along their diagonals: aim at a diagonal through the middle
    distances, entering = rays.crossings(np.array([0.0, 0.0, -5.0]), np.array([0, 0, 1.0]))
    assert np.allclose(distances, [4.0, 6.0]) and entering.tolist() == [True, False]


def test_misses_and_rays_pointing_away_have_no_crossings():
    rays = RayCaster(*_box())
    assert len(rays.crossings(np.array([3.0, 0, -5.0]), np.array([0, 0, 1.0]))[0]) == 0
    assert len(rays.crossings(np.array([0.2, 0, -5.0]), np.array([0, 0, -1.0]))[0]) == 0


def test_crossings_agree_with_trimesh_on_a_sphere():
    sphere = trimesh.creation.icosphere(subdivisions=3)
    rays = RayCaster(np.asarray(sphere.vertices), np.asarray(sphere.faces))
    rng = np.random.default_rng(2)
    for _ in range(20):
        origin = rng.normal(size=3) * 0.3
        direction = rng.normal(size=3)
        direction /= np.linalg.norm(direction)
        distances, entering = rays.crossings(origin, direction)
        assert len(distances) == 1 and not entering[0]  # from inside: one exit
        hit = origin + distances[0] * direction
        _, gap, _ = trimesh.proximity.closest_point_naive(sphere, hit[None])
        assert gap[0] < 1e-9


def test_chords_are_measured_on_the_surface():
    sphere = trimesh.creation.icosphere(subdivisions=4, radius=0.1)
    rays = RayCaster(sphere.vertices, sphere.faces)
    # through the centre: the diameter; from outside the surface: none
    assert abs(rays.chord(np.zeros(3), np.array([1.0, 0, 0])) - 0.2) < 1e-3
    assert rays.chord(np.array([0.0, 0, 0.5]), np.array([1.0, 0, 0])) is None
