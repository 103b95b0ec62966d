"""Skin weights and linear-blend skinning."""
from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from ..skeleton_tree import children_lists
from .bone_heat import points_along, top_influences
from .closest import CHUNK, SurfaceIndex
from .rays import RayCaster, encloses_any
from .surface import closed_parts, main_label, mesh_parts


def _point_segment_distance(points, a, b):
    ab = b - a
    t = np.clip(((points - a) @ ab) / max(ab @ ab, 1e-300), 0.0, 1.0)
    return np.linalg.norm(points - (a + np.outer(t, ab)), axis=1)


def rigid_weights(contracted, labels, frames, parents, *, leaf_length):
    """Every vertex follows one bone: the nearest, on the contracted mesh, of those at its joint.

    A bone is the segment from a joint to one of its children, driven by that joint; a leaf
    joint drives a segment of ``leaf_length`` along its +Y. A vertex in joint j's cluster
    chooses among j's bones and the bone from j's parent to j, so it can never jump to
    another limb.

    Parameters
    ----------
    contracted : (v, 3) float64 ndarray
    labels : (v,) int64 ndarray
        Joint cluster of each vertex.
    frames : (k, 4, 4) float64 ndarray
        Joint-to-world matrices (positions and +Y).
    parents : (k,) int64 ndarray
    leaf_length : float
        Length of the segment a leaf drives.

    Returns
    -------
    (v,) int64 ndarray
        The driving joint of every vertex.
    """
    positions = frames[:, :3, 3]
    k = len(parents)
    bones = []  # (driver, child or -1, start, end)
    for j, kids in enumerate(children_lists(parents)):
        for c in kids:
            bones.append((j, c, positions[j], positions[c]))
        if not kids:
            bones.append((j, -1, positions[j], positions[j] + frames[j, :3, 1] * leaf_length))
    driver = np.array([b[0] for b in bones])
    near = {j: [i for i, b in enumerate(bones) if j in (b[0], b[1])] for j in range(k)}
    result = np.empty(len(contracted), dtype=np.int64)
    for j in range(k):
        members = np.flatnonzero(labels == j)
        if len(members) == 0:
            continue
        candidates = near[j]
        d = np.stack([_point_segment_distance(contracted[members], bones[i][2], bones[i][3])
                      for i in candidates], axis=1)
        result[members] = driver[np.array(candidates)][np.argmin(d, axis=1)]
    return result


def linear_blend_skinning(points, bind_transforms, pose_transforms, indices, weights):
    """Skinned points ``sum_k w_k M_k B_k^-1 p``.

    Parameters
    ----------
    points : (n, 3) float64 ndarray
        Points in the skeleton's space at bind time.
    bind_transforms, pose_transforms : (j, 4, 4) float64 ndarrays
        Joint-to-world matrices at bind time and in the pose.
    indices, weights : (n, k) ndarrays

    Returns
    -------
    (n, 3) float64 ndarray
    """
    skin = pose_transforms @ np.linalg.inv(bind_transforms)
    homogeneous = np.concatenate([points, np.ones((len(points), 1))], axis=1)
    out = np.zeros_like(points)
    for slot in range(indices.shape[1]):
        moved = np.einsum("nij,nj->ni", skin[indices[:, slot]], homogeneous)[:, :3]
        out += weights[:, slot:slot + 1] * moved
    return out


def carried_weights(vertices, triangles, indices, weights, points, joint_count, *,
                    max_influences=4, within=0.0, progress=None):
    """Weights for other points (clothes, eyes, hair cards, the full mesh of a proxy) from
    the closest point of a skinned surface: the surface's weights there, interpolated
    across its triangle.

    Parameters
    ----------
    vertices : (v, 3) float64 ndarray
    triangles : (t, 3) int64 ndarray
    indices, weights : (v, s) ndarrays
        The surface's influences.
    points : (n, 3) float64 ndarray
        In the surface's space and units.
    joint_count : int
    max_influences : int
    within : float
        For points on the surface (a finer mesh of it): a surface point this near is
        taken (see :func:`~kinskel_usd.geometry.closest.closest_points`).
    progress : callable(done, total), optional
        Called as the points are done, a batch at a time.

    Returns
    -------
    indices, weights : (n, max_influences) ndarrays
        Sorted by decreasing weight, rows summing to 1.
    """
    triangle, barycentric = closest_on_surface(vertices, triangles, points, within=within,
                                               progress=progress)
    return interpolated_weights(triangles, triangle, barycentric, indices, weights, joint_count,
                                max_influences=max_influences)


def closest_on_surface(vertices, triangles, points, *, within=0.0, progress=None):
    """``(triangle, barycentric)`` of each point's closest point on the surface (see
    :func:`~kinskel_usd.geometry.closest.closest_points`), a batch of points at a time on
    the machine's cores."""
    surface = SurfaceIndex(vertices, triangles)
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    parts = _batches(lambda start: surface.closest(points[start:start + CHUNK], within=within)[:2],
                     len(points), progress)
    return (np.concatenate([p[0] for p in parts]).astype(np.int64),
            np.concatenate([p[1] for p in parts]).reshape(-1, 3))


def interpolated_weights(triangles, triangle, barycentric, indices, weights, joint_count, *,
                         max_influences=4):
    """The surface's influences at points given by a ``triangle`` and ``barycentric``
    coordinates in it (as :func:`closest_on_surface` gives them), ``max_influences`` per
    point."""
    parts = _batches(lambda start: _interpolated(triangles[triangle[start:start + CHUNK]],
                                                 barycentric[start:start + CHUNK], indices,
                                                 weights, joint_count, max_influences),
                     len(triangle), None)
    return np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])


def _batches(work, count, progress):
    """``work(start)`` for every ``CHUNK`` of ``count`` points, in order.

    A batch at a time, so that the (points, joints) table stays small (a million points by
    19 joints at once took twice as long), on the machine's cores: numpy and scipy let go
    of the interpreter in the heavy loops (856k points: 2.04 s alone, 1.49 s on 2 cores,
    the same weights)."""
    starts = range(0, max(count, 1), CHUNK)
    workers = min(len(starts), os.cpu_count() or 1)
    parts = []
    with ThreadPoolExecutor(max_workers=workers) as pool:
        for start, part in zip(starts, pool.map(work, starts)):
            parts.append(part)
            if progress:
                progress(min(start + CHUNK, count), count)
    return parts


def _interpolated(corners, barycentric, indices, weights, joint_count, max_influences):
    """The top influences of each point of triangles ``corners`` at ``barycentric``."""
    slots = indices.shape[1]
    rows = np.repeat(np.arange(len(corners))[:, None], slots, axis=1)
    cells = np.concatenate([(rows * joint_count + indices[corners[:, c]]).ravel() for c in range(3)])
    values = np.concatenate([(barycentric[:, c:c + 1] * weights[corners[:, c]]).ravel()
                             for c in range(3)])
    dense = np.bincount(cells, weights=values, minlength=len(corners) * joint_count)
    return top_influences(dense.reshape(len(corners), joint_count), max_influences)


#: A part spans a joint inside it when at least this fraction of it lies on either side of
#: the joint along the bone (a joint placed just inside a segment's end does not count).
SPAN_SHARE = 0.1


def _spans(points, frame, rays):
    """Whether a part (``points``, its ``rays``) holds the joint of ``frame`` well inside:
    odd crossings on two of three rays from it, and ``SPAN_SHARE`` of the part each side."""
    joint = frame[:3, 3]
    if not rays.encloses(joint):
        return False
    below = float(np.mean((points - joint) @ frame[:3, 1] < 0))
    return min(below, 1.0 - below) >= SPAN_SHARE


def _wraps(frame, rays):
    """Whether a part (its ``rays``) is wrapped around the joint of ``frame``: met by the
    rays from it across the bone, both ways along its X and its Z (a jacket given a
    thickness around the spine, whose two sheets a ray crosses an even number of times)."""
    joint = frame[:3, 3]
    return all(len(rays.crossings(joint, sign * frame[:3, axis])[0])
               for axis in (0, 2) for sign in (1.0, -1.0))


def _holds_a_bone(vertices, triangles, bones, joint):
    """Whether a bone ``joint`` drives runs through the part of ``triangles``."""
    driven = bones.drivers == joint
    return encloses_any(vertices, triangles, points_along(bones.starts[driven],
                                                          bones.ends[driven]))


def _largest_holds(vertices, triangles, parts, indices, weights, joint_count):
    """The largest part as the body holding the others, where it holds
    :data:`~kinskel_usd.geometry.surface.MAIN_BODY` of the area; else None (a robot's
    plates, a mannequin's segments are all the body)."""
    largest = main_label(vertices, triangles, parts)
    if largest < 0:
        return None
    from .props import HoldingBody  # here: only characters with props need it

    members = np.flatnonzero(parts == largest)
    return HoldingBody(vertices[members], indices[members], weights[members], joint_count,
                       members)


def parts_follow_one_bone(vertices, triangles, indices, weights, frames, *, apart=False,
                          body=None, holding=False, bones=None):
    """Rigid parts move whole: every separate part of the mesh that holds no joint (a
    mannequin's forearm, a robot's shin plate, an eye) takes the one joint that weighs most
    over it; a part that spans a joint (a torso holding the spine, a sleeve over the elbow:
    see :func:`_spans`) keeps its smooth weights.

    Parameters
    ----------
    vertices : (v, 3) float64 ndarray
    triangles : (t, 3) int64 ndarray
    indices, weights : (v, m) ndarrays
        Skin weights per vertex.
    frames : (k, 4, 4) float64 ndarray
        Joint-to-world matrices, +Y along the bone.
    apart : bool
        The mesh lies apart from the body (another mesh of the character): one part is a
        part too, not the whole body.
    body : HoldingBody, optional
        The body that holds the parts (:mod:`~kinskel_usd.geometry.props`): each closed part
        but the body's own that does not lie along the skin then follows the joint that
        holds it, where the body comes nearest it (a staff by the hand, not its ends' toe
        and head). With ``apart`` (another mesh's parts, whose weights are the skin's
        beneath them), those along the skin (an eye), open ones (a hair card, a garment's
        panel) and ones wrapped around a joint (a thick jacket) keep their blend.
    holding : bool
        The mesh's largest part, where it holds :data:`~kinskel_usd.geometry.surface.MAIN_BODY`
        of its area (a character modelled with its staff), is the ``body``.
    bones : Bones, optional
        With a body: a part that a bone of its heaviest joint runs through is a piece of
        the body (a head modelled apart from the neck), which that joint moves, not a prop.

    Returns
    -------
    indices, weights : (v, m) ndarrays
        Copies; one part's rows are ``[j, j, …]`` and ``[1, 0, …]``.
    """
    joints = frames[:, :3, 3]
    parts = mesh_parts(vertices, triangles)
    count = int(parts.max()) + 1 if len(parts) else 0
    if count < (1 if apart else 2):
        return indices, weights
    # per part at once (hair cards come in thousands): bounds, and each joint's weight
    order = np.argsort(parts, kind="stable")
    starts = np.searchsorted(parts[order], np.arange(count))
    lo = np.minimum.reduceat(vertices[order], starts, axis=0)
    hi = np.maximum.reduceat(vertices[order], starts, axis=0)
    totals = np.bincount((parts[:, None] * len(joints) + indices).ravel(), weights.ravel(),
                         minlength=count * len(joints)).reshape(count, len(joints))
    follow = np.argmax(totals, axis=1)
    holds = ((joints[None] >= lo[:, None]) & (joints[None] <= hi[:, None])).all(axis=2)
    rigid = np.ones(count, dtype=bool)
    wraps = np.zeros(count, dtype=bool)
    triangle_part = parts[triangles[:, 0]]
    for part in np.flatnonzero(holds.any(axis=1)):
        rays = RayCaster(vertices, triangles[triangle_part == part])
        members = vertices[parts == part]
        inside = np.flatnonzero(holds[part])
        rigid[part] = not any(_spans(members, frames[j], rays) for j in inside)
        wraps[part] = any(_wraps(frames[j], rays) for j in inside)
    if holding and body is None:
        body = _largest_holds(vertices, triangles, parts, indices, weights, len(joints))
    if body is not None:
        own = parts[body.members[0]] if body.members is not None else -1
        closed = closed_parts(triangles, parts)
        if apart:  # an open sheet of another mesh (a hair card, a garment's panel) blends,
            rigid &= closed & ~wraps  # and so does one around a joint (a thick jacket)
        props = np.flatnonzero(rigid & closed & ~wraps & (np.arange(count) != own))
        if bones is not None and len(props):
            pieces = [part for part in props if _holds_a_bone(
                vertices, triangles[triangle_part == part], bones, follow[part])]
            props = np.setdiff1d(props, pieces)
        if len(props):
            held = body.holders(vertices, triangles, parts, props)
            if apart:  # lying along the skin, it blends as the skin beneath does
                rigid[props[held < 0]] = False
            follow[props[held >= 0]] = held[held >= 0]
    follows = rigid[parts]
    indices, weights = indices.copy(), weights.copy()
    indices[follows] = follow[parts[follows], None]
    weights[follows] = 0.0
    weights[follows, 0] = 1.0
    return indices, weights
