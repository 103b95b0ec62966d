"""Where several estimates of the same points agree.

A joint proposed on voxel grids laid at different offsets lands a voxel this way or that
as the grid falls; the estimates are taken together, and one far from the others (a grid
on which a feature was found a step off) is left out rather than averaged in.
"""
from __future__ import annotations

import numpy as np


def agreed_points(estimates, tolerance):
    """Each point's mean over the estimates within ``tolerance`` of their median.

    Parameters
    ----------
    estimates : (k, n, 3) float64 ndarray
        ``k`` estimates of ``n`` points.
    tolerance : float
        Distance from the coordinate-wise median within which an estimate counts.

    Returns
    -------
    points : (n, 3) float64 ndarray
        Where no estimate lies that close, the median itself.
    counted : (k, n) bool ndarray
        Which estimates were taken for each point.
    """
    estimates = np.asarray(estimates, dtype=np.float64)
    median = np.median(estimates, axis=0)
    counted = np.linalg.norm(estimates - median, axis=2) <= tolerance
    number = counted.sum(axis=0)
    total = np.einsum("kn,knd->nd", counted.astype(np.float64), estimates)
    points = np.where(number[:, None] > 0, total / np.maximum(number, 1)[:, None], median)
    return points, counted
