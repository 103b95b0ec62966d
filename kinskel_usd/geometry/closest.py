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


def _pair_distances(points, corners, query, triangle):
    """Barycentrics ``(m, 3)`` and distances ``(m,)`` for (query point, triangle) pairs."""
    p = points[query]
    tri = corners[triangle]
    bary = _closest_on_triangles(p, tri[:, 0], tri[:, 1], tri[:, 2])
    nearest = np.einsum("ij,ijk->ik", bary, tri)
    return bary, np.linalg.norm(nearest - p, axis=1)


def closest_points(vertices, triangles, points):
    """The nearest point of the surface to each query point, exactly.

    A first guess from the ``CANDIDATES`` triangles with the nearest centres gives each
    query point an upper bound ``d`` on its distance. A triangle can hold a nearer point
    only if its bounding sphere (centre ``c``, radius ``r``) comes within ``d``, i.e.
    ``|q - c| - r < d``; those triangles are found per radius class (radii within a factor 2,
    each class in its own k-d tree, searched to ``d`` plus the class's largest radius) and
    all examined, so long thin triangles are never missed.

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
    vertices = np.asarray(vertices, dtype=np.float64)
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    triangles = np.asarray(triangles, dtype=np.int64)
    corners = vertices[triangles]
    centres = corners.mean(axis=1)
    radii = np.linalg.norm(corners - centres[:, None], axis=2).max(axis=1)
    n, k = len(points), min(CANDIDATES, len(triangles))
    rows = np.arange(n)
    _, guess = cKDTree(centres).query(points, k=k)
    guess = guess.reshape(n, k)
    bary, distance = _pair_distances(points, corners, np.repeat(rows, k), guess.ravel())
    distance = distance.reshape(n, k)
    pick = np.argmin(distance, axis=1)
    best_triangle = guess[rows, pick]
    best_bary = bary.reshape(n, k, 3)[rows, pick]
    best = distance[rows, pick]
    # every triangle whose bounding sphere reaches within the bound, class by class
    scale = max(float(radii.max()), 1e-300)
    classes = np.floor(np.log2(np.maximum(radii, scale * 1e-12) / scale)).astype(np.int64)
    for level in np.unique(classes):
        members = np.flatnonzero(classes == level)
        reach = best + float(radii[members].max())
        found = cKDTree(centres[members]).query_ball_point(points, reach)
        counts = np.fromiter((len(f) for f in found), dtype=np.int64, count=n)
        if not counts.any():
            continue
        query = np.repeat(rows, counts)
        triangle = members[np.concatenate([np.asarray(f, dtype=np.int64) for f in found if f])]
        gap = np.linalg.norm(points[query] - centres[triangle], axis=1) - radii[triangle]
        keep = gap < best[query]
        query, triangle = query[keep], triangle[keep]
        if not len(query):
            continue
        pair_bary, pair_distance = _pair_distances(points, corners, query, triangle)
        order = np.lexsort((pair_distance, query))
        first = order[np.r_[True, query[order][1:] != query[order][:-1]]]
        better = pair_distance[first] < best[query[first]]
        winners = first[better]
        at = query[winners]
        best[at] = pair_distance[winners]
        best_triangle[at] = triangle[winners]
        best_bary[at] = pair_bary[winners]
    return best_triangle, best_bary, best
