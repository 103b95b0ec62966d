"""Poses of a skeleton: joint-local turns, forward kinematics."""
from __future__ import annotations

import numpy as np

from ..skeleton_tree import forward_kinematics

AXES = {"X": 0, "Y": 1, "Z": 2}


def axis_rotation(axis, degrees):
    """A ``(3, 3)`` rotation about the joint-local ``axis`` ("X", "Y" or "Z")."""
    if str(axis).upper() not in AXES:
        raise ValueError(f"axis must be X, Y or Z, got {axis!r}")
    k = AXES[str(axis).upper()]
    c, s = np.cos(np.radians(degrees)), np.sin(np.radians(degrees))
    i, j = [(1, 2), (2, 0), (0, 1)][k]
    rotation = np.eye(3)
    rotation[i, i] = rotation[j, j] = c
    rotation[i, j], rotation[j, i] = -s, s
    return rotation


def turned_pose(skeleton, turns):
    """Joint-local and world matrices of the bind pose with some joints turned.

    Parameters
    ----------
    skeleton : kinskel_usd.model.Skeleton
    turns : dict of str to (axis, degrees)
        Joint name -> rotation about its own axis, e.g. ``{"LeftForeArm": ("X", 90)}``.

    Returns
    -------
    local, world : (k, 4, 4) float64 ndarrays
    """
    local = skeleton.local_transforms()
    index = {name: j for j, name in enumerate(skeleton.names)}
    for name, (axis, degrees) in turns.items():
        if name not in index:
            raise KeyError(name)
        j = index[name]
        local[j, :3, :3] = local[j, :3, :3] @ axis_rotation(axis, degrees)
    return local, forward_kinematics(local, skeleton.parents)


def rotations_between(a, b):
    """The smallest rotations ``(f, 3, 3)`` taking unit vectors a onto b, frame by frame
    (Rodrigues); opposite vectors turn half a turn about an axis square to them."""
    a, b = np.atleast_2d(a).astype(np.float64), np.atleast_2d(b).astype(np.float64)
    axis = np.cross(a, b)
    sine = np.linalg.norm(axis, axis=1)
    cosine = np.einsum("ij,ij->i", a, b)
    opposite = (sine < 1e-12) & (cosine < 0)
    if opposite.any():
        helper = np.where(np.abs(a[opposite, :1]) < 0.9, [[1.0, 0, 0]], [[0, 1.0, 0]])
        square = np.cross(a[opposite], helper)
        axis[opposite] = square
        sine[opposite] = 0.0
    length = np.linalg.norm(axis, axis=1)
    axis = axis / np.where(length > 1e-12, length, 1.0)[:, None]
    k = np.zeros((len(a), 3, 3))
    k[:, 0, 1], k[:, 0, 2], k[:, 1, 2] = -axis[:, 2], axis[:, 1], -axis[:, 0]
    k[:, 1, 0], k[:, 2, 0], k[:, 2, 1] = axis[:, 2], -axis[:, 1], axis[:, 0]
    angle = np.arctan2(sine, cosine)[:, None, None]
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * (k @ k)
