"""Mesh intake: from polygons as authored to a clean triangle surface.

The core works on :class:`Surface`: triangulated, duplicate vertices welded, degenerate
triangles dropped, and scaled so that its bounding-box diagonal is 1. It keeps the map
back to the input's points so that results can be answered per input point and in the
input's units.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import BadInputError

#: Points closer than this fraction of the bounding-box diagonal are welded.
WELD_TOLERANCE = 1e-7
#: Triangles with less area than this fraction of the mean triangle area are dropped.
DEGENERATE_AREA = 1e-10


@dataclass(frozen=True)
class Surface:
    """A clean triangle surface in normalised units.

    Attributes
    ----------
    vertices : (v, 3) float64 ndarray
        Welded vertices, ``(input_point - centre) / scale``.
    triangles : (t, 3) int64 ndarray
    point_vertex : (n,) int64 ndarray
        For each input point, its vertex (points that no face uses get their nearest vertex).
    centre : (3,) float64 ndarray
    scale : float
        Input units per normalised unit (the input's bounding-box diagonal).
    dropped_triangles : int
        Degenerate triangles removed.
    carried : bool
        The vertices are not the input's own (a simplified proxy of the body, or loose
        shells left out, see :mod:`~kinskel_usd.geometry.proxy`): input points take their
        weights by closest point, and ``point_vertex`` is empty.
    turned : bool
        The body's faces were wound inwards (the body shells enclose a negative volume) and
        ``triangles`` are turned to face outwards, as the rays through the body expect; the
        input's own triangles (the full surface of a proxy) are to be turned too.
    full_triangles : (T, 3) int64 ndarray or None
        A proxy's full surface: the input's triangles of the body shells alone where some
        shells were left out (loose bits, clothes), wound as ``triangles`` are where some
        were wound against their neighbours
        (:func:`~kinskel_usd.geometry.winding.consistent_winding`); None: the input's own,
        turned with ``turned``.
    worn_triangles : (w, 3) int64 ndarray or None
        The input's triangles of shells worn over the body (clothes: see
        :mod:`~kinskel_usd.geometry.layers`), left out of a proxy; None without any.
    """

    vertices: np.ndarray
    triangles: np.ndarray
    point_vertex: np.ndarray
    centre: np.ndarray
    scale: float
    dropped_triangles: int = 0
    carried: bool = False
    turned: bool = False
    full_triangles: np.ndarray | None = None
    worn_triangles: np.ndarray | None = None

    def to_input_units(self, positions):
        """Map normalised positions ``(..., 3)`` back to the input's units."""
        return np.asarray(positions) * self.scale + self.centre

    def to_normalised(self, positions):
        """Map positions ``(..., 3)`` in the input's units to normalised units."""
        return (np.asarray(positions, dtype=np.float64) - self.centre) / self.scale


def triangulate(face_counts, face_indices):
    """Fan-triangulate polygons.

    Parameters
    ----------
    face_counts : (f,) int ndarray
    face_indices : (sum(face_counts),) int ndarray

    Returns
    -------
    triangles : (t, 3) int64 ndarray
    triangle_face : (t,) int64 ndarray
        The polygon each triangle came from.
    """
    counts = np.asarray(face_counts, dtype=np.int64)
    indices = np.asarray(face_indices, dtype=np.int64)
    if len(counts) and (counts == 3).all() and len(indices) == 3 * len(counts):
        # triangles already (a scan, glTF, STL): 0.3 s of fans saved at 1.7M of them
        return indices.reshape(-1, 3).copy(), np.arange(len(counts))
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    n_tri = counts - 2
    triangle_face = np.repeat(np.arange(len(counts)), n_tri)
    # corner k of a fan: (start, start + k + 1, start + k + 2)
    offset = np.arange(n_tri.sum()) - np.repeat(np.cumsum(n_tri) - n_tri, n_tri)
    first = starts[triangle_face]
    triangles = np.stack(
        [indices[first], indices[first + offset + 1], indices[first + offset + 2]], axis=1)
    return triangles, triangle_face


def reversed_faces(face_counts, face_indices):
    """``face_indices`` with every polygon's corners in the opposite order (its normal
    turned): a left-handed mesh's polygons as right-handed ones."""
    counts = np.asarray(face_counts, dtype=np.int64)
    indices = np.asarray(face_indices, dtype=np.int64)
    starts = np.repeat(np.cumsum(counts) - counts, counts)
    ends = np.repeat(np.cumsum(counts) - 1, counts)
    return indices[starts + ends - np.arange(len(indices))]


#: Triangles whose areas are taken at once: the temporaries of a chunk stay in cache and
#: are reused, where those of a whole 1.7M-triangle scan are fresh pages (0.44 s in the
#: scan's first stage against 0.13 s in chunks).
AREA_CHUNK = 1 << 16


def triangle_areas(vertices, triangles):
    """Area of each triangle, ``(t,)``. (The cross product is written out: ``np.cross``
    took 0.73 s for the 1.7M triangles of an 856k-vertex scan, this 0.19 s.)"""
    triangles = np.asarray(triangles)
    if len(triangles) > AREA_CHUNK:
        areas = np.empty(len(triangles))
        for start in range(0, len(triangles), AREA_CHUNK):
            areas[start:start + AREA_CHUNK] = triangle_areas(vertices,
                                                             triangles[start:start + AREA_CHUNK])
        return areas
    a = vertices[triangles[:, 0]]
    ab, ac = vertices[triangles[:, 1]] - a, vertices[triangles[:, 2]] - a
    x = ab[:, 1] * ac[:, 2] - ab[:, 2] * ac[:, 1]
    y = ab[:, 2] * ac[:, 0] - ab[:, 0] * ac[:, 2]
    z = ab[:, 0] * ac[:, 1] - ab[:, 1] * ac[:, 0]
    return 0.5 * np.sqrt(x * x + y * y + z * z)


def used_vertices(triangles, count):
    """Sorted indices of the vertices (of ``count``) that some triangle uses."""
    used = np.zeros(count, dtype=bool)
    used[np.asarray(triangles).ravel()] = True
    return np.flatnonzero(used)


def prepare_surface(points, face_counts, face_indices, *, name="mesh"):
    """Triangulate, weld and clean a polygon mesh, and normalise its scale.

    Parameters
    ----------
    points : (n, 3) float64 ndarray
    face_counts, face_indices : int ndarrays
        Polygons as in a USD ``Mesh``.
    name : str
        Used in error messages.

    Returns
    -------
    Surface

    Raises
    ------
    BadInputError
        If nothing but degenerate faces is left, or the mesh has no extent.
    """
    points = np.asarray(points, dtype=np.float64)
    # the extent of the points the faces use: a stray point far away (an exporter's spare
    # vertex a million units off) would shrink the body to a few weld cells
    in_faces = np.zeros(len(points), dtype=bool)
    in_faces[np.asarray(face_indices, dtype=np.int64)] = True
    placed = points if in_faces.all() or not in_faces.any() else points[in_faces]
    lo, hi = placed.min(axis=0), placed.max(axis=0)
    scale = float(np.linalg.norm(hi - lo))
    if not scale > 0:
        raise BadInputError(f"{name}: all points coincide; the mesh has no extent")
    centre = (lo + hi) / 2
    normalised = (points - centre) / scale

    # weld: snap to a grid of the tolerance and merge equal keys
    keys = np.round(normalised / WELD_TOLERANCE).astype(np.int64)
    first, point_vertex = distinct_rows(keys)
    vertices = normalised[first]

    triangles, _ = triangulate(face_counts, face_indices)
    triangles = point_vertex[triangles]
    distinct = ((triangles[:, 0] != triangles[:, 1]) & (triangles[:, 1] != triangles[:, 2])
                & (triangles[:, 2] != triangles[:, 0]))
    areas = triangle_areas(vertices, triangles)
    keep = distinct & (areas > DEGENERATE_AREA * max(areas.mean(), 1e-300))
    dropped = int((~keep).sum())
    triangles = triangles[keep]
    if len(triangles) == 0:
        raise BadInputError(f"{name}: every face is degenerate (zero area)")

    # drop vertices no triangle uses, remapping their points to the nearest used vertex
    used = np.zeros(len(vertices), dtype=bool)
    used[triangles.ravel()] = True
    if not used.all():
        from scipy.spatial import cKDTree

        new_index = np.cumsum(used) - 1
        _, nearest = cKDTree(vertices[used]).query(vertices[~used])
        remap = np.where(used, new_index, 0)
        remap[~used] = nearest
        vertices = vertices[used]
        triangles = new_index[triangles]
        point_vertex = remap[point_vertex]
    return Surface(vertices, triangles.astype(np.int64), point_vertex.astype(np.int64),
                   centre, scale, dropped)


def distinct_triangles(triangles):
    """``(triangles, repeated)``: each triangle once, whichever way round it is wound (the
    first of those on the same three corners kept), and how many were left out (a
    double-sided export's back faces: each face again, wound the other way)."""
    first, _ = distinct_rows(np.sort(triangles, axis=1))
    first = np.sort(first)
    return triangles[first], len(triangles) - len(first)


def distinct_rows(keys):
    """``np.unique(keys, axis=0, return_index=True, return_inverse=True)[1:]`` for an
    ``(n, k)`` int array, by a lexicographic sort (0.19 s where ``np.unique`` took 0.50 s
    for 856k points): the first row of each distinct key in key order, and each row's key."""
    order = np.lexsort(keys.T[::-1])
    ordered = keys[order]
    starts = np.r_[True, (ordered[1:] != ordered[:-1]).any(axis=1)] if len(keys) else np.zeros(0, bool)
    inverse = np.empty(len(keys), dtype=np.int64)
    inverse[order] = np.cumsum(starts) - 1
    return order[starts], inverse


def vertex_normals(vertices, triangles):
    """Area-weighted unit vertex normals, ``(v, 3)``."""
    v = vertices[triangles]
    face_normals = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    normals = np.zeros_like(vertices)
    for k in range(3):
        np.add.at(normals, triangles[:, k], face_normals)
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    return normals / np.where(length > 0, length, 1.0)


def edge_uses(triangles):
    """Undirected edges ``(e, 2)`` with ``e[:, 0] < e[:, 1]``, and how many triangles use each."""
    triangles = np.asarray(triangles, dtype=np.int64)
    edges = np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]])
    low, high = edges.min(axis=1), edges.max(axis=1)
    stride = int(high.max()) + 1 if len(high) else 1
    keys, counts = np.unique(low * stride + high, return_counts=True)
    return np.stack([keys // stride, keys % stride], axis=1), counts


def is_closed(triangles):
    """Whether every edge is shared by exactly two triangles."""
    return bool((edge_uses(triangles)[1] == 2).all())


def unique_edges(triangles):
    """Undirected edges ``(e, 2)`` with ``e[:, 0] < e[:, 1]``."""
    return edge_uses(triangles)[0]


def enclosed_volume(vertices, triangles):
    """Signed volume enclosed by a closed, consistently oriented surface. (In chunks of
    ``AREA_CHUNK`` triangles, as :func:`triangle_areas`.)"""
    if len(triangles) > AREA_CHUNK:
        return sum(enclosed_volume(vertices, triangles[start:start + AREA_CHUNK])
                   for start in range(0, len(triangles), AREA_CHUNK))
    a, b, c = (vertices[triangles[:, k]] for k in range(3))
    # a . (b x c), the cross product written out (np.cross is three times slower)
    return float((a[:, 0] * (b[:, 1] * c[:, 2] - b[:, 2] * c[:, 1])
                  + a[:, 1] * (b[:, 2] * c[:, 0] - b[:, 0] * c[:, 2])
                  + a[:, 2] * (b[:, 0] * c[:, 1] - b[:, 1] * c[:, 0])).sum() / 6.0)


def mesh_parts(vertices, triangles, edges=None):
    """``(v,)`` int64: the connected part of the mesh each vertex belongs to (``edges``: its
    :func:`unique_edges`, when the caller has them)."""
    from scipy.sparse import coo_matrix  # here: the rest of this module needs numpy only
    from scipy.sparse.csgraph import connected_components

    edges = unique_edges(triangles) if edges is None else edges
    n = len(vertices)
    graph = coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(n, n))
    return connected_components(graph, directed=False)[1].astype(np.int64)



#: A part holding this share of a surface's area or more is its main body (the MakeHuman
#: base with a sword in its hand: 0.93; RobotExpressive's largest part, its head: 0.39).
MAIN_BODY = 0.6


def main_label(vertices, triangles, parts):
    """The part (a label of ``parts``, per vertex) holding :data:`MAIN_BODY` of the area or
    more, where other parts hold the rest; else -1."""
    area = np.bincount(parts[triangles[:, 0]], weights=triangle_areas(vertices, triangles))
    largest = int(np.argmax(area))
    if np.count_nonzero(area) < 2 or area[largest] < MAIN_BODY * area.sum():
        return -1
    return largest


def main_part(vertices, triangles):
    """The triangles of the part holding most of the area (:func:`main_label`), or None."""
    triangles = np.asarray(triangles, dtype=np.int64)
    parts = mesh_parts(vertices, triangles)
    label = main_label(vertices, triangles, parts)
    return None if label < 0 else triangles[parts[triangles[:, 0]] == label]


def closed_parts(triangles, parts):
    """``(parts.max() + 1,)`` bool: whether each part (labels per vertex) is closed, every
    edge of it used by two triangles."""
    edges, uses = edge_uses(triangles)
    closed = np.ones(int(parts.max()) + 1, dtype=bool)
    closed[parts[edges[uses != 2, 0]]] = False
    return closed

def capped(vertices, triangles, *, largest_part_only=False):
    """``(vertices, triangles)`` with every hole closed by a fan of triangles from the
    middle of its rim, facing the way the rim's triangles face (a scan's open crown or
    soles, which would let the outside into a solid made of the surface); a closed surface
    comes back as it is. ``largest_part_only``: only the holes of the connected part with
    the most vertices (the others may be a character's own open pieces)."""
    triangles = np.asarray(triangles, dtype=np.int64)
    edges, uses = edge_uses(triangles)
    rim = edges[uses == 1]
    if largest_part_only and len(rim):
        part = mesh_parts(vertices, triangles, edges)
        rim = rim[part[rim[:, 0]] == np.bincount(part).argmax()]
    if not len(rim):
        return vertices, triangles
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    n = len(vertices)
    directed = np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]])
    directed = directed[np.isin(directed.min(axis=1) * n + directed.max(axis=1),
                                rim[:, 0] * n + rim[:, 1])]
    graph = coo_matrix((np.ones(len(rim)), (rim[:, 0], rim[:, 1])), shape=(n, n))
    hole = connected_components(graph, directed=False)[1]
    on_rim = np.unique(rim)
    holes, which = np.unique(hole[on_rim], return_inverse=True)
    middles = np.zeros((len(holes), 3))
    np.add.at(middles, which, np.asarray(vertices, dtype=np.float64)[on_rim])
    middles /= np.bincount(which)[:, None]
    number = np.full(n, -1, dtype=np.int64)
    number[on_rim] = n + which
    fans = np.column_stack([directed[:, 1], directed[:, 0], number[directed[:, 0]]])
    return np.vstack([vertices, middles]), np.vstack([triangles, fans])
