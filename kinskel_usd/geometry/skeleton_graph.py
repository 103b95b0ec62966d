"""The skeleton graph: joint clusters on the contracted mesh, their links, and a tree.

Every mesh vertex joins the cluster of the joint whose marker it is nearest to *along the
contracted mesh*: a multi-source shortest-path search over mesh edges measured on the
contracted surface, which has collapsed each limb's cross-section, so that distance there
is distance along the skeleton (a little of the rest length is mixed in, so that collapsed
regions still have an order). Clusters grown this way are contiguous on the mesh by
construction. Two joints are linked when their clusters share an edge, i.e. one-ring neighbours. The
kinematic tree is the minimum spanning tree of that graph with edges weighted by the
distance between the joints, hung from the root; it resolves cycles (left and right thigh
clusters touch at the crotch) in favour of the shorter bones.
"""
from __future__ import annotations

import warnings

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import (breadth_first_order, connected_components, dijkstra,
                                  minimum_spanning_tree)
from scipy.spatial import cKDTree

from .surface import unique_edges

#: Weight of the rest edge lengths mixed into the contracted ones.
REST_LENGTH_MIX = 0.3
#: How much longer a link between a left/right joint and the neck or head counts.
SIDE_TO_NECK_PENALTY = 10.0

def joint_clusters(vertices, triangles, contracted, seeds):
    """Assign every vertex to a joint, in contiguous clusters.

    Parameters
    ----------
    vertices : (v, 3) float64 ndarray
        Rest positions.
    triangles : (t, 3) int64 ndarray
    contracted : (v, 3) float64 ndarray
    seeds : list of (s,) int ndarrays
        Seed vertices of each joint (the mesh vertices nearest its marker).

    Returns
    -------
    (v,) int64 ndarray
        Joint index per vertex. Vertices on mesh parts no seed reaches take the joint of
        the nearest vertex that one reaches (the part an ear piece or a button sits on).
    """
    n = len(vertices)
    edges = unique_edges(triangles)
    length = (np.linalg.norm(contracted[edges[:, 0]] - contracted[edges[:, 1]], axis=1)
              + REST_LENGTH_MIX * np.linalg.norm(vertices[edges[:, 0]] - vertices[edges[:, 1]], axis=1))
    graph = sp.coo_matrix((np.maximum(length, 1e-12), (edges[:, 0], edges[:, 1])),
                          shape=(n, n)).tocsr()
    owner = np.full(n, -1, dtype=np.int64)
    for joint, s in enumerate(seeds):
        s = np.asarray(s).ravel()
        owner[s[owner[s] < 0]] = joint
    sources = np.flatnonzero(owner >= 0)
    distance, _, source = dijkstra(graph, directed=False, indices=sources, min_only=True,
                                   return_predecessors=True)
    labels = np.full(n, -1, dtype=np.int64)
    reached = np.isfinite(distance)
    labels[reached] = owner[source[reached]]
    if (~reached).any():  # a part of its own: it goes with the part it sits on or nearest
        _, nearest = cKDTree(vertices[reached]).query(vertices[~reached])
        labels[~reached] = labels[reached][nearest]
    return labels


def cluster_links(triangles, labels, count):
    """Joint pairs whose clusters share a mesh edge.

    Returns
    -------
    (count, count) bool ndarray
        Symmetric adjacency of the skeleton graph.
    """
    edges = unique_edges(triangles)
    a, b = labels[edges[:, 0]], labels[edges[:, 1]]
    links = np.zeros((count, count), dtype=bool)
    cut = a != b
    links[a[cut], b[cut]] = True
    links[b[cut], a[cut]] = True
    return links


def root_joint(roles, positions, links):
    """The root: the first joint whose role is the pelvis, else the centre of the graph.

    The centre is the joint whose farthest joint, along the graph, is nearest.
    """
    pelvis = np.flatnonzero(roles.having("pelvis"))
    if len(pelvis):
        return int(pelvis[0])
    distance = dijkstra(_weighted(positions, links), directed=False)
    distance[~np.isfinite(distance)] = np.inf
    return int(np.argmin(distance.max(axis=1)))


def _weighted(positions, links):
    i, j = np.nonzero(np.triu(links, 1))
    w = np.maximum(np.linalg.norm(positions[i] - positions[j], axis=1), 1e-12)
    k = len(positions)
    return sp.coo_matrix((w, (i, j)), shape=(k, k)).tocsr()


def connect_components(positions, links, names=None):
    """Link the graph's components through their closest joints, warning for each link made."""
    links = links.copy()
    while True:
        count, component = connected_components(sp.csr_matrix(links), directed=False)
        if count <= 1:
            return links
        inside = component == component[0]
        a_idx, b_idx = np.flatnonzero(inside), np.flatnonzero(~inside)
        d = np.linalg.norm(positions[a_idx][:, None] - positions[b_idx][None], axis=2)
        a, b = np.unravel_index(np.argmin(d), d.shape)
        a, b = a_idx[a], b_idx[b]
        links[a, b] = links[b, a] = True
        if names is not None:
            warnings.warn(f"joints {names[a]!r} and {names[b]!r} were linked by distance: their "
                          "clusters do not touch on the mesh (separate parts?)", stacklevel=2)


def joint_tree(positions, links, root, roles=None):
    """Parent of every joint in the minimum spanning tree of the skeleton graph.

    Edges are weighted by the distance between their joints, so where clusters touch in a
    cycle (the two thighs at the crotch, an arm that touches both chest and belly) the
    shortest bones are kept. Rigs never hang a left or right limb from the neck or head,
    although a shoulder is often nearer the base of the neck than the chest: such links
    weigh ``SIDE_TO_NECK_PENALTY`` times their length, so they are kept only when nothing
    else connects. The tree is then hung from ``root``.

    Parameters
    ----------
    positions : (k, 3) float64 ndarray
    links : (k, k) bool ndarray
        Connected, symmetric adjacency.
    root : int
    roles : JointRoles, optional
        The joints' sides and roles.

    Returns
    -------
    (k,) int64 ndarray
        Parent index per joint (same indexing as ``positions``), -1 for the root.
    """
    weights = _weighted(positions, links).tolil()
    if roles is not None:
        sided, neck = roles.sided, roles.having("neck", "head")
        for i, j in zip(*weights.nonzero()):
            if (sided[i] and neck[j]) or (sided[j] and neck[i]):
                weights[i, j] *= SIDE_TO_NECK_PENALTY
    tree = minimum_spanning_tree(weights.tocsr())
    _, predecessors = breadth_first_order(tree, root, directed=False, return_predecessors=True)
    parents = np.asarray(predecessors, dtype=np.int64)
    parents[parents < 0] = -1
    return parents

