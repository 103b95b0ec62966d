"""How a skinned body deforms when a joint bends (used by tests and benchmarks)."""
import numpy as np

from kinskel_usd.geometry.skinning import linear_blend_skinning
from kinskel_usd.geometry.surface import enclosed_volume, triangulate, unique_edges
from kinskel_usd.motion.pose import turned_pose

BENDS = ("LeftLeg", "RightLeg", "LeftForeArm", "RightForeArm")


def deformation(mesh, rigs, joint, radius=0.08):
    """Bend ``joint`` by 90 degrees about its X axis with each rig of ``rigs`` (kind -> MeshRig).

    Returns ``({kind: (median, p95, max of |dl|/l near the joint, |dV|/V)}, max distance
    between heat- and rigid-skinned points as a fraction of the height)``.
    """
    points = mesh.points
    triangles, _ = triangulate(mesh.face_counts, mesh.face_indices)
    edges = unique_edges(triangles)
    height = np.ptp(points[:, 1])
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
        volume = abs(enclosed_volume(moved, triangles) / enclosed_volume(points, triangles) - 1)
        figures[kind] = (np.median(change), np.percentile(change, 95), change.max(), volume)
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
