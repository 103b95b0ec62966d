"""Triangles wound against their neighbours, turned to agree with them.

A part mirrored in a modelling program without its faces turned (an arm copied to the other
side), or a scan whose reconstruction lost track of a patch, leaves triangles whose winding
disagrees with the triangles next to them: across a shared edge, two agreeing triangles run
it in opposite directions. The rays through the body count where they enter it by the faces'
normals, so such a patch reads as the body's inside (a mirrored arm moved the joints 3 % of
the height). Each piece of the surface (triangles joined by edges that two of them share) is
wound the way most of its triangles are; which way is out is then the caller's question
(:func:`~kinskel_usd.geometry.surface.enclosed_volume`).

The two windings of every triangle are the two nodes of a graph in which a shared edge
joins the windings that agree; a piece that can be wound one way splits into two components,
and each triangle takes the one that holds more of its piece's triangles as they are.
"""
from __future__ import annotations

import numpy as np


def consistent_winding(triangles):
    """``(triangles, flipped)``: each piece wound as most of its triangles are, and a
    ``(t,)`` bool mask of those turned. Edges used by more than two triangles join nothing;
    a piece that cannot be wound one way (a Moebius strip) is left as it is."""
    from scipy.sparse import coo_matrix  # here: only the rig's proxy stage needs it
    from scipy.sparse.csgraph import connected_components

    triangles = np.asarray(triangles, dtype=np.int64)
    count = len(triangles)
    if count == 0:
        return triangles, np.zeros(0, dtype=bool)
    start, end = triangles.ravel(), triangles[:, [1, 2, 0]].ravel()  # half-edges
    low, high = np.minimum(start, end), np.maximum(start, end)
    key = low * (int(high.max()) + 1) + high
    order = np.argsort(key, kind="stable")
    ordered = key[order]
    first = np.flatnonzero(np.r_[True, ordered[1:] != ordered[:-1]])
    uses = np.diff(np.r_[first, len(ordered)])
    pair = first[uses == 2]
    a, b = order[pair], order[pair + 1]
    agree = start[a] != start[b]  # run in opposite directions
    if agree.all():
        return triangles, np.zeros(count, dtype=bool)
    fa, fb = a // 3, b // 3
    other = np.where(agree, fb, fb + count)  # winding 0 of a meets this winding of b
    rows = np.concatenate([fa, fa + count])
    cols = np.concatenate([other, (other + count) % (2 * count)])
    graph = coo_matrix((np.ones(len(rows), dtype=np.int8), (rows, cols)), shape=(2 * count,) * 2)
    _, labels = connected_components(graph, directed=False)
    as_is, turned = labels[:count], labels[count:]
    held = np.bincount(as_is, minlength=labels.max() + 1)  # triangles as they are, per side
    flipped = (as_is != turned) & (held[as_is] < held[turned])
    if not flipped.any():
        return triangles, flipped
    fixed = triangles.copy()
    fixed[flipped] = fixed[flipped][:, ::-1]
    return fixed, flipped
