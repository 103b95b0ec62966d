"""Shells worn over the body: clothes, hair, a helmet, modelled as surfaces of their own.

A character from a DCC or a game store is rarely one surface: a shirt and trousers lie over a
whole body, a hair cap over the head. Such a layer is not part of the body's shape: contracted
with it, a shirt's open sheet pulls the trunk's skeleton towards its hem and its boundary
counts as holes in the body (so that bone heat loses its visibility test); its weights should
be the body's beneath it. A layer is told by where its points lie: most of its area just
outside another shell and parallel to it there (:data:`OVER_SHARE` within :data:`REACH`),
facing the way it faces or, on the inside of a garment given a thickness, against it. A
segmented character's parts do not lie over each other that way: measured on
RobotExpressive (29 parts judged, the others too small), the generated mannequin (16,
touching or 2 cm apart, arms 0° and 45°) and the Quaternius male, at most 53 % of a part's
area (42 % counting only parts that face the same way); a shirt and shorts 0.3–4 % of the
height off the MakeHuman body, 89–100 %.
"""
from __future__ import annotations

import numpy as np

from .closest import closest_points

#: A layer lies this near the shell beneath (share of the surface's bounding-box diagonal,
#: 1 in normalised units: about 9 cm on a standing body in an A-pose).
REACH = 0.05
#: ... over at least this share of its area.
OVER_SHARE = 0.8
#: Points (and triangles, for a shell's box and winding) of a shell tested: every n-th
#: where it has more.
SAMPLES = 4000
#: Triangles of the shells beneath a shell's points are measured against, at most.
BENEATH = 20_000
#: A layer's normal and the shell's beneath at least this parallel (either way).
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
    faces = _Faces(vertices, triangles, part, shells)
    layers, left = [], shells
    while len(left) > 1:  # peeled from the outside in: a jacket, then the shirt under it
        found = [shell for shell in left if faces.lies_over(shell, left)]
        if not found:
            break
        layers += found
        left = [shell for shell in left if shell not in found]
    return layers if left else []


class _Faces:
    """The judged shells' triangles, each shell's sampled once (its box and which way it is
    wound), the rest worked out only for a shell that may be a layer."""

    def __init__(self, vertices, triangles, part, shells):
        self.vertices, self.triangles, self.part = vertices, triangles, part
        self.low = self.high = None
        self.own, self.boxes, self.samples = {}, {}, {}
        self.outwards = np.ones(int(part.max()) + 1)
        for shell in shells:
            own = np.flatnonzero(part == shell)
            sample = own[:: -(-len(own) // SAMPLES)]
            corners = vertices[triangles[sample]]
            centres = corners.mean(axis=1)
            cross = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
            # the signed volume about the shell's centre, (g - o) . (b - a) x (c - a) / 6
            # summed over its triangles (the sampled ones stand for the rest)
            centre = centres.mean(axis=0)
            if np.einsum("ij,ij->", centres - centre, cross) < 0:
                self.outwards[shell] = -1.0
            self.own[shell] = own
            self.boxes[shell] = (corners.min(axis=(0, 1)), corners.max(axis=(0, 1)))
            self.samples[shell] = (centres, np.linalg.norm(cross, axis=1))

    def lies_over(self, shell, shells):
        """Whether most of ``shell``'s area lies just outside the others of ``shells``,
        parallel to them."""
        vertices, triangles, part = self.vertices, self.triangles, self.part
        others = [other for other in shells if other != shell]
        centres, areas = self.samples[shell]
        near = np.zeros((len(others), len(centres)), dtype=bool)
        for k, other in enumerate(others):
            lo, hi = self.boxes[other]
            near[k] = ((centres >= lo - REACH) & (centres <= hi + REACH)).all(axis=1)
        if areas[near.any(axis=0)].sum() < OVER_SHARE * areas.sum():
            return False  # most of it is nowhere near another shell (a body beside its hair)
        reach = near.any(axis=1)
        own = triangles[self.own[shell]]
        members, inverse = np.unique(own, return_inverse=True)
        cross = np.cross(vertices[own[:, 1]] - vertices[own[:, 0]],
                         vertices[own[:, 2]] - vertices[own[:, 0]])
        normals = np.stack([np.bincount(inverse.ravel(), np.repeat(cross[:, k], 3),
                                        len(members)) for k in range(3)], axis=1)
        area = np.linalg.norm(normals, axis=1)
        normals *= (self.outwards[shell] / np.maximum(area, 1e-300))[:, None]
        pick = np.arange(0, len(members), -(-len(members) // SAMPLES))
        points, normals, weight = vertices[members[pick]], normals[pick], area[pick]
        if self.low is None:
            corners = [vertices[triangles[:, k]] for k in range(3)]
            self.low = np.minimum(np.minimum(corners[0], corners[1]), corners[2])
            self.high = np.maximum(np.maximum(corners[0], corners[1]), corners[2])
        lo, hi = points.min(axis=0) - REACH, points.max(axis=0) + REACH
        beneath = np.flatnonzero(np.isin(part, [o for o, r in zip(others, reach) if r])
                                 & (self.high >= lo).all(axis=1) & (self.low <= hi).all(axis=1))
        if len(beneath) > BENEATH:  # a dense surface: a spread of its triangles, whose
            # planes the points' heights are measured from (the gaps a few edges wide)
            beneath = np.sort(np.random.default_rng(0).choice(beneath, BENEATH, replace=False))
        if not len(beneath):
            return False
        # a point of theirs within reach where one of the nearest triangles holds one (the
        # height over its plane says which side): enough, and several times faster than the
        # exact search (0.07 s against 0.39 s on the dressed MakeHuman body)
        triangle, barycentric, distance = closest_points(vertices, triangles[beneath], points,
                                                         within=REACH)
        corners = vertices[triangles[beneath[triangle]]]
        nearest = np.einsum("ijk,ij->ik", corners, barycentric)
        facing = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
        facing *= (self.outwards[part[beneath[triangle]]]
                   / np.maximum(np.linalg.norm(facing, axis=1), 1e-300))[:, None]
        over = ((distance <= REACH)
                & (np.einsum("ij,ij->i", points - nearest, facing) > 0)
                & (np.abs(np.einsum("ij,ij->i", normals, facing)) > FACING))
        return bool(weight[over].sum() >= OVER_SHARE * weight.sum())
