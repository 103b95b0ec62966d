import numpy as np

from kinskel_usd.geometry.contraction import contract
from kinskel_usd.geometry.laplacian import cotangent_laplacian
from shapes import capped_cylinder


def test_laplacian_rows_sum_to_zero_and_is_symmetric_without_caps():
    points, triangles = capped_cylinder()
    laplacian = cotangent_laplacian(points, triangles, mollify=0, row_cap=np.inf)
    assert np.allclose(np.asarray(laplacian.sum(axis=1)).ravel(), 0, atol=1e-9)
    assert abs(laplacian - laplacian.T).max() < 1e-9


def test_cylinder_contracts_onto_its_axis():
    points, triangles = capped_cylinder(radius=1.0, length=10.0)
    result = contract(points, triangles)
    assert result.contracted, result.summary()
    assert result.area_ratio < 0.05
    assert 2 <= result.iterations <= 12
    middle = (points[:, 1] > 2) & (points[:, 1] < 8)
    off_axis = np.linalg.norm(result.vertices[middle][:, [0, 2]], axis=1)
    assert off_axis.max() < 0.05  # radius 1: the shell has collapsed onto the axis
    # points stay at their height along the axis (no sliding to the ends)
    assert np.abs(result.vertices[middle, 1] - points[middle, 1]).max() < 0.6


def test_contraction_does_not_depend_on_units():
    points, triangles = capped_cylinder()
    reference = contract(points, triangles)
    for scale in (1e-3, 1e3):
        scaled = contract(points * scale, triangles)
        assert scaled.iterations == reference.iterations
        assert np.allclose(scaled.vertices / scale, reference.vertices, atol=1e-6 * 10)


def test_result_says_why_it_stopped_and_history_is_kept():
    points, triangles = capped_cylinder()
    result = contract(points, triangles)
    assert result.stop_reason
    assert [h["iteration"] for h in result.history][: result.iterations] == list(range(1, result.iterations + 1))
    assert result.volume_ratio is not None and result.volume_ratio < 1e-3


def test_input_is_not_modified():
    points, triangles = capped_cylinder()
    before = points.copy()
    contract(points, triangles)
    assert np.array_equal(points, before)
