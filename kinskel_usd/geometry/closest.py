"""Closest points on a triangle surface."""
from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

#: Triangles (by nearest centre) examined per query point.
CANDIDATES = 16


def _closest_on_triangles(p, a, b, c):
    """Barycentric coordinates ``(m, 3)`` of the point of each triangle abc nearest p (Ericson,
    Real-Time Collision Detection, 5.1.5), all arrays ``(m, 3)``."""
    ab, ac, ap = b - a, c - a, p - a
    d1, d2 = np.einsum("ij,ij->i", ab, ap), np.einsum("ij,ij->i", ac, ap)
    bp = p - b
    d3, d4 = np.einsum("ij,ij->i", ab, bp), np.einsum("ij,ij->i", ac, bp)
    cp = p - c
    d5, d6 = np.einsum("ij,ij->i", ab, cp), np.einsum("ij,ij->i", ac, cp)
    va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2
    with np.errstate(divide="ignore", invalid="ignore"):
        denominator = va + vb + vc
        v = np.where(np.abs(denominator) > 0, vb / denominator, 1 / 3)
        w = np.where(np.abs(denominator) > 0, vc / denominator, 1 / 3)
        bary = np.stack([1 - v - w, v, w], axis=1)
        # vertex regions
        bary[(d1 <= 0) & (d2 <= 0)] = [1, 0, 0]
        bary[(d3 >= 0) & (d4 <= d3)] = [0, 1, 0]
        bary[(d6 >= 0) & (d5 <= d6)] = [0, 0, 1]
        # edge regions
        edge_ab = (vc <= 0) & (d1 >= 0) & (d3 <= 0)
        t = d1 / (d1 - d3)
        bary[edge_ab] = np.stack([1 - t, t, 0 * t], axis=1)[edge_ab]
        edge_ac = (vb <= 0) & (d2 >= 0) & (d6 <= 0)
        t = d2 / (d2 - d6)
        bary[edge_ac] = np.stack([1 - t, 0 * t, t], axis=1)[edge_ac]
        edge_bc = (va <= 0) & ((d4 - d3) >= 0) & ((d5 - d6) >= 0)
        t = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        bary[edge_bc] = np.stack([0 * t, 1 - t, t], axis=1)[edge_bc]
    return np.nan_to_num(bary, nan=1 / 3)


def closest_points(vertices, triangles, points):
    """The nearest point of the surface to each query point.

    Parameters
    ----------
    vertices : (v, 3) float64 ndarray
    triangles : (t, 3) int64 ndarray
    points : (n, 3) float64 ndarray

    Returns
    -------
    triangle : (n,) int64 ndarray
    barycentric : (n, 3) float64 ndarray
    distance : (n,) float64 ndarray
    """
    corners = vertices[triangles]
    k = min(CANDIDATES, len(triangles))
    _, candidates = cKDTree(corners.mean(axis=1)).query(points, k=k)
    candidates = candidates.reshape(len(points), k)
    flat = candidates.ravel()
    repeated = np.repeat(points, k, axis=0)
    bary = _closest_on_triangles(repeated, corners[flat, 0], corners[flat, 1], corners[flat, 2])
    nearest = np.einsum("ij,ijk->ik", bary, corners[flat])
    distance = np.linalg.norm(nearest - repeated, axis=1).reshape(len(points), k)
    best = np.argmin(distance, axis=1)
    rows = np.arange(len(points))
    return (candidates[rows, best], bary.reshape(len(points), k, 3)[rows, best],
            distance[rows, best])
