"""numpy <-> Gf/Vt conversions, the one place where matrices are transposed.

The core uses column-vector matrices (translation in the last column); USD uses row
vectors (translation in the last row).
"""
from __future__ import annotations

import numpy as np
from pxr import Gf, Vt


def matrix_from_usd(matrix):
    """A Gf.Matrix4d as a column-vector ``(4, 4)`` ndarray."""
    return np.array(matrix, dtype=np.float64).reshape(4, 4).T


def matrix_to_usd(matrix):
    """A column-vector ``(4, 4)`` ndarray as a Gf.Matrix4d."""
    return Gf.Matrix4d(np.asarray(matrix, dtype=np.float64).T.tolist())


def matrices_to_usd(matrices):
    """``(k, 4, 4)`` column-vector matrices as a Vt.Matrix4dArray."""
    return Vt.Matrix4dArray([matrix_to_usd(m) for m in matrices])


def transform_points(matrix, points):
    """Apply a column-vector ``(4, 4)`` matrix to ``(n, 3)`` points."""
    return points @ matrix[:3, :3].T + matrix[:3, 3]
