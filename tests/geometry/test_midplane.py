"""The midplane a standing body's left and right joints mirror each other in."""
import numpy as np

from kinskel_usd.geometry.midplane import across_the_body, mirror_confidence
from kinskel_usd.roles import CENTRE, LEFT, RIGHT

LEFT_AXIS = np.array([1.0, 0.0, 0.0])


def _leaning(degrees):
    a = np.radians(degrees)
    return np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])


def test_an_upright_body_and_one_within_the_noise_keep_the_stage_s_left():
    shoulders, ankles = [[0.2, 1.4, 0], [-0.2, 1.4, 0]], [[0.1, 0.05, 0], [-0.1, 0.05, 0]]
    assert np.array_equal(across_the_body(LEFT_AXIS, shoulders, ankles), LEFT_AXIS)
    turn = _leaning(0.8)  # under LEAN_NOISE
    leaning = across_the_body(LEFT_AXIS, np.array(shoulders) @ turn.T, np.array(ankles) @ turn.T)
    assert np.array_equal(leaning, LEFT_AXIS)


def test_a_leaning_body_leans_its_left_right_direction_with_it():
    turn = _leaning(4.0)
    shoulders = np.array([[0.2, 1.4, 0], [-0.2, 1.4, 0]]) @ turn.T
    ankles = np.array([[0.1, 0.05, 0], [-0.1, 0.05, 0]]) @ turn.T
    across = across_the_body(LEFT_AXIS, shoulders, ankles)
    assert np.allclose(across, turn @ LEFT_AXIS)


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
