"""Markers made from known joints, the way a person clicks them: for the sample humanoid
and for tests and benchmarks on bodies with ground-truth joints."""
from __future__ import annotations

import numpy as np

from .rays import RayCaster
from .surface import vertex_normals


def markers_seen_from(front, vertices, triangles, joints):
    """Where a person looking along ``-front`` would click to mark each joint.

    The inverse of :func:`~kinskel_usd.geometry.correspondence.place_joints`, for making
    markers from known joints (the sample humanoid, tests on bodies with ground-truth
    joints): each joint is seen from in front of the body and marked on the first surface
    the viewing ray meets. A joint in a gap
    between separate parts (nothing in front of it) is marked next to the gap: on the
    first surface in front of the front-facing vertex whose viewing line passes nearest
    the joint's.

    Parameters
    ----------
    front : (3,) float64 ndarray
        The direction the body faces.
    vertices : (v, 3) float64 ndarray
    triangles : (t, 3) int64 ndarray
    joints : dict of str to (3,) ndarray

    Returns
    -------
    dict of str to (3,) ndarray

    Raises
    ------
    ValueError
        If there is no mesh at all.
    """
    front = np.asarray(front, dtype=np.float64)
    front = front / np.linalg.norm(front)
    reach = 2.0 * float(np.linalg.norm(np.ptp(vertices, axis=0)))
    rays = RayCaster(vertices, triangles)
    facing = vertex_normals(vertices, triangles) @ front > 0.5
    flat_vertices = vertices - np.outer(vertices @ front, front)
    candidates = np.flatnonzero(facing)
    markers = {}
    for name, joint in joints.items():
        joint = np.asarray(joint, dtype=np.float64)
        origin = joint + front * reach
        hits = rays.crossings(origin, -front)[0]
        if len(hits) == 0:
            flat_joint = joint - (joint @ front) * front
            planar = np.linalg.norm(flat_vertices[candidates] - flat_joint, axis=1)
            for nearest in candidates[np.argsort(planar)[:64]]:
                origin = flat_vertices[nearest] + (joint @ front + reach) * front
                hits = rays.crossings(origin, -front)[0]
                if len(hits):
                    break
            else:
                raise ValueError(f"no surface in front of joint {name!r} or near it")
        markers[name] = origin - front * hits[0]
    return markers
