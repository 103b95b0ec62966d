"""Where several estimates of the same points agree."""
import numpy as np

from kinskel_usd.geometry.consensus import agreed_points


def test_the_estimates_that_agree_are_averaged_and_one_far_off_is_left_out():
    estimates = np.array([[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]],
                          [[0.2, 0.0, 0.0], [1.0, 0.1, 0.0]],
                          [[5.0, 0.0, 0.0], [1.0, 0.2, 0.0]]])
    points, counted = agreed_points(estimates, 0.5)
    assert np.allclose(points, [[0.1, 0.0, 0.0], [1.0, 0.1, 0.0]])
    assert counted.tolist() == [[True, True], [True, True], [False, True]]


def test_where_no_estimate_is_near_the_median_the_median_is_taken():
    estimates = np.array([[[0.0, 0.0, 0.0]], [[0.0, 3.0, 0.0]], [[3.0, 0.0, 0.0]]])
    points, counted = agreed_points(estimates, 0.5)
    assert np.allclose(points, [[0.0, 0.0, 0.0]]) and counted[:, 0].tolist() == [True, False, False]
    estimates = np.array([[[0.0, 0.0, 0.0]], [[0.0, 3.0, 3.0]], [[3.0, 3.0, 0.0]]])
    points, counted = agreed_points(estimates, 0.5)  # the median (0, 3, 0) is none of them
    assert np.allclose(points, [[0.0, 3.0, 0.0]]) and not counted.any()
