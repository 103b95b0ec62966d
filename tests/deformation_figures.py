"""How a skinned body deforms when a joint bends (used by tests and benchmarks)."""
import numpy as np

from kinskel_usd.geometry.inside import height_over_column
from kinskel_usd.geometry.skinning import linear_blend_skinning
from kinskel_usd.geometry.surface import enclosed_volume, triangulate, unique_edges
from kinskel_usd.motion.pose import turned_pose

BENDS = ("LeftLeg", "RightLeg", "LeftForeArm", "RightForeArm")


def deformation(mesh, rigs, joint, radius=0.08):
    """Bend ``joint`` by 90 degrees about its X axis with each rig of ``rigs`` (kind -> MeshRig).

    Returns ``({kind: (median, p95, max of |dl|/l near the joint, |dV|/V, volume covered
    twice near the joint / V)}, max distance between heat- and rigid-skinned points as a
    fraction of the height)``.
    """
    points = mesh.points
    triangles, _ = triangulate(mesh.face_counts, mesh.face_indices)
    edges = unique_edges(triangles)
    height = np.ptp(points[:, 1])
    rest_volume = enclosed_volume(points, triangles)
    figures, skinned = {}, {}
    for kind, rig in rigs.items():
        skeleton = rig.skeleton
        _, world = turned_pose(skeleton, {joint: ("X", 90)})
        moved = linear_blend_skinning(points, skeleton.bind_transforms, world,
                                      rig.weights.indices, rig.weights.weights)
        centre = skeleton.positions[skeleton.names.index(joint)]
        near = np.linalg.norm(points - centre, axis=1) < radius * height
        local = edges[near[edges[:, 0]] & near[edges[:, 1]]]
        before = np.linalg.norm(points[local[:, 0]] - points[local[:, 1]], axis=1)
        after = np.linalg.norm(moved[local[:, 0]] - moved[local[:, 1]], axis=1)
        change = np.abs(after - before) / before
        volume = abs(enclosed_volume(moved, triangles) / rest_volume - 1)
        twice = covered_twice(moved, triangles, centre, radius * height) / rest_volume
        figures[kind] = (np.median(change), np.percentile(change, 95), change.max(), volume, twice)
        skinned[kind] = moved
    apart = np.linalg.norm(skinned["heat"] - skinned["rigid"], axis=1).max() / height
    return figures, apart


def dense_weights(indices, weights, joint_count):
    """``(v, joint_count)`` weights from per-vertex ``(indices, weights)``."""
    dense = np.zeros((len(indices), joint_count))
    rows = np.repeat(np.arange(len(indices))[:, None], indices.shape[1], axis=1)
    np.add.at(dense, (rows, indices), weights)
    return dense


def agreement(ours, theirs, near):
    """Over the vertices ``near``: the fraction whose largest weight is on the same joint,
    and the mean of half the L1 distance between the two weightings (0 same, 1 disjoint)."""
    same = ours[near].argmax(axis=1) == theirs[near].argmax(axis=1)
    return float(same.mean()), float(0.5 * np.abs(ours[near] - theirs[near]).sum(axis=1).mean())


def covered_twice(points, triangles, centre, half, cells=50):
    """Volume, in a cube of half-width ``half`` about ``centre``, that a closed surface
    covers at least twice (winding number >= 2): where one part of a posed body has gone
    into another. The signed volume cannot see it: the part inside counts twice there.

    Winding numbers come from signed crossings along lines parallel to +Z through a grid of
    ``cells`` x ``cells`` x ``cells`` sample points (offset so no line meets a vertex).
    """
    step = 2 * half / cells
    offsets = (np.arange(cells) + 0.5 + 0.0183) * step - half
    xs, ys, zs = centre[0] + offsets, centre[1] + offsets, centre[2] + offsets
    corners = points[triangles]
    normal_z = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])[:, 2]
    low, high = corners[:, :, :2].min(axis=1), corners[:, :, :2].max(axis=1)
    count = 0
    for x in xs:
        for y in ys:
            near = np.flatnonzero((low[:, 0] <= x) & (high[:, 0] >= x)
                                  & (low[:, 1] <= y) & (high[:, 1] >= y))
            z = height_over_column(corners[near, :, :2], corners[near, :, 2],
                                   np.full(len(near), x), np.full(len(near), y))
            hit = np.isfinite(z)
            # leaving through an upward face adds one turn about the point below it
            up = np.sign(normal_z[near[hit]])
            winding = (up[None, :] * (z[hit][None, :] > zs[:, None])).sum(axis=1)
            count += int((winding >= 2).sum())
    return count * step ** 3
