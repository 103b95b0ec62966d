"""Rays against triangle surfaces."""
from __future__ import annotations

import numpy as np

#: Crossings closer than this (in the ray's units) are one crossing: a ray through a shared
#: edge or vertex meets every triangle there at the same distance.
SAME_CROSSING = 1e-9


def ray_crossings(origin, direction, vertices, triangles, *, eps=1e-14):
    """Where a ray crosses a surface (Moeller-Trumbore), and whether it enters there.

    Parameters
    ----------
    origin, direction : (3,) float64 ndarray
        ``direction`` need not be unit length; distances are in its units.
    vertices : (v, 3) float64 ndarray
    triangles : (t, 3) int64 ndarray
        Oriented with normals ``(b - a) x (c - a)`` pointing out of the body.

    Returns
    -------
    distances : (h,) float64 ndarray
        Ray parameters ``t > 0`` of the crossings, ascending, hits on shared edges and
        vertices merged.
    entering : (h,) bool ndarray
        Whether the ray goes into the body there (against the triangle's normal).
    """
    v0 = vertices[triangles[:, 0]]
    e1 = vertices[triangles[:, 1]] - v0
    e2 = vertices[triangles[:, 2]] - v0
    p = np.cross(direction, e2)
    det = np.einsum("ij,ij->i", e1, p)
    ok = np.abs(det) > eps
    inv = np.zeros_like(det)
    inv[ok] = 1.0 / det[ok]
    s = origin - v0
    u = np.einsum("ij,ij->i", s, p) * inv
    q = np.cross(s, e1)
    v = (q @ direction) * inv
    t = np.einsum("ij,ij->i", e2, q) * inv
    tol = 1e-12
    hit = ok & (u >= -tol) & (v >= -tol) & (u + v <= 1 + tol) & (t > 0)
    order = np.argsort(t[hit])
    distances, entering = t[hit][order], det[hit][order] > 0
    if len(distances) > 1:
        keep = np.ones(len(distances), dtype=bool)
        keep[1:] = ~((np.diff(distances) < SAME_CROSSING) & (entering[1:] == entering[:-1]))
        distances, entering = distances[keep], entering[keep]
    return distances, entering


def ray_hits(origin, direction, vertices, triangles):
    """Distances along a ray to the surface crossings, ascending (see :func:`ray_crossings`)."""
    return ray_crossings(origin, direction, vertices, triangles)[0]
