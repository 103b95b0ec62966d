"""Shells worn over the body: clothes, hair, a helmet, modelled as surfaces of their own.

A character from a DCC or a game store is rarely one surface: a shirt and trousers lie over a
whole body, a hair cap over the head. Such a layer is not part of the body's shape: contracted
with it, a shirt's open sheet pulls the trunk's skeleton towards its hem and its boundary
counts as holes in the body (so that bone heat loses its visibility test); its weights should
be the body's beneath it. A layer is told by where its points lie: most of its area just
outside another shell and facing the way that shell faces there (:data:`OVER_SHARE` within
:data:`REACH`). A segmented character's parts do not lie over each other that way: measured
on RobotExpressive (29 parts judged, the others too small), the generated mannequin (16,
touching or 2 cm apart, arms 0° and 45°) and the Quaternius male, at most 44 % of a part's
area (a robot's; the mannequin's 42 %); a shirt and shorts 0.3–2.5 % of the height off the
MakeHuman body, 98 % and more.
"""
from __future__ import annotations

import numpy as np

from .closest import closest_points
from .surface import enclosed_volume, triangle_areas, vertex_normals

#: A layer lies this near the shell beneath (share of the surface's bounding-box diagonal,
#: 1 in normalised units: about 9 cm on a standing body in an A-pose).
REACH = 0.05
#: ... over at least this share of its area.
OVER_SHARE = 0.8
#: Points of a shell tested (every n-th vertex where it has more).
SAMPLES = 4000
#: The side the shell beneath faces at the point: normals at least this aligned.
FACING = 0.5


def layer_shells(vertices, triangles, part, shells):
    """Which of ``shells`` lie over another of them, as clothes over a body do.

    Parameters
    ----------
    vertices : (v, 3) float64 ndarray
        Normalised units (the bounding-box diagonal is about 1).
    triangles : (t, 3) int64 ndarray
        Wound consistently within each shell; a shell wound inwards (its signed volume about
        its centre negative) is judged turned outwards.
    part : (t,) int64 ndarray
        Each triangle's shell.
    shells : sequence of int
        The shells to judge, each against the others of them.

    Returns
    -------
    list of int
        The layers; never every shell (the body is under them).
    """
    shells = list(shells)
    if len(shells) < 2:
        return []
    areas = triangle_areas(vertices, triangles)
    normals = vertex_normals(vertices, triangles)
    vertex_area = np.bincount(triangles.ravel(), np.repeat(areas / 3.0, 3), len(vertices))
    low = np.minimum.reduce([vertices[triangles[:, k]] for k in range(3)])
    high = np.maximum.reduce([vertices[triangles[:, k]] for k in range(3)])
    outwards = np.ones(int(part.max()) + 1)
    for shell in shells:
        used, own = np.unique(triangles[part == shell], return_inverse=True)
        points = vertices[used] - vertices[used].mean(axis=0)
        outwards[shell] = 1.0 if enclosed_volume(points, own.reshape(-1, 3)) >= 0 else -1.0
    layers, left = [], shells
    while len(left) > 1:  # peeled from the outside in: a jacket, then the shirt under it
        found = [shell for shell in left
                 if _lies_over(vertices, triangles, part, shell, left, normals, vertex_area,
                               low, high, outwards)]
        if not found:
            break
        layers += found
        left = [shell for shell in left if shell not in found]
    return layers if left else []


def _lies_over(vertices, triangles, part, shell, shells, normals, vertex_area, low, high,
               outwards):
    """Whether most of ``shell``'s area lies just outside the others of ``shells``, facing
    as they do (see :func:`layer_shells`)."""
    own = part == shell
    members = np.unique(triangles[own])
    members = members[:: -(-len(members) // SAMPLES)]
    lo, hi = vertices[members].min(axis=0) - REACH, vertices[members].max(axis=0) + REACH
    beneath = np.flatnonzero(np.isin(part, shells) & ~own & (high >= lo).all(axis=1)
                             & (low <= hi).all(axis=1))
    if not len(beneath):
        return False
    triangle, barycentric, distance = closest_points(vertices, triangles[beneath],
                                                     vertices[members])
    corners = vertices[triangles[beneath[triangle]]]
    nearest = np.einsum("ijk,ij->ik", corners, barycentric)
    facing = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    facing *= (outwards[part[beneath[triangle]]]
               / np.maximum(np.linalg.norm(facing, axis=1), 1e-300))[:, None]
    over = ((distance <= REACH)
            & (np.einsum("ij,ij->i", vertices[members] - nearest, facing) > 0)
            & (outwards[shell] * np.einsum("ij,ij->i", normals[members], facing) > FACING))
    weight = vertex_area[members]
    return bool(weight[over].sum() >= OVER_SHARE * weight.sum())
