"""Sparse SPD solves: the answer of a direct solve, refactoring that keeps or redoes the
ordering, one or many right-hand sides."""
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
import trimesh

from kinskel_usd.geometry.laplacian import cotangent_laplacian
from kinskel_usd.geometry.spd_solve import spd_factor


def _contraction_matrix(weight=3.0, seed=0):
    """``w^2 L^T L + D``, the matrix contraction solves, on a sphere."""
    sphere = trimesh.creation.icosphere(subdivisions=3)
    vertices = np.asarray(sphere.vertices) * (1 + 0.1 * np.random.default_rng(seed).random((642, 1)))
    laplacian = cotangent_laplacian(vertices, np.asarray(sphere.faces))
    return (weight ** 2 * (laplacian.T @ laplacian) + sp.eye(len(vertices))).tocsc()


def test_solves_like_a_direct_solve_for_one_and_for_many_right_hand_sides():
    matrix = _contraction_matrix()
    rhs = np.random.default_rng(1).normal(size=(matrix.shape[0], 3))
    expected = spla.spsolve(matrix, rhs)
    factor = spd_factor(matrix)
    assert np.allclose(factor.solve(rhs), expected, atol=1e-9)
    assert np.allclose(factor.solve(rhs[:, 1]), expected[:, 1], atol=1e-9)


def test_refactoring_a_matrix_of_the_same_pattern_gives_its_own_answer():
    first, second = _contraction_matrix(3.0, seed=0), _contraction_matrix(30.0, seed=1)
    assert np.array_equal(first.indices, second.indices)
    rhs = np.random.default_rng(2).normal(size=first.shape[0])
    factor = spd_factor(first)
    again = spd_factor(second, factor)
    assert again is factor
    assert np.allclose(again.solve(rhs), spla.spsolve(second, rhs), atol=1e-9)


def test_refactoring_a_matrix_of_another_pattern_starts_over():
    matrix = _contraction_matrix()
    factor = spd_factor(matrix)
    other = sp.diags(np.arange(1.0, 5.0)).tocsc()  # another size and pattern altogether
    assert np.allclose(spd_factor(other, factor).solve(np.ones(4)), 1 / np.arange(1.0, 5.0))
    # a pattern that lost entries (a zero the product dropped) is factored afresh as well
    dropped = matrix.tolil()
    row, col = 0, matrix[:, 0].nonzero()[0][-1]
    dropped[row, col] = dropped[col, row] = 0.0
    dropped = dropped.tocsc()
    dropped.eliminate_zeros()
    rhs = np.ones(matrix.shape[0])
    assert np.allclose(spd_factor(dropped, spd_factor(matrix)).solve(rhs), spla.spsolve(dropped, rhs),
                       atol=1e-9)
