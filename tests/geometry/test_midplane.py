"""The midplane a standing body's left and right joints mirror each other in."""
import numpy as np

from kinskel_usd.geometry.midplane import across_the_body, mirror_confidence, standing_line
from kinskel_usd.roles import CENTRE, LEFT, RIGHT

LEFT_AXIS, UP = np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])


def _leaning(degrees):
    a = np.radians(degrees)
    return np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])


def test_a_line_within_the_noise_of_up_is_up():
    assert np.array_equal(standing_line([0, 0, 0], [0.03, 1.0, 0], UP), UP)  # 1.7 degrees
    lean = standing_line([0, 0, 0], [0.1, 1.0, 0], UP)
    assert np.allclose(lean, np.array([0.1, 1.0, 0]) / np.linalg.norm([0.1, 1.0, 0]))


def test_left_and_right_lie_square_to_the_line_the_body_stands_along():
    assert np.array_equal(across_the_body(LEFT_AXIS, UP), LEFT_AXIS)
    turn = _leaning(4.0)
    standing = standing_line(np.zeros(3), turn @ [0.0, 1.4, 0.0], UP)
    assert np.allclose(across_the_body(LEFT_AXIS, standing), turn @ LEFT_AXIS)


def test_twins_far_from_mirror_images_lose_their_confidence():
    entries = [("hips", CENTRE), ("hand", LEFT), ("hand", RIGHT), ("foot", LEFT), ("foot", RIGHT)]
    positions = np.array([[0, 1.0, 0], [0.5, 1.0, 0], [-0.5, 1.0, 0],
                          [0.1, 0.0, 0], [-0.1, 0.0, 0.1]])  # a foot 0.1 ahead of the other
    feature = np.array([1.0, 0.8, 0.8, 1.0, 1.0])
    confidence = mirror_confidence(positions, feature, {}, entries, np.zeros(3), LEFT_AXIS, 1.0)
    assert np.allclose(confidence, [1.0, 0.8, 0.8, 0.0, 0.0])
    # a known twin is a marker on the skin: nothing is compared with it
    confidence = mirror_confidence(positions, feature, {4: None}, entries, np.zeros(3),
                                   LEFT_AXIS, 1.0)
    assert np.allclose(confidence, [1.0, 0.8, 0.8, 1.0, 1.0])

