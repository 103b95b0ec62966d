"""The rig as stages: mesh + markers -> skeleton + skin weights.

    intake    mesh                                   -> Surface (triangles, welded, unit size)
    proxy     surface, up                            -> Surface the rig is computed on: the body
                                                        shells, simplified when big, its
                                                        defects mended (pipeline/body_surface.py)
    markers   mesh, proxy, given markers, up         -> Markers (the given ones, and proposals
                                                        for the standard joints they leave out)
    roles     markers                                -> JointRoles (read from the names once)
    contract  surface                                -> Contraction (cached on disk)
    place     surface, contract, markers, roles, up  -> JointPlacement
    tree      mesh, surface, contract, place, markers, roles -> JointTree (clusters, links,
                                                        parents), checked
    frames    place, tree                            -> (k, 4, 4) joint frames
    heat      surface                                -> HeatSurface (what bone heat needs
                                                        before the bones: normals, stiffness,
                                                        areas, inside grid)
    weights   surface, contract, tree, frames, heat  -> SkinWeights per surface vertex
    carry     mesh, surface                          -> every input point's closest point on
                                                        a proxy (None without one)
    skeleton  mesh, markers, surface, proxy, tree, frames, weights, carry -> MeshRig (input
                                                        units, joints ordered parents first)

The stages from ``markers`` on take the proxy as their surface. ``markers``, ``roles``,
``heat`` and ``carry`` are ``concurrent``: where the process may fork, they run in a child
beside the contraction and the stages after it (see
:func:`~kinskel_usd.pipeline.runner.run_stages`).

Every stage is a plain function of plain data (no USD, no timing, caching or warning
capture: :func:`~kinskel_usd.pipeline.runner.run_stages` does those). Roles and sides are
read from the marker names once, in the ``roles`` stage, and passed down as arrays. To swap a
stage (a proxy contraction for big scans) or add one (markers proposed from the mesh),
give :func:`rig_mesh` other ``stages``, made with
:func:`~kinskel_usd.pipeline.runner.replace_stage` or
:func:`~kinskel_usd.pipeline.runner.insert_stage` from :data:`RIG_STAGES`.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass, replace

import numpy as np

from .. import naming
from ..errors import ImplausibleRigError
from ..forked import fork_is_safe, usable_cores
from ..geometry.bone_heat import bone_heat_weights, heat_surface, skeleton_bones
from ..geometry.closest import closest_points
from ..geometry.contraction import contract as contract_surface
from ..geometry.correspondence import TRUNK_DEPTHS, place_joints
from ..geometry.frames import joint_frames
from ..geometry.humanoid_tree import (attach_unplaced, crossed_sides, named_link_gaps,
                                      named_parents, tree_faults)
from ..geometry.humanoid_roles import MIDLINE, humanoid_roles, midline_offsets, unnamed_roles
from ..geometry.inside import InsideGrid
from ..geometry.skeleton_graph import (cluster_links, connect_components, joint_clusters,
                                       joint_tree, root_joint)
from ..geometry.skinning import (closest_on_surface, interpolated_weights,
                                 parts_follow_one_bone, rigid_weights)
from ..geometry.surface import is_closed, prepare_surface
from ..model import AUTO, Markers, MeshRig, PolygonMesh, RigReport, Skeleton, SkinWeights
from ..options import RigOptions
from ..skeleton_tree import reindexed, topological_order
from .body_surface import proxy
from .proposal import complete_markers, marker_roles
from .runner import Stage, recorded_warnings, run_stages
from .stage_cache import StageCache
from .tree_checks import check_near_its_parent, check_sides, check_standing

#: Input points this near the proxy's surface (normalised units: 0.1 % of the diagonal, more
#: than simplification moves the surface) take the first proxy point found that near.
ON_THE_PROXY = 1e-3
#: A marker this near a layer worn over the body (normalised units) was clicked on it.
ON_A_LAYER = 2e-3
#: Unnamed markers from this many on are taken for a humanoid's (trunk and four limbs).
MIN_INFERRED = 9


@dataclass(frozen=True)
class JointTree:
    """What the ``tree`` stage found, joints indexed as the markers are.

    Attributes
    ----------
    labels : (v,) int64 ndarray
        The joint cluster of every surface vertex.
    links : (k, k) bool ndarray
        Joints whose clusters touch (and links made by distance, with a warning).
    root : int
    parents : (k,) int64 ndarray
        -1 for the root.
    order : (k,) int64 ndarray
        Parents before children.
    front : (3,) float64 ndarray or None
        Which way the body faces, where the tree found it and the markers did not say
        (unnamed markers: the toes of the roles it gave them); else the placement's.
    """

    labels: np.ndarray
    links: np.ndarray
    root: int
    parents: np.ndarray
    order: np.ndarray
    front: np.ndarray | None = None


def intake(mesh, *, options):
    """The body's polygons as a clean triangle surface in normalised units."""
    surface = prepare_surface(mesh.points, mesh.face_counts, mesh.face_indices, name=mesh.name)
    if surface.dropped_triangles:
        warnings.warn(f"{mesh.name}: dropped {surface.dropped_triangles} degenerate triangle(s)")
    return surface


def _stepped(progress, message):
    """A ``progress(done, total)`` for a geometry loop, drawn with ``message`` (or None)."""
    if progress is None:
        return None
    return lambda done, total: progress(done, total, f"{message}: {done:,} of {total:,}")


def contract(surface, *, options, progress=None):
    """The surface contracted to its curve skeleton (Au et al. 2008)."""
    return contract_surface(surface.vertices, surface.triangles, options=options.contraction,
                            progress=progress)


def place(full, surface, contracted, markers, roles, up, *, options):
    """Each marker's joint inside the body; on a proxy, the viewing lines' ends through
    the body taken on the full surface (wound as the proxy is)."""
    wound = surface.full_triangles
    if wound is None:
        wound = full.triangles[:, ::-1] if surface.turned else full.triangles
    return place_joints(surface.vertices, surface.triangles, contracted.vertices,
                        surface.to_normalised(markers.positions), roles,
                        up=np.asarray(up, dtype=np.float64), neighbours=options.neighbours,
                        names=markers.names, trunk_depth=TRUNK_DEPTHS[options.spine],
                        full_surface=(full.vertices, wound) if surface.carried else None,
                        from_front=np.array([source == AUTO for source in markers.sources]),
                        worn=_on_layers(full, surface, markers.positions))


def _on_layers(full, surface, positions):
    """Which markers lie on a layer worn over the body (clicked on its clothes), or None."""
    if surface.worn_triangles is None:
        return None
    distance = closest_points(full.vertices, surface.worn_triangles,
                              surface.to_normalised(positions))[2]
    return distance <= ON_A_LAYER


def tree(mesh, surface, contracted, placement, markers, roles, *, options):
    """Clusters of contracted vertices, their links, and the kinematic tree: the humanoid
    topology where roles are known, the cluster graph for the rest; checked before use."""
    labels = joint_clusters(surface.vertices, surface.triangles, contracted.vertices,
                            placement.seeds)
    links = cluster_links(surface.triangles, labels, len(roles))
    positions, names = placement.positions, markers.names
    inferred = len(roles) >= MIN_INFERRED and all(r is None for r in roles.roles)
    if len(roles) >= MIN_INFERRED and not inferred and None in roles.roles:
        roles = unnamed_roles(roles, positions, links, surface.vertices, placement.axes)
    if inferred:
        roles, unplaced = humanoid_roles(positions, links, surface.vertices, placement.axes)
        if roles is None:
            raise ImplausibleRigError(
                f"{mesh.name}: the marker names say nothing kinskel knows, and joints "
                f"{', '.join(repr(names[j]) for j in unplaced)} could not be placed in a "
                "humanoid tree from the mesh; name the markers (Hips, LeftUpLeg, LeftLeg …)")
    parents, root = named_parents(roles, positions, placement.axes.up)
    if root is None:  # no trunk joint is named: the cluster graph alone
        links = connect_components(positions, links, names)
        root = root_joint(roles, positions, links)
        parents = joint_tree(positions, links, root, roles)
    else:
        placed = parents >= 0
        placed[root] = True
        lateral, height = midline_offsets(positions, surface.vertices, placement.axes)
        parents = attach_unplaced(parents, placed, positions, links, roles, names,
                                  midline=np.abs(lateral) < MIDLINE * height)
        named = np.array([r is not None for r in roles.roles])
        for child, parent, gap in named_link_gaps(surface.vertices, labels, links, positions,
                                                  parents, named):
            check_near_its_parent(mesh.name, surface, markers, placement, child, parent, gap)
            warnings.warn(f"joints {names[child]!r} and {names[parent]!r} are linked by their "
                          f"names, but their clusters are {gap * surface.scale:.3g} units apart "
                          "on the mesh: are the markers named right?")
    faults = tree_faults(parents, roles)
    if faults:
        child, parent, what = faults[0]
        raise ImplausibleRigError(f"{mesh.name}: the tree hangs joint {names[child]!r} from "
                                  f"{names[parent]!r}: {what}; nothing was written")
    check_standing(mesh.name, roles, positions, placement.axes.up)
    front = None
    if inferred:  # sides of the tree's own guessing (the markers did not tell the front)
        _, feet = crossed_sides(roles, positions, placement.axes.up)
        front = -placement.axes.front if feet is not None and feet @ placement.axes.front < 0 else None
    else:
        check_sides(mesh.name, roles, positions, placement.axes.up, names)
    return JointTree(labels, links, root, parents, topological_order(parents, root), front)


def frames(placement, joints, *, options):
    """Joint-to-world matrices (normalised units): +Y along the bone, +Z to the front."""
    front = placement.axes.front if joints.front is None else joints.front
    return joint_frames(placement.positions, joints.parents, joints.order,
                        up=placement.axes.up, front=front)


def heat(surface, *, options):
    """What bone heat needs of the surface before the bones are known (its normals,
    stiffness, areas and inside grid); None for rigid weights."""
    if options.weights == "rigid":
        return None
    inside = InsideGrid(surface.vertices, surface.triangles) if is_closed(surface.triangles) else None
    return heat_surface(surface.vertices, surface.triangles, inside=inside)


def weights(surface, contracted, joints, joint_frames_, surface_heat, *, options, progress=None):
    """Skin weights per surface vertex: bone heat, or every vertex on its nearest bone; a
    separate part that holds no joint follows one bone either way."""
    if progress:
        progress(0, 1, f"{options.weights} skin weights")
    lengths = leaf_lengths(surface.vertices, joints.labels, joint_frames_, joints.parents)
    bones = skeleton_bones(joint_frames_, joints.parents, lengths)
    if options.weights == "rigid":
        driver = rigid_weights(contracted.vertices, joints.labels, joint_frames_, joints.parents,
                               leaf_length=float(np.median(lengths)))
        indices, values = driver[:, None], np.ones((len(driver), 1))
    else:
        indices, values, unseen = bone_heat_weights(surface.vertices, surface.triangles, bones,
                                                    len(joints.parents), heat=surface_heat,
                                                    max_influences=options.max_influences)
        if surface_heat.inside is None:
            warnings.warn("the mesh is not closed: bone heat treats every bone as visible")
        elif unseen > 0.25 * len(surface.vertices):
            warnings.warn(f"{unseen} vertices see no bone through the body; they follow the "
                          "nearest")
    indices, values = parts_follow_one_bone(surface.vertices, surface.triangles, indices, values,
                                            joint_frames_, holding=True, bones=bones)
    if progress:
        progress(1, 1, f"{options.weights} skin weights")
    return SkinWeights(indices, values)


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


def carry(mesh, surface, *, options, progress=None):
    """Where every input point meets the proxy the rig is computed on: its closest point's
    triangle and barycentric coordinates (the weights are carried from there); None
    without a proxy."""
    if not surface.carried:
        return None
    return closest_on_surface(surface.vertices, surface.triangles,
                              surface.to_normalised(mesh.points), within=ON_THE_PROXY,
                              progress=_stepped(progress, "every point on the proxy"))


def skeleton(mesh, markers, surface, skin_surface, placement, joints, joint_frames_, skin,
             carried, *, options, progress=None):
    """The skeleton in the input's units with its joints ordered parents first, and the
    weights per input point (from the proxy's closest point where the rig was computed on
    a proxy)."""
    order = joints.order
    new_index = np.empty(len(order), dtype=np.int64)
    new_index[order] = np.arange(len(order))
    parents = reindexed(joints.parents, order)
    world = joint_frames_[order].copy()
    world[:, :3, 3] = surface.to_input_units(world[:, :3, 3])  # the proxy shares the frame
    names = tuple(naming.unique_identifiers([markers.names[j] for j in order]))
    report = RigReport(mesh=mesh.name)
    if carried is not None:  # every input point from the proxy's closest point
        indices, values = interpolated_weights(skin_surface.triangles, *carried, skin.indices,
                                               skin.weights, len(order),
                                               max_influences=skin.indices.shape[1])
        per_point = SkinWeights(new_index[indices], values)
    else:
        per_point = SkinWeights(new_index[skin.indices[surface.point_vertex]],
                                skin.weights[surface.point_vertex])
    report.joints = [
        {"name": names[i], "marker": markers.names[j],
         "parent": names[parents[i]] if parents[i] >= 0 else None,
         "position": world[i, :3, 3].tolist(), "placement": placement.methods[j],
         "source": markers.sources[j], "confidence": round(float(markers.confidence[j]), 3)}
        for i, j in enumerate(order)]
    return MeshRig(Skeleton(names, parents, world), tuple(markers.names[j] for j in order),
                   per_point, report, skin_surface, SkinWeights(new_index[skin.indices], skin.weights),
                   markers)


#: The rig's stages, in order (see the module docstring).
RIG_STAGES = (
    Stage("intake", intake, ("mesh",)),
    Stage("proxy", proxy, ("intake", "up"), reports_progress=True),
    Stage("markers", complete_markers, ("mesh", "proxy", "given", "up"),
          option_fields=("propose", "front"), concurrent=True),
    Stage("roles", marker_roles, ("markers",), concurrent=True),
    Stage("contract", contract, ("proxy",), option_fields=("contraction",), cached=True,
          reports_progress=True),
    Stage("place", place, ("intake", "proxy", "contract", "markers", "roles", "up"),
          option_fields=("neighbours", "spine")),
    Stage("tree", tree, ("mesh", "proxy", "contract", "place", "markers", "roles")),
    Stage("frames", frames, ("place", "tree")),
    Stage("heat", heat, ("proxy",), option_fields=("weights",), concurrent=True),
    Stage("weights", weights, ("proxy", "contract", "tree", "frames", "heat"),
          option_fields=("weights", "max_influences"), reports_progress=True),
    Stage("carry", carry, ("mesh", "proxy"), concurrent=True, reports_progress=True),
    Stage("skeleton", skeleton, ("mesh", "markers", "intake", "proxy", "place", "tree", "frames",
                                 "weights", "carry"), reports_progress=True),
)


def rig_mesh(mesh, markers, *, up=(0.0, 1.0, 0.0), options=None, progress=None,
             stages=RIG_STAGES, beside=None):
    """Build a skeleton inside a mesh from surface markers and bind the mesh to it.

    Parameters
    ----------
    mesh : PolygonMesh
        Points in the space the markers are given in (world space, input units).
    markers : Markers
        The person's markers (possibly none: see :attr:`RigOptions.propose`).
    up : (3,) array_like
        The asset's up direction.
    options : RigOptions, optional
    progress : callable(done, total, message), optional
    stages : sequence of Stage
        Default :data:`RIG_STAGES`; the last one must return a :class:`MeshRig`.
    beside : bool, optional
        Run the ``concurrent`` stages (markers, roles, heat) in a forked child beside the
        contraction (see :func:`~kinskel_usd.pipeline.runner.run_stages`); by default
        where this process may fork and has two cores.

    Returns
    -------
    MeshRig
        Its report holds the joints, the contraction figures, the time of every stage, the
        cache use and the warnings.

    Raises
    ------
    BadInputError
        Too few markers, a mesh that cannot be used, or (proposing markers) a mesh that
        is not a standing humanoid.
    """
    options = options or RigOptions()
    if not isinstance(mesh, PolygonMesh) or not isinstance(markers, Markers):
        raise TypeError("rig_mesh takes a PolygonMesh and Markers")
    inputs = {"mesh": mesh, "given": markers, "up": np.asarray(up, dtype=np.float64)}
    cache = StageCache(options.cache_dir) if options.use_cache else None
    with recorded_warnings() as caught:
        if beside is None:
            beside = fork_is_safe() and usable_cores() >= 2
        run = run_stages(stages, inputs, options=options, progress=progress, cache=cache,
                         beside=beside)
        result = run[stages[-1].name]
        contracted = run.results.get("contract")
        if contracted is not None and not contracted.contracted:
            warnings.warn(f"{mesh.name}: the mesh contracted only to area ratio "
                          f"{contracted.area_ratio:.3g} ({contracted.stop_reason}); joints in "
                          "limbs may sit off-centre")
    report = result.report
    if contracted is not None:
        report.contraction = contracted.summary()
        report.cache = run.cache("contract")
    report.timings = run.timings
    report.warnings = caught
    if run.worker_memory_mib is not None:  # beyond what it shares with this process
        report.memory_mib = {"stage_worker": run.worker_memory_mib}
    return result
