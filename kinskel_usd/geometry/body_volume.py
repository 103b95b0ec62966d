"""The body as a solid of voxels: what is inside, how far from the skin, and paths through it.

Markers are proposed from the solid rather than from the surface because a solid does not
care how the surface is made: separate parts (a robot's plates, a mannequin's segments
with small gaps), interpenetrating meshes (eyes in a head, a belt over a waist) and small
holes all fill to one body. The surface is sampled densely into a grid, closed by one
voxel (gaps up to about a voxel wide bridge), and its enclosed cells filled.

Distances inside the solid are geodesic: along the 26-connected voxel graph, either plain
(the extremities: the points farthest from the body's centre through the body) or weighted
by the inverse square of the clearance, so that the path keeps to the middle of each limb
(a medial path, whose clearance along it is the limb's thickness profile).
"""
from __future__ import annotations

import numpy as np
from scipy import sparse
from scipy.sparse import csgraph
from scipy.spatial import cKDTree

#: Voxels along the body's height, and at most this many cells in its bounding box
#: (a coarser grid for bulky bodies keeps the graph small).
CELLS_PER_HEIGHT = 80
MAX_CELLS = 120_000
#: Parts farther apart than this many voxels are not bridged; the body is one piece when
#: its largest piece holds this share of the voxels (loose bits stay apart).
MAX_BRIDGE = 3
ONE_BODY = 0.97
#: Triangles are sampled at this fraction of a voxel, so no voxel the surface crosses is missed.
SAMPLE_SPACING = 0.5

_STEPS = np.array([d for d in np.ndindex(3, 3, 3) if d > (1, 1, 1)]) - 1  # 13 half-neighbours


def surface_samples(vertices, triangles, spacing, *, labels=None):
    """Points on every triangle no farther apart than about ``spacing`` (the vertices too);
    with ``labels`` (one per vertex), also the label of each point (a triangle's first
    corner's for the points inside it)."""
    corners = vertices[triangles]
    longest = np.linalg.norm(corners - np.roll(corners, 1, axis=1), axis=2).max(axis=1)
    steps = np.clip(np.ceil(longest / spacing).astype(np.int64), 1, 256)
    out, named = [vertices], [labels]
    for k in np.unique(steps[steps > 1]):
        i, j = np.meshgrid(np.arange(k + 1), np.arange(k + 1), indexing="ij")
        keep = i + j <= k
        a, b = i[keep] / k, j[keep] / k
        weights = np.column_stack([1.0 - a - b, a, b])
        out.append(np.einsum("sc,tcd->tsd", weights, corners[steps == k]).reshape(-1, 3))
        if labels is not None:
            named.append(np.repeat(labels[triangles[steps == k, 0]], len(a)))
    points = np.concatenate(out)
    return points if labels is None else (points, np.concatenate(named))


def grid_cell(vertices, up):
    """The voxel edge length for a body: :data:`CELLS_PER_HEIGHT` along its height, coarser
    where the box would hold more than :data:`MAX_CELLS`."""
    extent = np.ptp(vertices, axis=0)
    return max(float(np.ptp(vertices @ up)) / CELLS_PER_HEIGHT,
               float(np.prod(extent) / MAX_CELLS) ** (1 / 3))


class BodyVolume:
    """The solid a surface encloses, on a voxel grid.

    Parameters
    ----------
    vertices : (v, 3) float64 ndarray
    triangles : (t, 3) int64 ndarray
    up : (3,) float64 ndarray
        Unit up direction: the grid's cell is a fraction of the height along it.
    offset : float
        Where the grid starts, in cells: what is found in the solid should not depend on it
        (tests move it).
    samples : (s, 3) float64 ndarray, optional
        The surface's :func:`surface_samples` at ``SAMPLE_SPACING`` of a cell, when the
        caller has them (grids at several offsets share them).

    Attributes
    ----------
    cell : float
        Voxel edge length.
    height : float
        The body's extent along ``up``.
    points : (n, 3) float64 ndarray
        Centres of the solid's voxels.
    clearance : (n,) float64 ndarray
        Distance from each voxel to the nearest empty one (about the distance to the skin).
    """

    def __init__(self, vertices, triangles, up, *, offset=0.0, samples=None):
        from scipy import ndimage  # here: only proposals need it, and it is slow to import

        vertices = np.asarray(vertices, dtype=np.float64)
        self.height = float(np.ptp(vertices @ up))
        self.cell = grid_cell(vertices, up)
        origin = vertices.min(axis=0) - (2.5 + offset) * self.cell
        if samples is None:
            samples = surface_samples(vertices, triangles, SAMPLE_SPACING * self.cell)
        index = np.floor((samples - origin) / self.cell).astype(np.int64)
        shape = tuple(index.max(axis=0) + 4)
        grid = np.zeros(shape, dtype=bool)
        grid[tuple(index.T)] = True
        solid = _one_body(grid)
        depth = ndimage.distance_transform_edt(solid) * self.cell
        flat = np.flatnonzero(solid.ravel())
        coords = np.column_stack(np.unravel_index(flat, shape))
        self.points = origin + (coords + 0.5) * self.cell
        self._solid, self._origin = solid, origin
        self.clearance = depth.ravel()[flat]
        lookup = np.full(solid.size, -1, dtype=np.int64)
        lookup[flat] = np.arange(len(flat))
        rows, cols, lengths = [], [], []
        for step in _STEPS:
            other = coords + step
            ok = np.flatnonzero(((other >= 0) & (other < shape)).all(axis=1))
            neighbour = lookup[np.ravel_multi_index(other[ok].T, shape)]
            inside = neighbour >= 0
            rows.append(ok[inside])
            cols.append(neighbour[inside])
            lengths.append(np.full(int(inside.sum()), np.linalg.norm(step) * self.cell))
        self._rows, self._cols = np.concatenate(rows), np.concatenate(cols)
        self._lengths = np.concatenate(lengths)
        self._tree, self._graphs, self._searches = None, {}, {}

    def __len__(self):
        return len(self.points)

    def graph(self, *, medial=False):
        """The voxel graph as a sparse matrix of edge lengths (upper triangle); ``medial``
        divides each length by the square of its clearance in voxels."""
        if medial not in self._graphs:
            lengths = self._lengths
            if medial:
                clearance = 0.5 * (self.clearance[self._rows] + self.clearance[self._cols])
                lengths = lengths / (clearance / self.cell) ** 2
            n = len(self.points)
            self._graphs[medial] = sparse.csr_matrix((lengths, (self._rows, self._cols)),
                                                     shape=(n, n))
        return self._graphs[medial]

    def distances(self, sources, *, medial=False, limit=np.inf):
        """``(distances, predecessors)`` from the nearest of ``sources`` (voxel indices);
        voxels farther than ``limit`` are left at infinity. The search from one voxel is
        kept (the facing and the limbs' paths both start from the body's centre)."""
        key = (int(sources), medial) if np.ndim(sources) == 0 and limit == np.inf else None
        if key in self._searches:
            return self._searches[key]
        d, pred, _ = csgraph.dijkstra(self.graph(medial=medial), directed=False,
                                      indices=np.atleast_1d(sources), min_only=True,
                                      return_predecessors=True, limit=limit)
        if key is not None:
            self._searches[key] = d, pred
        return d, pred

    def nearest(self, point):
        """The voxel nearest a point."""
        if self._tree is None:
            self._tree = cKDTree(self.points)
        return int(self._tree.query(point)[1])

    def chord(self, point, direction):
        """Length of the solid's straight run through ``point`` along unit ``direction``
        (until it first leaves the solid either way)."""
        start = np.floor((np.asarray(point) - self._origin) / self.cell).astype(np.int64)
        steps = np.arange(1, max(self._solid.shape))
        total = 0
        for sign in (1.0, -1.0):
            cells = np.floor((point + sign * np.outer(steps, direction) * self.cell - self._origin)
                             / self.cell).astype(np.int64)
            inside = ((cells >= 0) & (cells < self._solid.shape)).all(axis=1)
            solid = np.zeros(len(cells), dtype=bool)
            solid[inside] = self._solid[tuple(cells[inside].T)]
            total += int(np.argmin(solid)) if not solid.all() else len(solid)
        return (total + bool(self._solid[tuple(start)])) * self.cell


def _one_body(shell):
    """The solid a voxelised surface encloses, gaps of a voxel closed (a mannequin's joints,
    a seam); wider gaps between parts (up to :data:`MAX_BRIDGE` voxels) only while the
    body is still in pieces, until the largest piece holds nearly every voxel."""
    from scipy import ndimage

    ball = ndimage.generate_binary_structure(3, 3)
    for size in range(1, MAX_BRIDGE + 1):
        solid = ndimage.binary_fill_holes(ndimage.binary_closing(shell, ball, iterations=size))
        labels, count = ndimage.label(solid, ball)
        pieces = np.bincount(labels.ravel())[1:]
        if count <= 1 or pieces.max() >= ONE_BODY * pieces.sum():
            break
    return solid


def path_to(predecessors, target):
    """Voxel indices from ``target`` back to the source of a shortest-path search."""
    path = [int(target)]
    while predecessors[path[-1]] >= 0:
        path.append(int(predecessors[path[-1]]))
    return np.array(path)


def grid_turn(vertices, up):
    """The rotation about ``up`` (a grid axis) that lays the body's widest horizontal
    direction (for a standing humanoid, its shoulders or its arms) along the nearest grid
    axis, so that a body is voxelised the same way whichever way it faces. The identity
    when ``up`` is not along a grid axis.

    Returns
    -------
    (3, 3) float64 ndarray
    """
    up = np.asarray(up, dtype=np.float64)
    if np.abs(up).max() < 1.0 - 1e-9:
        return np.eye(3)
    centred = np.asarray(vertices, dtype=np.float64) - np.mean(vertices, axis=0)
    flat = centred - np.outer(centred @ up, up)
    widest = np.linalg.svd(flat, full_matrices=False)[2][0]
    across = np.eye(3)[np.abs(up) < 0.5]
    target = across[np.argmax(np.abs(across @ widest))]
    target = target if target @ widest > 0 else -target
    angle = np.arctan2(np.cross(widest, target) @ up, widest @ target)
    k = np.array([[0.0, -up[2], up[1]], [up[2], 0.0, -up[0]], [-up[1], up[0], 0.0]])
    return np.eye(3) + np.sin(angle) * k + (1.0 - np.cos(angle)) * (k @ k)
