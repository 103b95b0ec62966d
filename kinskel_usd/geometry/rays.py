"""Rays against triangle surfaces.

Own code rather than trimesh's ray queries: those need the optional ``rtree`` package (or
Embree) for their triangle tree, which is not a dependency; this caster tests only the
triangles whose bounding sphere the line passes (1.2 ms a ray on the 13k-vertex MakeHuman
body, 2026-12-16) and merges the hits a shared edge or vertex gives twice.
"""
from __future__ import annotations

import numpy as np

#: Crossings closer than this (in the ray's units) are one crossing: a ray through a shared
#: edge or vertex meets every triangle there at the same distance.
SAME_CROSSING = 1e-9


class RayCaster:
    """Rays against one triangle surface, with its per-triangle data computed once.

    Parameters
    ----------
    vertices : (v, 3) float64 ndarray
    triangles : (t, 3) int64 ndarray
        Oriented with normals ``(b - a) x (c - a)`` pointing out of the body.
    """

    def __init__(self, vertices, triangles):
        corners = np.asarray(vertices, dtype=np.float64)[np.asarray(triangles)]
        self.v0 = corners[:, 0]
        self.e1 = corners[:, 1] - self.v0
        self.e2 = corners[:, 2] - self.v0
        self.centres = corners.mean(axis=1)
        self.radii = np.linalg.norm(corners - self.centres[:, None], axis=2).max(axis=1)
        # how near the line must pass a centre, squared, with room for rounding
        self.reach_squared = (self.radii * (1 + 1e-6) + 1e-9 * (1 + np.abs(self.centres).max())) ** 2

    def crossings(self, origin, direction, *, eps=1e-14):
        """Where a ray crosses the surface (Moeller-Trumbore), and whether it enters there.

        Parameters
        ----------
        origin, direction : (3,) float64 ndarray
            ``direction`` need not be unit length; distances are in its units.

        Returns
        -------
        distances : (h,) float64 ndarray
            Ray parameters ``t > 0`` of the crossings, ascending, hits on shared edges and
            vertices merged.
        entering : (h,) bool ndarray
            Whether the ray goes into the body there (against the triangle's normal).
        """
        origin = np.asarray(origin, dtype=np.float64)
        direction = np.asarray(direction, dtype=np.float64)
        unit = direction / np.linalg.norm(direction)
        # only triangles whose bounding sphere the ray's line passes through
        offset = self.centres - origin
        along = offset @ unit
        across_squared = np.einsum("ij,ij->i", offset, offset) - along * along
        near = np.flatnonzero(across_squared <= self.reach_squared)
        v0, e1, e2 = self.v0[near], self.e1[near], self.e2[near]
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

    def chord(self, point, direction):
        """Length of the surface's chord through ``point`` along unit ``direction``: from
        the first crossing behind it to the first ahead; None when the line leaves the
        surface on one side only or not at all (the point lies outside)."""
        ahead = self.crossings(point, direction)[0]
        behind = self.crossings(point, -np.asarray(direction, dtype=np.float64))[0]
        if not len(ahead) or not len(behind):
            return None
        return float(ahead[0] + behind[0])
