"""Bone-heat skin weights (Baran & Popovic 2007; Blender's "Automatic Weights").

For every bone b, solve on the surface ``(-Delta + H) w_b = H p_b``, where Delta is the
cotangent Laplacian, ``H_jj = c / d_j^2`` with d_j the distance from vertex j to its nearest
*visible* bone, and ``p_bj = 1`` where b is that bone. In the weak form solved here,
``(L + A H) w = A H p`` with L the cotangent stiffness matrix and A the vertex areas, every
term is dimensionless, so the weights do not depend on the mesh's units. All bones share
one factorisation. Every vertex has a nearest bone (visible or, failing that, nearest), so
loose parts (an eyeball, a belt, a robot's plates) get weights too.

Three details follow Blender's implementation (``heat_bone_weighting`` in its
meshlaplacian.cc), so that the weights are the first pass riggers know: the distance to a
bone grows where the vertex's normal does not point away from it (``d / ((cos + 1.001) / 2)``),
so a crease or the inside of the other thigh does not pick the wrong bone; its system
amounts to c = 4 in the form above (it scales each Laplacian row by 1 / (2 a) with a vertex
area a that is twice the Voronoi area); heat under 0.025 is dropped and heat up to 0.05
faded in. Measured on the four MakeHuman bodies and Cesium Man with the skeletons kinskel
rigs (``benchmarks/bench_weights.py --blender``): the dominant joint is Blender's at 94-100 %
of the vertices around the knees and elbows, and the weights there differ from Blender's
Automatic Weights by 0.001-0.07 (half the L1 distance; on the base body 0.10 at the knee
with c = 1, plain distances and no fade, 0.007 now). Unlike Blender's, they do not depend on the mesh's size.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ..skeleton_tree import children_lists
from .spd_solve import spd_factor
from .laplacian import cotangent_laplacian, one_ring_areas
from .surface import enclosed_volume, mesh_parts, vertex_normals

#: c in H_jj = c / d_j^2 (Baran & Popovic use 1; Blender's solve amounts to 4).
HEAT = 4.0
#: Points sampled along the path from a vertex to a bone to test that it stays inside.
VISIBILITY_SAMPLES = 8
#: Bones, nearest first, tried for visibility before falling back to the nearest.
VISIBILITY_CANDIDATES = 4
#: Distances to two bones closer than this (fraction of the mesh's size) are a tie.
TIE = 1e-9
#: Influences below this are dropped before normalising.
MIN_WEIGHT = 1e-4
#: Heat below the first is dropped, heat between the two fades in (Blender's limits).
FADE = (0.025, 0.05)
#: Fraction of edges two triangles run along the same way above which the winding, and so
#: every normal, is taken to be unreliable.
MISWOUND = 0.01


@dataclass(frozen=True)
class Bones:
    """Bone segments, each driven by a joint.

    Attributes
    ----------
    starts, ends : (b, 3) float64 ndarrays
    drivers : (b,) int64 ndarray
        The joint each segment moves with.
    """

    starts: np.ndarray
    ends: np.ndarray
    drivers: np.ndarray


@dataclass(frozen=True)
class HeatSurface:
    """What bone heat needs of a surface before the bones are known (:func:`heat_surface`).

    Attributes
    ----------
    normals : (v, 3) float64 ndarray or None
        :func:`outward_normals`.
    stiffness : (v, v) scipy.sparse matrix
        The cotangent stiffness matrix, ``-L``.
    areas : (v,) float64 ndarray
        A third of each vertex's one-ring area.
    inside : InsideGrid or None
        For the visibility test; None treats every bone as visible (open surfaces).
    """

    normals: np.ndarray | None
    stiffness: object
    areas: np.ndarray
    inside: object = None


def heat_surface(vertices, triangles, *, inside=None):
    """The bone-independent part of :func:`bone_heat_weights` on one surface (``inside``:
    its :class:`~kinskel_usd.geometry.inside.InsideGrid`, or None)."""
    vertices = np.asarray(vertices, dtype=np.float64)
    area = one_ring_areas(vertices, triangles) / 3
    area = np.maximum(area, 1e-12 * max(area.mean(), 1e-300))
    return HeatSurface(outward_normals(vertices, triangles),
                       -cotangent_laplacian(vertices, triangles), area, inside)


def skeleton_bones(frames, parents, leaf_lengths):
    """One segment from every joint to each of its children; a leaf joint drives a segment
    of its ``leaf_lengths`` entry along its +Y.

    Parameters
    ----------
    frames : (k, 4, 4) float64 ndarray
    parents : (k,) int64 ndarray
    leaf_lengths : (k,) float64 ndarray
    """
    positions = frames[:, :3, 3]
    starts, ends, drivers = [], [], []
    for j, children in enumerate(children_lists(parents)):
        for c in children:
            if np.linalg.norm(positions[c] - positions[j]) > 0:
                starts.append(positions[j])
                ends.append(positions[c])
                drivers.append(j)
        if len(children) == 0:
            starts.append(positions[j])
            ends.append(positions[j] + frames[j, :3, 1] * leaf_lengths[j])
            drivers.append(j)
    return Bones(np.array(starts), np.array(ends), np.array(drivers, dtype=np.int64))



#: Points along a bone tested for lying inside a part (shares of its length).
ALONG_THE_BONE = np.linspace(0.1, 0.9, 5)


def points_along(starts, ends):
    """Points at :data:`ALONG_THE_BONE` of the way along each segment, ``(5 s, 3)``."""
    starts, ends = np.asarray(starts, dtype=np.float64), np.asarray(ends, dtype=np.float64)
    return (starts[:, None] + ALONG_THE_BONE[None, :, None]
            * (ends - starts)[:, None]).reshape(-1, 3)

def segment_distances(points, bones):
    """Distances ``(n, b)`` from every point to every bone, and where along each bone its
    closest point lies (``t`` in [0, 1], ``(n, b)``). Tables of ``(n, b)`` only, the dot
    products taken as matrix products: the ``(n, b, 3)`` closest points took 30 of the
    115 ms of the 13k-vertex body's bone heat."""
    axis = bones.ends - bones.starts
    length2 = np.maximum(np.einsum("ij,ij->i", axis, axis), 1e-300)
    along = points @ axis.T - np.einsum("ij,ij->i", bones.starts, axis)  # (p - s) . a
    t = np.clip(along / length2, 0.0, 1.0)
    # |p - s - t a|^2 = |p - s|^2 - 2 t (p - s) . a + t^2 |a|^2
    to_start = (np.einsum("ij,ij->i", points, points)[:, None] - 2.0 * (points @ bones.starts.T)
                + np.einsum("ij,ij->i", bones.starts, bones.starts))
    return np.sqrt(np.maximum(to_start - t * (2.0 * along - t * length2), 0.0)), t


def outward_normals(vertices, triangles):
    """Unit vertex normals, turned outwards part by part (a part whose triangles enclose a
    negative volume is taken to be wound inwards); None where the triangles are not wound
    consistently (more than ``MISWOUND`` of the edges run the same way in both triangles)."""
    n = len(vertices)
    directed = np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]])
    keys, counts = np.unique(directed[:, 0] * n + directed[:, 1], return_counts=True)
    if (counts > 1).sum() > MISWOUND * len(keys):
        return None
    normals = vertex_normals(vertices, triangles)
    triangle_part = mesh_parts(vertices, triangles)[triangles[:, 0]]
    for label in np.unique(triangle_part):
        mine = triangles[triangle_part == label]
        corners = np.unique(mine)
        if enclosed_volume(vertices - vertices[corners].mean(axis=0), mine) < 0:
            normals[corners] *= -1
    return normals


def facing_distances(points, normals, bones):
    """Distances to every bone, grown where a point's normal does not point away from the
    bone (Blender's rule: ``d / ((cos + 1.001) / 2)``), and ``t`` as
    :func:`segment_distances` gives it."""
    distance, t = segment_distances(points, bones)
    # (p - closest) . n = (p - s) . n - t (a . n)
    away = (np.einsum("ij,ij->i", points, normals)[:, None] - normals @ bones.starts.T
            - t * (normals @ (bones.ends - bones.starts).T))
    cosine = away / np.maximum(distance, 1e-300)
    return distance / (0.5 * (cosine + 1.001)), t


def nearest_visible_bone(points, bones, inside=None, normals=None):
    """For every point, its nearest bone whose closest point it sees through the body.

    Parameters
    ----------
    points : (n, 3) float64 ndarray
    bones : Bones
    inside : InsideGrid, optional
        Without it (open surfaces), every bone counts as visible.
    normals : (n, 3) float64 ndarray, optional
        Outward unit normals; with them, distances are :func:`facing_distances`.

    Returns
    -------
    bone : (n,) int64 ndarray
    distance : (n,) float64 ndarray
    visible : (n,) bool ndarray
        False where no candidate was visible and the nearest was taken.
    """
    if normals is None:
        distance, along = segment_distances(points, bones)
    else:
        distance, along = facing_distances(points, normals, bones)
    # a point behind a joint is equally near both bones that meet there: settle such ties
    # the same way at any scale (by bone order), not by rounding noise
    size = float(np.linalg.norm(np.ptp(points, axis=0))) or 1.0
    ranked = np.round(distance / (TIE * size))
    order = np.argsort(ranked, axis=1, kind="stable")[:, :VISIBILITY_CANDIDATES]
    rows = np.arange(len(points))
    if inside is None:
        best = order[:, 0]
        return best, distance[rows, best], np.ones(len(points), dtype=bool)
    fractions = np.linspace(0.0, 1.0, VISIBILITY_SAMPLES + 1)[1:]
    axis = bones.ends - bones.starts
    chosen = np.full(len(points), -1, dtype=np.int64)
    for rank in range(order.shape[1]):
        todo = np.flatnonzero(chosen < 0)
        if len(todo) == 0:
            break
        bone = order[todo, rank]
        closest = bones.starts[bone] + along[todo, bone][:, None] * axis[bone]
        step = closest - points[todo]
        path = points[todo, None] + fractions[None, :, None] * step[:, None]
        # the first cells next to the surface may be counted outside: skip them
        near_surface = fractions[None, :] * np.linalg.norm(step, axis=1)[:, None] < 2 * inside.cell
        seen = (inside.contains(path) | near_surface).all(axis=1)
        chosen[todo[seen]] = bone[seen]
    visible = chosen >= 0
    chosen[~visible] = order[~visible, 0]
    return chosen, distance[rows, chosen], visible


def bone_heat_weights(vertices, triangles, bones, joint_count, *, inside=None, max_influences=4,
                      heat=None):
    """Smooth skin weights by heat diffusion from the bones.

    Parameters
    ----------
    vertices : (v, 3) float64 ndarray
    triangles : (t, 3) int64 ndarray
    bones : Bones
    joint_count : int
    inside : InsideGrid, optional
        For the visibility test; None treats every bone as visible (open surfaces).
    max_influences : int
        Influences kept per vertex (the largest), then renormalised.
    heat : HeatSurface, optional
        :func:`heat_surface` of these vertices and triangles, made beforehand (it then
        holds the ``inside`` grid).

    Returns
    -------
    indices, weights : (v, max_influences) ndarrays
        Joint indices and weights, sorted by decreasing weight, rows summing to 1; unused
        slots have index 0 and weight 0.
    invisible : int
        Vertices that saw no bone through the body and took the nearest one.

    References
    ----------
    I. Baran, J. Popovic. Automatic Rigging and Animation of 3D Characters. SIGGRAPH 2007.
    """
    vertices = np.asarray(vertices, dtype=np.float64)
    n = len(vertices)
    surface = heat_surface(vertices, triangles, inside=inside) if heat is None else heat
    bone, distance, visible = nearest_visible_bone(vertices, bones, surface.inside,
                                                   surface.normals)
    size = float(np.linalg.norm(np.ptp(vertices, axis=0)))
    distance = np.maximum(distance, 1e-6 * size)
    source = surface.areas * (HEAT / distance ** 2)
    factor = spd_factor(surface.stiffness + sp.diags(source))
    sources = np.zeros((n, len(bones.drivers)))
    sources[np.arange(n), bone] = source
    per_bone = factor.solve(sources)
    per_joint = np.zeros((n, joint_count))
    np.add.at(per_joint.T, bones.drivers, per_bone.T)
    cold = np.clip(per_joint, 0, None).sum(axis=1) <= 0  # nothing reached: follow the nearest
    per_joint[cold, bones.drivers[bone[cold]]] = 1.0
    return (*top_influences(faded(per_joint), max_influences), int((~visible).sum()))


def faded(heat):
    """Heat under ``FADE[0]`` dropped, heat from ``FADE[0]`` to ``FADE[1]`` faded in linearly
    (from 0 to ``FADE[1]``), so no vertex keeps a trace of a distant bone; a vertex whose
    heat is all that small keeps it (it still needs a bone)."""
    low, high = FADE
    heat = np.clip(heat, 0.0, None)
    out = np.where(heat >= high, heat, np.where(heat > low, (heat - low) / (high - low) * high, 0.0))
    empty = out.max(axis=1) <= 0
    out[empty] = heat[empty]
    return out


def top_influences(per_joint, count):
    """The ``count`` largest weights of each row, clipped at 0, normalised, sorted."""
    per_joint = np.clip(per_joint, 0.0, None)
    count = min(count, per_joint.shape[1])
    order = np.argsort(-per_joint, axis=1, kind="stable")[:, :count]
    weights = np.take_along_axis(per_joint, order, axis=1)
    weights[weights < MIN_WEIGHT * weights[:, :1]] = 0.0
    total = weights.sum(axis=1, keepdims=True)
    weights = weights / np.where(total > 0, total, 1.0)
    empty = total[:, 0] <= 0
    weights[empty, 0] = 1.0
    order = np.where(weights > 0, order, 0)
    return order.astype(np.int64), weights
