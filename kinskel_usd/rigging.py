"""The rig pipeline on plain data: mesh + markers -> skeleton + skin weights + report.

USD-free: :mod:`kinskel_usd.api` reads a stage into :class:`~kinskel_usd.model.PolygonMesh`
and :class:`~kinskel_usd.model.Markers`, calls :func:`rig_mesh`, and writes the result.
"""
from __future__ import annotations

import logging
import time
import warnings
from dataclasses import dataclass

import numpy as np

from . import naming
from .cache import ContractionCache, mesh_key
from .errors import BadInputError
from .geometry.bone_heat import bone_heat_weights, skeleton_bones, top_influences
from .geometry.closest import closest_points
from .geometry.contraction import contract, is_closed
from .geometry.correspondence import place_joints
from .geometry.frames import joint_frames
from .geometry.inside import InsideGrid
from .geometry.skeleton_graph import (cluster_links, connect_components, joint_clusters,
                                      joint_tree, root_joint)
from .skeleton_tree import reindexed, topological_order
from .geometry.skinning import rigid_weights
from .geometry.surface import prepare_surface
from .model import Markers, PolygonMesh, RigReport, Skeleton, SkinWeights
from .options import RigOptions

log = logging.getLogger(__name__)

#: Fewest markers that make a skeleton (one bone).
MIN_MARKERS = 2


@dataclass(frozen=True)
class MeshRig:
    """What :func:`rig_mesh` returns.

    Attributes
    ----------
    skeleton : Skeleton
        Joint names are the markers' names made valid, unique USD identifiers.
    marker_names : tuple of str
        The markers' own names, in skeleton order.
    weights : SkinWeights
        Per input point.
    report : RigReport
    surface : Surface
        The cleaned body surface the weights were computed on (normalised units).
    surface_weights : SkinWeights
        Per surface vertex, joints in skeleton order.
    """

    skeleton: Skeleton
    marker_names: tuple
    weights: SkinWeights
    report: RigReport
    surface: object = None
    surface_weights: SkinWeights = None

    def carried_weights(self, points, max_influences=4):
        """Weights for other points (clothes, eyes, hair cards), from the closest point of
        the body's surface: the body's weights there, interpolated across its triangle.

        Parameters
        ----------
        points : (n, 3) float64 ndarray
            In the same space and units as the body mesh.
        """
        triangle, barycentric, _ = closest_points(self.surface.vertices, self.surface.triangles,
                                                  self.surface.to_normalised(points))
        dense = np.zeros((len(points), len(self.skeleton.names)))
        corners = self.surface.triangles[triangle]
        slots = self.surface_weights.indices.shape[1]
        for corner in range(3):
            rows = np.repeat(np.arange(len(points))[:, None], slots, axis=1)
            np.add.at(dense, (rows, self.surface_weights.indices[corners[:, corner]]),
                      barycentric[:, corner:corner + 1] * self.surface_weights.weights[corners[:, corner]])
        return SkinWeights(*top_influences(dense, max_influences))


class _Clock:
    def __init__(self, timings):
        self.timings = timings

    def __call__(self, stage):
        now = time.perf_counter()
        self.timings[stage] = now - self._last
        log.info("%s: %.3f s", stage, self.timings[stage])
        self._last = now

    def start(self):
        self._last = time.perf_counter()
        return self


def rig_mesh(mesh, markers, *, up=(0.0, 1.0, 0.0), options=None, progress=None):
    """Build a skeleton inside a mesh from surface markers and bind the mesh to it.

    Parameters
    ----------
    mesh : PolygonMesh
        Points in the space the markers are given in (world space, input units).
    markers : Markers
    up : (3,) array_like
        The asset's up direction.
    options : RigOptions, optional
    progress : callable(done, total, message), optional

    Returns
    -------
    MeshRig

    Raises
    ------
    BadInputError
        Too few markers, or a mesh that cannot be used.
    """
    options = options or RigOptions()
    if not isinstance(mesh, PolygonMesh) or not isinstance(markers, Markers):
        raise TypeError("rig_mesh takes a PolygonMesh and Markers")
    if len(markers) < MIN_MARKERS:
        raise BadInputError(f"{mesh.name}: {len(markers)} marker(s) given; a skeleton needs at "
                            f"least {MIN_MARKERS}")
    report = RigReport(mesh=mesh.name)
    clock = _Clock(report.timings).start()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        surface = prepare_surface(mesh.points, mesh.face_counts, mesh.face_indices, name=mesh.name)
        if surface.dropped_triangles:
            warnings.warn(f"{mesh.name}: dropped {surface.dropped_triangles} degenerate triangle(s)")
        clock("intake")

        contraction, report.cache = _contraction(surface, options, progress)
        report.contraction = contraction.summary()
        log.info("contraction (cache %s): %s", report.cache, report.contraction)
        if not contraction.contracted:
            warnings.warn(f"{mesh.name}: the mesh contracted only to area ratio "
                          f"{contraction.area_ratio:.3g} ({contraction.stop_reason}); joints in "
                          "limbs may sit off-centre")
        clock("contraction")

        up = np.asarray(up, dtype=np.float64)
        roles = naming.joint_roles(markers.names)
        placement = place_joints(surface.vertices, surface.triangles, contraction.vertices,
                                 surface.to_normalised(markers.positions), roles,
                                 up=up, neighbours=options.neighbours, names=markers.names)
        clock("joints")

        labels = joint_clusters(surface.vertices, surface.triangles, contraction.vertices,
                                placement.seeds)
        links = cluster_links(surface.triangles, labels, len(markers))
        links = connect_components(placement.positions, links, markers.names)
        root = root_joint(roles, placement.positions, links)
        parents = joint_tree(placement.positions, links, root, roles)
        order = topological_order(parents, root)
        clock("graph")

        frames = joint_frames(placement.positions, parents, order,
                              up=placement.axes.up, front=placement.axes.front)
        clock("frames")
        if progress:
            progress(0, 1, f"{options.weights} skin weights")
        vertex_indices, vertex_weights = _skin(surface, contraction, labels, frames, parents,
                                               options)
        if progress:
            progress(1, 1, f"{options.weights} skin weights")
        clock("weights")

    report.warnings = [str(w.message) for w in caught]
    for w in caught:
        warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)

    # reorder parents before children and return to input units
    new_index = np.empty(len(order), dtype=np.int64)
    new_index[order] = np.arange(len(order))
    ordered_parents = reindexed(parents, order)
    world = frames[order].copy()
    world[:, :3, 3] = surface.to_input_units(world[:, :3, 3])
    names = tuple(naming.unique_identifiers([markers.names[j] for j in order]))
    skeleton = Skeleton(names, ordered_parents, world)
    weights = SkinWeights(new_index[vertex_indices[surface.point_vertex]],
                          vertex_weights[surface.point_vertex])
    surface_weights = SkinWeights(new_index[vertex_indices], vertex_weights)
    report.joints = [
        {"name": names[i], "marker": markers.names[j],
         "parent": names[ordered_parents[i]] if ordered_parents[i] >= 0 else None,
         "position": world[i, :3, 3].tolist(), "placement": placement.methods[j]}
        for i, j in enumerate(order)]
    return MeshRig(skeleton, tuple(markers.names[j] for j in order), weights, report, surface,
                   surface_weights)


def leaf_lengths(vertices, labels, frames, parents):
    """How far each leaf joint's cluster reaches along its +Y (the head to its crown, the
    hand to its fingertips); the median bone length where the cluster says nothing."""
    positions = frames[:, :3, 3]
    bones = [np.linalg.norm(positions[j] - positions[p]) for j, p in enumerate(parents) if p >= 0]
    fallback = float(np.median(bones)) if bones else 1.0
    lengths = np.full(len(parents), fallback)
    for j in range(len(parents)):
        reach = (vertices[labels == j] - positions[j]) @ frames[j, :3, 1]
        if len(reach) and reach.max() > 0:
            lengths[j] = float(reach.max())
    return lengths


def _skin(surface, contraction, labels, frames, parents, options):
    """Per-vertex ``(indices, weights)``, each ``(v, k)``."""
    lengths = leaf_lengths(surface.vertices, labels, frames, parents)
    if options.weights == "rigid":
        driver = rigid_weights(contraction.vertices, labels, frames, parents,
                               leaf_length=float(np.median(lengths)))
        return driver[:, None], np.ones((len(driver), 1))
    bones = skeleton_bones(frames, parents, lengths)
    inside = InsideGrid(surface.vertices, surface.triangles) if is_closed(surface.triangles) else None
    indices, weights, unseen = bone_heat_weights(surface.vertices, surface.triangles, bones,
                                                 len(parents), inside=inside,
                                                 max_influences=options.max_influences)
    if inside is None:
        warnings.warn("the mesh is not closed: bone heat treats every bone as visible")
    elif unseen > 0.25 * len(surface.vertices):
        warnings.warn(f"{unseen} vertices see no bone through the body; they follow the nearest")
    return indices, weights


def _contraction(surface, options, progress):
    cache = ContractionCache(options.cache_dir) if options.use_cache else None
    key = mesh_key(surface.vertices, surface.triangles, options.contraction.key())
    if cache is not None:
        found = cache.load(key, len(surface.vertices))
        if found is not None:
            return found, "hit"
    result = contract(surface.vertices, surface.triangles, options=options.contraction,
                      progress=progress)
    if cache is not None:
        cache.store(key, result)
    return result, "miss" if cache is not None else "off"
