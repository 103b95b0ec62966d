"""Meshes that continue one another across an open seam: a body exported with its head,
hands or feet as meshes of their own, cut where they meet.

Such a piece has an open rim (edges used by one triangle) that lies on an open rim of the
body; clothes, eyes and hair cards lying on or inside the skin do not: their rims, if they
have any, run over the skin, not along its holes.
"""
from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from .surface import edge_uses

#: A piece continues the body when at least this share of its rim lies on the body's rim.
ON_THE_RIM = 0.5


def rim_points(points, triangles):
    """The points on the open rims of a surface (ends of edges used by one triangle)."""
    edges, uses = edge_uses(triangles)
    return np.asarray(points)[np.unique(edges[uses == 1])]


def continues(body_rim, points, triangles, tolerance):
    """Whether the surface ``(points, triangles)`` continues a body whose rim points are
    ``body_rim`` (see :func:`rim_points`): at least :data:`ON_THE_RIM` of its own rim lies
    within ``tolerance`` of the body's."""
    rim = rim_points(points, triangles)
    if len(rim) == 0 or len(body_rim) == 0:
        return False
    apart, _ = cKDTree(body_rim).query(rim, distance_upper_bound=tolerance)
    return float(np.mean(np.isfinite(apart))) >= ON_THE_RIM
