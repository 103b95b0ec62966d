"""Inside/outside of a closed surface on a voxel grid, by scanline parity along z.

Kept over trimesh's voxeliser because it is measured faster and closer: on the 13k-vertex
MakeHuman body at 128 cells, 0.015 s against 0.46 s for ``Trimesh.voxelized(pitch).fill()``,
which also fills 10.2 % of the box where the body holds 8.0 % (its hole filling closes the
gaps between limbs); 2026-12-16, this project's 2-core machine.
"""
from __future__ import annotations

import numpy as np


class InsideGrid:
    """Which points of space lie inside a closed surface, answered from a voxel grid.

    Each grid column (x, y) is crossed by the surface at some heights z; between the first
    and second crossing it is inside, and so on (parity). The grid is fine enough to tell a
    limb from the gap beside it, not to resolve the surface itself: use it for questions
    like "does this straight path stay inside the body?".

    Parameters
    ----------
    vertices : (v, 3) float64 ndarray
    triangles : (t, 3) int64 ndarray
        A closed surface.
    resolution : int
        Cells along the longest side of the bounding box.
    """

    def __init__(self, vertices, triangles, *, resolution=128):
        vertices = np.asarray(vertices, dtype=np.float64)
        lo, hi = vertices.min(axis=0), vertices.max(axis=0)
        self.cell = float((hi - lo).max()) / resolution
        # an odd offset keeps column centres off the mesh's edges (symmetric meshes have
        # whole rows of vertices on the midplane), where a crossing would count twice
        self.origin = lo - self.cell * np.array([1.0 + 0.1234567, 1.0 + 0.3456789, 1.0])
        self.shape = np.ceil((hi - lo) / self.cell).astype(int) + 3
        corners = vertices[triangles]
        xy = (corners[:, :, :2] - self.origin[:2]) / self.cell - 0.5  # column centres at integers
        col_lo = np.floor(xy.min(axis=1)).astype(int) + 1
        col_hi = np.floor(xy.max(axis=1)).astype(int)
        toggles = np.zeros(self.shape, dtype=np.int32)
        span = np.maximum(col_hi - col_lo + 1, 0)
        for dx in range(int(span[:, 0].max(initial=0))):
            for dy in range(int(span[:, 1].max(initial=0))):
                which = np.flatnonzero((dx < span[:, 0]) & (dy < span[:, 1]))
                cx, cy = col_lo[which, 0] + dx, col_lo[which, 1] + dy
                z = height_over_column(xy[which], corners[which, :, 2], cx, cy)
                hit = np.isfinite(z)
                k = np.ceil((z[hit] - self.origin[2]) / self.cell - 0.5).astype(int)
                k = np.clip(k, 0, self.shape[2] - 1)
                np.add.at(toggles, (cx[hit], cy[hit], k), 1)
        self.inside = (np.cumsum(toggles, axis=2) % 2) == 1

    def contains(self, points):
        """Whether each point ``(..., 3)`` lies in an inside cell."""
        index = np.floor((np.asarray(points) - self.origin) / self.cell).astype(int)
        index = np.clip(index, 0, self.shape - 1)
        return self.inside[index[..., 0], index[..., 1], index[..., 2]]


def height_over_column(xy, z, cx, cy):
    """Height of each triangle over its column centre ``(cx[k], cy[k])``, NaN where it misses.

    ``xy`` is ``(t, 3, 2)``: the triangles' corners seen from above; ``z`` is ``(t, 3)``.
    """
    a, b, c = xy[:, 0], xy[:, 1], xy[:, 2]
    p = np.stack([cx, cy], axis=1).astype(np.float64)
    v0, v1, v2 = b - a, c - a, p - a
    det = v0[:, 0] * v1[:, 1] - v0[:, 1] * v1[:, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        u = (v2[:, 0] * v1[:, 1] - v2[:, 1] * v1[:, 0]) / det
        v = (v0[:, 0] * v2[:, 1] - v0[:, 1] * v2[:, 0]) / det
        inside = (np.abs(det) > 1e-15) & (u >= 0) & (v >= 0) & (u + v < 1)
        height = z[:, 0] + u * (z[:, 1] - z[:, 0]) + v * (z[:, 2] - z[:, 0])
    return np.where(inside, height, np.nan)
