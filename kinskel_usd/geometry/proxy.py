"""The body the rig is computed on: the scan's body shells, simplified when the scan is big.

A scan brings more than the body: a floor disc under the feet, loose bits, a separate hair
cap, and far more vertices than the body's shape needs. The rig's stages (contraction,
placement, the tree, skin weights) run on a proxy:

- **Body shells**: every connected shell but the loose ones — a shell holding less than
  :data:`LOOSE_AREA` of the surface, an open, flat one (a floor disc, a ground patch:
  thinner than :data:`FLAT` of its size), or a base the body stands on (a plinth under a
  sculpt: below the rest and under their middle, see :data:`BASE_TOP`). A character made
  of parts (a robot, a mannequin) keeps every part. Shells worn over the body (clothes, a
  hair cap: :mod:`~kinskel_usd.geometry.layers`) are left out too. Both take the weights
  of the body where they are nearest.
- **Simplified**: a body of more than :data:`PROXY_FROM` vertices is decimated to about
  :data:`PROXY_VERTICES` by quadric edge collapse (``fast_simplification``, Garland and
  Heckbert's error metric), enough for a body's joints and weights at any scan size; the
  full mesh's points take their weights from the proxy's closest point, interpolated
  across its triangle, so no seam shows.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .layers import layer_shells
from .surface import distinct_triangles, edge_uses, mesh_parts, triangle_areas, used_vertices

#: Bodies with more vertices than this are computed on a proxy of PROXY_VERTICES.
PROXY_FROM = 24_000
PROXY_VERTICES = 16_000
#: A shell with less than this share of the surface's area is loose.
LOOSE_AREA = 0.002
#: An open shell thinner than this share of its largest extent is flat (a floor, a plane).
FLAT = 0.03
#: A shell whose top lies this near the other shells' lowest point (share of their height)
#: or below it, under their middle, is a base they stand on (a plinth, a turntable).
BASE_TOP = 0.02


@dataclass(frozen=True)
class BodyProxy:
    """The surface the rig is computed on.

    Attributes
    ----------
    vertices : (v, 3) float64 ndarray
    triangles : (t, 3) int64 ndarray
    carried : bool
        Whether the proxy differs from the full surface (simplified, or loose shells left
        out): then the full surface's points take their weights from it by closest point.
    loose_shells : int
    loose_area : float
        Share of the surface's area in loose shells.
    holes : int
        Open boundary loops of the body shells (edges used by one triangle).
    non_manifold_edges : int
        Edges of the body shells used by more than two triangles.
    repeated_triangles : int
        Triangles left out for repeating another on the same corners (see
        :func:`~kinskel_usd.geometry.surface.distinct_triangles`).
    layers : int
    layer_area : float
        Shells worn over the body (clothes, hair: :mod:`~kinskel_usd.geometry.layers`), left
        out as the loose ones are, and their share of the surface's area.
    full_body : (b, 3) int64 ndarray or None
        The input's triangles of the body shells, where some shells were left out (the
        surface the viewing lines end on); None: all of them.
    worn : (w, 3) int64 ndarray or None
        The input's triangles of the layers (markers clicked on clothes lie on them).
    """

    vertices: np.ndarray
    triangles: np.ndarray
    carried: bool = False
    loose_shells: int = 0
    loose_area: float = 0.0
    holes: int = 0
    non_manifold_edges: int = 0
    repeated_triangles: int = 0
    layers: int = 0
    layer_area: float = 0.0
    full_body: np.ndarray | None = None
    worn: np.ndarray | None = None


def body_proxy(vertices, triangles, *, up=None, proxy_from=PROXY_FROM,
               proxy_vertices=PROXY_VERTICES, progress=None):
    """The body shells of a surface, simplified when there are many vertices.

    Parameters
    ----------
    vertices : (v, 3) float64 ndarray
    triangles : (t, 3) int64 ndarray
    up : (3,) float64 ndarray, optional
        The up direction: a base the body stands on (a plinth) is told by it.
    proxy_from, proxy_vertices : int
        Bodies with more than ``proxy_from`` vertices are simplified to about
        ``proxy_vertices``.
    progress : callable(done, total, message), optional
        Told of each step: the shells, the simplification.

    Returns
    -------
    BodyProxy
    """
    vertices = np.asarray(vertices, dtype=np.float64)
    triangles = np.asarray(triangles, dtype=np.int64)
    if progress:
        progress(0, 2, f"finding the body among {len(vertices):,} vertices")
    edges, uses = edge_uses(triangles)
    repeated = 0
    if (uses > 2).any():  # a repeated triangle makes its edges over-used
        triangles, repeated = distinct_triangles(triangles)
        if repeated:
            edges, uses = edge_uses(triangles)
    keep, worn, loose, loose_area, layers, layer_area = _body_triangles(vertices, triangles,
                                                                         edges, uses, up)
    body = triangles[keep] if loose or layers else triangles  # keep is all True without either
    if loose or layers:
        edges, uses = edge_uses(body)
    holes = _boundary_loops(edges[uses == 1])
    non_manifold = int((uses > 2).sum())
    worn = None if worn is None else triangles[worn]
    del edges, uses, keep  # not held through the simplification, whose own peak is the run's
    used = used_vertices(body, len(vertices))
    carried = loose + layers > 0
    if len(used) > proxy_from:
        if progress:
            progress(1, 2, f"simplifying {len(used):,} vertices to {proxy_vertices:,}")
        points, faces = _simplified(vertices, body, proxy_vertices)
        carried = True
    else:
        index = np.full(len(vertices), -1, dtype=np.int64)
        index[used] = np.arange(len(used))
        points, faces = vertices[used], index[body]
        if not carried and len(used) < len(vertices):
            carried = True  # vertices no triangle keeps
    if progress:
        progress(2, 2, f"proxy of {len(points):,} vertices")
    return BodyProxy(points, faces, bool(carried), loose, loose_area, holes, non_manifold,
                     repeated, layers, layer_area, body if loose or layers else None, worn)


def _body_triangles(vertices, triangles, edges, uses, up=None):
    """``(keep, worn, loose shells, their area share, layers, their area share)``: the
    triangles of the body shells, and those of the layers (None without any)."""
    part = mesh_parts(vertices, triangles, edges)[triangles[:, 0]]
    shells = np.unique(part)
    if len(shells) == 1:
        return np.ones(len(triangles), dtype=bool), None, 0, 0.0, 0, 0.0
    areas = triangle_areas(vertices, triangles)
    total = float(areas.sum()) or 1.0
    share = np.bincount(part, weights=areas) / total
    open_vertex = np.zeros(len(vertices), dtype=bool)
    open_vertex[edges[uses == 1].ravel()] = True
    loose = []
    for shell in shells:
        if share[shell] < LOOSE_AREA:
            loose.append(shell)
            continue
        members = used_vertices(triangles[part == shell], len(vertices))
        if not open_vertex[members].any():
            continue
        points = vertices[members] - vertices[members].mean(axis=0)
        extents = np.linalg.svd(points, full_matrices=False, compute_uv=False) / np.sqrt(len(points))
        if extents[-1] < FLAT * extents[0]:
            loose.append(shell)
    if up is not None:
        loose += _bases(vertices, triangles, part, [s for s in shells if s not in loose], up)
    if len(loose) == len(shells):  # nothing but loose bits: keep them all as the body
        return np.ones(len(triangles), dtype=bool), None, 0, 0.0, 0, 0.0
    layers = layer_shells(vertices, triangles, part, [s for s in shells if s not in loose])
    worn = np.isin(part, layers) if layers else None
    keep = ~np.isin(part, loose + layers)
    return (keep, worn, len(loose), float(share[loose].sum()), len(layers),
            float(share[layers].sum()))


def _bases(vertices, triangles, part, shells, up):
    """The shells the others stand on: wholly below them (their top within
    :data:`BASE_TOP` of the others' lowest point) and under the middle of them, as a plinth
    or a turntable is. A robot's or a mannequin's separate foot is under one side only."""
    if len(shells) < 2:
        return []
    up = np.asarray(up, dtype=np.float64) / np.linalg.norm(up)
    across = np.linalg.svd(up[None])[2][1:]  # two directions across up
    boxes = {}
    for shell in shells:
        points = vertices[np.unique(triangles[part == shell])]
        height, flat = points @ up, points @ across.T
        boxes[shell] = (height.min(), height.max(), flat.min(axis=0), flat.max(axis=0))
    bases = []
    for shell in shells:
        rest = [boxes[other] for other in shells if other != shell]
        bottom, top = min(b[0] for b in rest), max(b[1] for b in rest)
        middle = 0.5 * (np.min([b[2] for b in rest], axis=0) + np.max([b[3] for b in rest], axis=0))
        low, high, flat_low, flat_high = boxes[shell]
        if (high <= bottom + BASE_TOP * (top - bottom)
                and (flat_low <= middle).all() and (middle <= flat_high).all()):
            bases.append(shell)
    return bases if len(bases) < len(shells) else []


def _boundary_loops(edges):
    """How many closed loops a set of boundary edges makes (connected pieces)."""
    if len(edges) == 0:
        return 0
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    nodes, inverse = np.unique(edges.ravel(), return_inverse=True)
    pairs = inverse.reshape(-1, 2)
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])),
                       shape=(len(nodes), len(nodes)))
    return int(connected_components(graph, directed=False)[0])


def _simplified(vertices, triangles, target):
    """Quadric edge-collapse decimation to about ``target`` vertices (``fast_simplification``)."""
    import fast_simplification

    used = used_vertices(triangles, len(vertices))
    index = np.full(len(vertices), -1, dtype=np.int64)
    index[used] = np.arange(len(used))
    reduction = 1.0 - target / len(used)
    points, faces = fast_simplification.simplify(vertices[used], index[triangles].astype(np.int32),
                                                 target_reduction=reduction)
    faces = np.asarray(faces, dtype=np.int64)
    areas = triangle_areas(points, faces)
    faces = faces[areas > 1e-12 * max(areas.mean(), 1e-300)]
    kept = used_vertices(faces, len(points))
    remap = np.full(len(points), -1, dtype=np.int64)
    remap[kept] = np.arange(len(kept))
    return np.asarray(points, dtype=np.float64)[kept], remap[faces]
