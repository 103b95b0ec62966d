"""Shells worn over the body (clothes, hair) are told from a character's own parts."""
import numpy as np
import pytest
import trimesh

from kinskel_usd.geometry.layers import layer_shells
from kinskel_usd.geometry.surface import mesh_parts, prepare_surface, triangle_areas


def _judged(pieces):
    """Which of ``pieces`` (``(points, triangles)`` each; or a piece of several shells) are
    layers, judged as the proxy judges them: welded and normalised, every shell of 0.2 % of
    the area or more."""
    points, triangles, piece, start = [], [], [], 0
    for k, (p, t) in enumerate(pieces):
        points.append(np.asarray(p, float))
        triangles.append(np.asarray(t) + start)
        piece.append(np.full(len(p), k))
        start += len(p)
    points, triangles, piece = np.vstack(points), np.vstack(triangles), np.concatenate(piece)
    surface = prepare_surface(points, np.full(len(triangles), 3), triangles.ravel())
    part = mesh_parts(surface.vertices, surface.triangles)[surface.triangles[:, 0]]
    areas = triangle_areas(surface.vertices, surface.triangles)
    share = np.bincount(part, areas) / areas.sum()
    shells = [s for s in np.unique(part) if share[s] >= 0.002]
    layers = layer_shells(surface.vertices, surface.triangles, part, shells)
    corner = surface.to_input_units(surface.vertices[[surface.triangles[part == s][0, 0]
                                                      for s in layers]])
    return sorted(int(piece[np.argmin(np.linalg.norm(points - c, axis=1))]) for c in corner)


def _sleeve(radius, length=4.0, open_ends=True):
    """A tube around the Y axis (an open sleeve), or a closed capsule."""
    if open_ends:
        tube = trimesh.creation.cylinder(radius=radius, height=length, sections=32)
        keep = np.abs(tube.face_normals[:, 2]) < 0.5  # without its caps
        tube = trimesh.Trimesh(tube.vertices, tube.faces[keep])
    else:
        tube = trimesh.creation.capsule(height=length, radius=radius, count=[32, 32])
    tube.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0]))
    return np.asarray(tube.vertices), np.asarray(tube.faces)


def test_a_sleeve_over_an_arm_is_a_layer_and_the_arm_is_not():
    arm = _sleeve(0.5, 4.0, open_ends=False)
    assert _judged([arm, _sleeve(0.56, 3.0)]) == [1]


def test_a_jacket_over_a_shirt_over_the_arm_are_both_layers():
    """Peeled from the outside in: the shirt's nearest surface is the jacket outside it."""
    arm = _sleeve(0.5, 4.0, open_ends=False)
    assert _judged([arm, _sleeve(0.56, 3.0), _sleeve(0.62, 2.8)]) == [1, 2]


def test_a_layer_wound_inwards_is_still_a_layer():
    arm = _sleeve(0.5, 4.0, open_ends=False)
    points, faces = _sleeve(0.56, 3.0)
    assert _judged([arm, (points, faces[:, ::-1])]) == [1]


def test_parts_side_by_side_or_end_to_end_are_not_layers():
    upper = _sleeve(0.5, 3.0, open_ends=False)
    lower = (upper[0] + [0, 4.1, 0], upper[1])  # a mannequin's forearm beyond a gap
    beside = (upper[0] + [1.05, 0, 0], upper[1])  # a leg beside the other
    assert _judged([upper, lower, beside]) == []


def test_a_sleeve_far_off_the_arm_is_not_a_layer():
    arm = _sleeve(0.5, 4.0, open_ends=False)
    assert _judged([arm, _sleeve(1.5, 3.0)]) == []


@pytest.mark.parametrize("name", ["robot_expressive", "quaternius_male"])
def test_a_segmented_character_has_no_layers(name):
    """RobotExpressive's 63 parts and the Quaternius body with its eyes and brows: parts of
    their own, none worn over another (the robot's most covered part: 44 % of its area)."""
    from realdata import character

    points, triangles, _ = character(name)
    assert _judged([(points, triangles)]) == []


def test_a_generated_mannequin_has_no_layers():
    from kinskel_usd.geometry.sample_characters import make_segmented_mannequin

    for arm_angle in (0.0, 45.0):
        for gap in (0.0, 0.02):
            figure = make_segmented_mannequin(arm_angle=arm_angle, gap=gap)
            counts, indices = figure.face_counts, figure.face_indices
            surface = prepare_surface(figure.points, counts, indices)
            assert _judged([(surface.vertices, surface.triangles)]) == []


def test_clothes_on_a_real_body_are_layers_and_the_body_is_not():
    from clothes_fixture import dressed

    points, triangles, layers, _, _ = dressed(offsets=(0.003, 0.025))
    assert _judged([(points, triangles)] + layers) == [1, 2]


def test_a_garment_given_a_thickness_is_a_layer():
    """Its inner side faces the body: parallel to the skin, the other way round."""
    from clothes_fixture import dressed, thickened

    from kinskel_usd.geometry.surface import is_closed

    points, triangles, (inner, outer), _, _ = dressed(offsets=(0.006, 0.015))
    garment = thickened(inner, outer)
    assert is_closed(garment[1])
    assert _judged([(points, triangles), garment]) == [1]
