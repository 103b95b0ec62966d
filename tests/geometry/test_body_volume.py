"""The voxel body the proposals are found in."""
import numpy as np
import trimesh

from kinskel_usd.geometry.body_volume import grid_turn


def test_the_widest_horizontal_direction_is_laid_along_a_grid_axis():
    box = trimesh.creation.box(extents=(1.0, 2.0, 0.3))  # wide along x, tall along y
    up = np.array([0.0, 1, 0])
    for degrees in (0, 20, 35, 60, 100):
        a = np.radians(degrees)
        about_up = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
        points = box.vertices @ about_up.T
        turn = grid_turn(points, up)
        laid = points @ turn.T
        assert np.allclose(turn @ up, up) and np.allclose(turn @ turn.T, np.eye(3))
        extents = np.sort(np.ptp(laid, axis=0))
        assert np.allclose(extents, [0.3, 1.0, 2.0], atol=1e-9), (degrees, extents)


def test_no_turn_when_up_is_not_a_grid_axis():
    up = np.array([0.0, 1, 1]) / np.sqrt(2)
    points = np.random.default_rng(0).normal(size=(50, 3))
    assert np.allclose(grid_turn(points, up), np.eye(3))
