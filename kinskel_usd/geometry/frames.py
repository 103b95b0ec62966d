"""Joint frames: orthonormal, right-handed, +Y along the bone.

Each joint's +Y points to its main child: for the root, the child with the largest
subtree (the spine over the legs); elsewhere, the child that continues the parent's bone
most straightly (the neck over the arms at the chest). Leaves continue their parent's bone.
Roll is the same rule everywhere: +Z is the body's front direction made perpendicular to
the bone (the body's up for bones that point forwards, such as feet), +X = Y x Z. This is
the convention of Blender's armatures (bones along +Y), so a rigger sees familiar axes.
"""
from __future__ import annotations

import numpy as np

from ..skeleton_tree import children_lists, subtree_sizes

#: Below this |cos| between a bone and the front direction, front sets the roll.
FRONT_PARALLEL = 0.9


def _unit(v):
    n = np.linalg.norm(v)
    return v / n if n > 1e-12 else None


def main_children(positions, parents, order):
    """The main child of every joint, or -1 for leaves."""
    children = children_lists(parents)
    size = subtree_sizes(parents)
    main = np.full(len(parents), -1, dtype=np.int64)
    for j in order:
        kids = [c for c in children[j] if _unit(positions[c] - positions[j]) is not None]
        if not kids:
            continue
        p = parents[j]
        incoming = _unit(positions[j] - positions[p]) if p >= 0 else None
        if incoming is None:
            main[j] = max(kids, key=lambda c: size[c])
        else:
            main[j] = max(kids, key=lambda c: float(_unit(positions[c] - positions[j]) @ incoming))
    return main


def joint_frames(positions, parents, order, *, up, front):
    """Joint-to-world matrices ``(k, 4, 4)`` at the joint positions.

    Parameters
    ----------
    positions : (k, 3) float64 ndarray
    parents : (k,) int64 ndarray
    order : (k,) int64 ndarray
        Parents before children.
    up, front : (3,) float64 ndarray
        The body's up and facing directions.

    Returns
    -------
    (k, 4, 4) float64 ndarray
        Rotation columns X, Y, Z orthonormal with determinant +1.
    """
    up = np.asarray(up, float) / np.linalg.norm(up)
    front = np.asarray(front, float) / np.linalg.norm(front)
    main = main_children(positions, parents, order)
    frames = np.tile(np.eye(4), (len(positions), 1, 1))
    y_axis = np.zeros((len(positions), 3))
    for j in order:
        y = _unit(positions[main[j]] - positions[j]) if main[j] >= 0 else None
        if y is None:
            y = y_axis[parents[j]] if parents[j] >= 0 else up
        y_axis[j] = y
        reference = front if abs(y @ front) < FRONT_PARALLEL else up * np.sign(y @ front)
        z = _unit(reference - (reference @ y) * y)
        x = np.cross(y, z)
        frames[j, :3, 0], frames[j, :3, 1], frames[j, :3, 2] = x, y, z
        frames[j, :3, 3] = positions[j]
    return frames
