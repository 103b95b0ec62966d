"""Joints between separate parts, on capped cylinders whose contracted curve is their axis."""
import numpy as np
from scipy.spatial import cKDTree

from kinskel_usd.geometry.part_joints import across_the_gap, along_the_bone
from shapes import capped_cylinder


def _parts(*cylinders):
    """Separate capped cylinders ``(radius, bottom, top, x, rings, segments)`` along +Y:
    vertices, triangles, their contracted places (the axis) and part numbers."""
    points, triangles, contracted, part = [], [], [], []
    offset = 0
    for k, (radius, bottom, top, x, rings, segments) in enumerate(cylinders):
        p, t = capped_cylinder(radius, top - bottom, rings=rings, segments=segments)
        p = p + [x, bottom, 0.0]
        points.append(p)
        triangles.append(t + offset)
        contracted.append(np.column_stack([np.full(len(p), x),
                                           np.clip(p[:, 1], bottom + radius, top - radius),
                                           np.zeros(len(p))]))
        part.append(np.full(len(p), k))
        offset += len(p)
    return (np.concatenate(points), np.concatenate(triangles), np.concatenate(contracted),
            np.concatenate(part))


TRUNK = (2.0, 10.5, 16.5, 0.0, 30, 48)  # the biggest part, above a 0.5 gap


def test_a_segment_root_goes_to_the_middle_of_the_gap_on_the_segments_axis():
    vertices, triangles, contracted, part = _parts((1.0, 0.0, 10.0, 0.0, 40, 24), TRUNK)
    marker, child = np.array([0.0, 10.3, 1.0]), np.array([0.0, 0.5, 0.0])
    place = along_the_bone(vertices, triangles, contracted, part, marker, child)
    np.testing.assert_allclose(place, [0.0, 10.25, 0.0], atol=1e-6)


def test_a_segment_whose_end_passes_into_the_next_part_keeps_its_joint():
    vertices, triangles, contracted, part = _parts((1.0, 0.0, 11.0, 0.0, 40, 24), TRUNK)
    marker, child = np.array([0.0, 10.5, 1.0]), np.array([0.0, 0.5, 0.0])
    assert along_the_bone(vertices, triangles, contracted, part, marker, child) is None


def test_no_segment_root_on_the_biggest_part_or_on_a_plate_beside_the_bone():
    # the limb is the biggest part (a one-piece body, a loose bit beside it)
    vertices, triangles, contracted, part = _parts((1.0, 0.0, 10.0, 0.0, 40, 24),
                                                   (0.5, 10.5, 11.5, 0.0, 4, 8))
    marker, child = np.array([0.0, 10.3, 1.0]), np.array([0.0, 0.5, 0.0])
    assert along_the_bone(vertices, triangles, contracted, part, marker, child) is None
    # ... or a whole body under a bigger part (a hat, clothes): its end is not the joint's
    vertices, triangles, contracted, part = _parts((1.0, -30.0, 10.0, 0.0, 160, 24),
                                                   (3.0, 10.5, 12.5, 0.0, 100, 96))
    assert (part == 1).sum() > (part == 0).sum()
    near_the_end = np.array([0.0, 9.0, 1.0]), np.array([0.0, 4.0, 0.0])
    assert along_the_bone(vertices, triangles, contracted, part, *near_the_end) is None
    # a plate beside the bone passes nearer its middle than the trunk does
    vertices, triangles, contracted, part = _parts((0.3, 2.0, 9.0, 3.0, 20, 12), TRUNK)
    assert along_the_bone(vertices, triangles, contracted, part, marker, child) is None


def test_a_joint_placed_deep_in_one_part_finds_the_gap_at_its_marker():
    # an elbow between two coaxial segments, placed along a line that ran into one of them
    vertices, triangles, contracted, part = _parts((1.0, 0.0, 10.0, 0.0, 40, 24),
                                                   (1.0, 10.5, 20.5, 0.0, 40, 24))
    tree = cKDTree(vertices)
    marker, deep = np.array([0.0, 10.0, 1.0]), np.array([0.0, 7.5, 0.0])
    seed = int(tree.query(marker)[1])
    reach = 2.0  # the limb's thickness from the front
    assert across_the_gap(vertices, contracted, part, tree, seed, deep, reach) is None
    middle = across_the_gap(vertices, contracted, part, tree, seed, deep, reach, marker)
    # the closest pair of the two ends' vertices: their rims or centres, 0.5 apart
    assert middle is not None and abs(middle[1] - 10.25) < 1e-6
