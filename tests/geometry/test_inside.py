"""Inside/outside on a voxel grid, against the exact answer for a sphere and a torus."""
import numpy as np
import trimesh

from kinskel_usd.geometry.inside import InsideGrid, height_over_column


def test_a_sphere_is_inside_where_it_should_be():
    sphere = trimesh.creation.icosphere(subdivisions=4, radius=1.0)
    grid = InsideGrid(np.asarray(sphere.vertices), np.asarray(sphere.faces), resolution=64)
    points = np.random.default_rng(0).uniform(-1.5, 1.5, (20000, 3))
    radius = np.linalg.norm(points, axis=1)
    clear = np.abs(radius - 1.0) > 2 * grid.cell  # away from the surface by two cells
    assert np.array_equal(grid.contains(points)[clear], (radius < 1.0)[clear])


def test_the_hole_of_a_torus_is_outside():
    torus = trimesh.creation.torus(major_radius=1.0, minor_radius=0.3)
    grid = InsideGrid(np.asarray(torus.vertices), np.asarray(torus.faces), resolution=96)
    assert not grid.contains(np.array([0.0, 0.0, 0.0]))
    assert grid.contains(np.array([1.0, 0.0, 0.0])) and grid.contains(np.array([0.0, -1.0, 0.0]))
    assert not grid.contains(np.array([0.0, 0.0, 0.5]))


def test_height_over_column():
    triangle = np.array([[[0.0, 0.0], [2.0, 0.0], [0.0, 2.0]]])
    z = np.array([[1.0, 3.0, 5.0]])
    assert np.allclose(height_over_column(triangle, z, np.array([0.5]), np.array([0.5])), 2.5)
    assert np.isnan(height_over_column(triangle, z, np.array([3]), np.array([3]))).all()
