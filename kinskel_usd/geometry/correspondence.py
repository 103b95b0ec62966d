"""From surface markers to joint positions inside the body.

A marker is a point a person clicked on the surface, looking at the body from the front
(or, for a marker on a flank, from that side). The joint lies behind it, on the viewing
line. Where along that line is decided in one of two ways:

- ``"contracted"`` (limbs): the nearest neighbours of the marker on the mesh are followed
  to their places on the contracted mesh, the thin curve skeleton; the joint is where the
  viewing line passes closest to that curve. At a bent elbow, knee, wrist or ankle this is
  the bend itself, and at a toe it is the tip of the contracted branch.
- ``"cross-section"`` (thick regions): in the pelvis, trunk, neck, head and the roots of
  the limbs the contracted vertices collapse onto the pelvis or the clavicles rather than
  onto the joint, so the joint is the middle of the body's cross-section along the viewing
  line. A joint is taken as thick when its role says so (:data:`kinskel_usd.roles.THICK_ROLES`)
  or when the contracted curve does not pass under the marker at all.

Feet and toes seen head-on, and joints in the gap between two separate parts, are then
moved (:mod:`kinskel_usd.geometry.feet`, :mod:`kinskel_usd.geometry.part_joints`).
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from ..roles import LEFT, RIGHT
from .curve_crossing import ACROSS_CURVE, ALONG_CURVE, curve_depth, tip_depth, toe_tip_share
from .feet import ankle_under_the_shin, ball_of_the_foot, has_heel, one_side_pairs
from .part_joints import across_the_gap, along_the_bone, segment_roots
from .rays import RayCaster, SurfacePatches
from .surface import enclosed_volume, main_label, mesh_parts, vertex_normals

#: A marker whose surface normal is within acos(0.8) = 37 degrees of the left-right axis,
#: and whose front-back line through the body is shorter than half the line along its
#: normal (the front line only grazes it), was clicked from that side; any other marker
#: from the front (or back).
FACING_SIDE = 0.8
SIDE_CHORD = 0.5
#: Where trunk joints sit between the front (0) and the back (1) of the body, by the rig's
#: convention (other thick joints: the middle), when the facing is known. Measured: every
#: source's rig but MakeHuman's centres them (0.42-0.58); MakeHuman's spine is the real
#: one, in the back (Spine 0.72-0.79, Spine1 0.65-0.88, Neck 0.69-0.74).
TRUNK_DEPTHS = {"middle": {}, "back": {"pelvis": 0.55, "spine": 0.65, "neck": 0.6, "head": 0.6}}
#: On a proxy, a viewing line's ends through the body are looked for on the full surface
#: within this many of the proxy's mean edge lengths (decimation moves the surface by less).
ON_THE_FULL_SURFACE = 2.0
#: The surface normal at a marker is that of its few nearest vertices.
NORMAL_NEIGHBOURS = 4
#: A marker farther than this from the surface (fraction of the bounding-box diagonal) warns.
FAR_FROM_SURFACE = 0.02
#: A marker inside the body deeper than this fraction of the mesh's size was put where the
#: joint is (a locator from another rig, a joint typed in), not clicked on the skin.
INSIDE_DEPTH = 0.005


@dataclass(frozen=True)
class BodyAxes:
    """Unit vectors of the body: ``up``, ``front`` (facing direction), ``left``.

    ``facing_known`` says whether the markers told which way is front; if not, ``front``
    is only the front-back axis, with an arbitrary sign.
    """

    up: np.ndarray
    front: np.ndarray
    left: np.ndarray
    facing_known: bool = True


@dataclass(frozen=True)
class JointPlacement:
    """Where :func:`place_joints` put each joint and how.

    Attributes
    ----------
    positions : (k, 3) float64 ndarray
    methods : tuple of str
        Per joint: ``"contracted"``, ``"contracted-tip"``, ``"cross-section"``,
        ``"under-shin"``, ``"gap"`` (the middle of a gap between two parts) or ``"inside"``
        (a marker put inside the body, taken as the joint).
    seeds : list of (s,) int64 ndarrays
        The mesh vertices among each marker's k nearest that are nearer to it than to any
        other marker (at least the nearest one).
    axes : BodyAxes
    """

    positions: np.ndarray
    methods: tuple
    seeds: list
    axes: BodyAxes


def body_axes(vertices, up, roles=None, positions=None):
    """The body's up, front and left directions.

    The front-back axis is the horizontal direction in which the body is thinnest (a
    standing human is wider than deep, arms or not); it points to the front when left and
    right markers tell which way that is, else along the feet (toes ahead of ankles).

    Parameters
    ----------
    vertices : (v, 3) float64 ndarray
    up : (3,) float64 ndarray
    roles : JointRoles, optional
        Role and side of each marker.
    positions : (k, 3) float64 ndarray, optional
        Marker positions.
    """
    up = np.asarray(up, dtype=np.float64)
    up = up / np.linalg.norm(up)
    centred = vertices - vertices.mean(axis=0)
    flat = centred - np.outer(centred @ up, up)
    _, axes = np.linalg.eigh(flat.T @ flat)
    horizontal = [axes[:, i] for i in range(3) if abs(axes[:, i] @ up) < 0.5]
    front = min(horizontal, key=lambda axis: float(np.var(centred @ axis)))
    front = front - (front @ up) * up
    front /= np.linalg.norm(front)
    sign = 0.0
    if positions is not None and roles is not None and len(roles):
        lefts, rights = positions[roles.sides == LEFT], positions[roles.sides == RIGHT]
        if len(lefts) and len(rights):
            sign = float(np.cross(lefts.mean(axis=0) - rights.mean(axis=0), up) @ front)
        if sign == 0.0:
            toes, feet = positions[roles.having("toe")], positions[roles.having("foot")]
            if len(toes) and len(feet):
                sign = float((toes.mean(axis=0) - feet.mean(axis=0)) @ front)
    if sign < 0:
        front = -front
    return BodyAxes(up, front, np.cross(up, front), sign != 0.0)


def _inside_spans(point, direction, rays, reach, outward):
    """The stretches of the line ``point + s * direction`` inside the surface, as
    ``(start, end)`` pairs of ``s`` in ascending order (see :meth:`RayCaster.spans`)."""
    return [(start - reach, end - reach)
            for start, end in rays.spans(point - direction * reach, direction, outward=outward)]


def _surface_gap(point, direction, rays, reach):
    """Distance from ``point`` to the nearest place its line crosses the surface."""
    hits, _ = rays.crossings(point - direction * reach, direction)
    return float(np.abs(hits - reach).min()) if len(hits) else np.inf


def _cross_section(point, direction, rays, reach, outward, *, widest=False):
    """A stretch of the line through ``point`` inside the body.

    The stretch that starts nearest ``point``, or with ``widest`` the longest one (the
    neck, not the chin in front of it). Returns ``(entry, length)``: the entry point on the
    surface and the length inside, or ``(point, 0.0)`` when the line misses the body.
    """
    spans = _inside_spans(point, direction, rays, reach, outward)
    if not spans:
        return point, 0.0
    if widest:
        start, end = max(spans, key=lambda span: span[1] - span[0])
    else:
        start, end = min(spans, key=lambda span: abs(span[0]))
    return point + direction * start, float(end - start)


def place_joints(vertices, triangles, contracted, markers, roles, *, up, neighbours=16,
                 names=None, trunk_depth=None, full_surface=None, from_front=None, worn=None):
    """Joint positions inside the body from markers on its surface.

    Parameters
    ----------
    vertices : (v, 3) float64 ndarray
        The rest surface, in any units (normalised ones keep the numbers tame).
    triangles : (t, 3) int64 ndarray
    contracted : (v, 3) float64 ndarray
        The same vertices after :func:`~kinskel_usd.geometry.contraction.contract`.
    markers : (k, 3) float64 ndarray
        Marker positions, same units.
    roles : JointRoles
        Role and side of each marker's joint.
    up : (3,) float64 ndarray
        The up direction of the asset.
    neighbours : int
        How many mesh vertices nearest a marker stand for it, clamped to [8, 30].
    names : sequence of str, optional
        What to call each marker in warnings (default its index).
    trunk_depth : dict of str to float, optional
        Role -> where joints of that role sit between the front (0) and the back (1) of
        the body, for thick joints (one of :data:`TRUNK_DEPTHS`); default the middle.
    full_surface : ((n, 3) ndarray, (m, 3) ndarray), optional
        The full mesh, when ``vertices`` and ``triangles`` are a simplified proxy of it (same
        frame): each viewing line's ends through the body are then taken on it.
    from_front : (k,) bool ndarray, optional
        Markers known to be seen along the front-back line (proposals are marked so),
        whatever their surface's normal says.
    worn : (k,) bool ndarray, optional
        Markers clicked on a layer worn over the body (its clothes): their distance from the
        body's surface is the layer's, not a misplaced click, and is not warned of.

    Returns
    -------
    JointPlacement
    """
    markers = np.asarray(markers, dtype=np.float64)
    k = min(int(np.clip(neighbours, 8, 30)), len(vertices))
    names = names if names is not None else [f"#{j}" for j in range(len(markers))]
    axes = body_axes(vertices, up, roles, markers)
    normals = vertex_normals(vertices, triangles)
    tree = cKDTree(vertices)
    distances, seeds = tree.query(markers, k=k)
    seeds, distances = np.atleast_2d(seeds), np.atleast_2d(distances)
    size = float(np.linalg.norm(np.ptp(vertices, axis=0)))
    reach = 2.0 * size
    outward = enclosed_volume(vertices, triangles) >= 0
    midplane = vertices.mean(axis=0)
    rays = RayCaster(vertices, triangles)
    part = mesh_parts(vertices, triangles)
    viewed = _viewed_surfaces(vertices, triangles, part, rays)
    if full_surface is not None:  # a proxy's surface lies within about an edge of the full one
        within = ON_THE_FULL_SURFACE * float(np.linalg.norm(
            vertices[triangles[:, 1]] - vertices[triangles[:, 0]], axis=1).mean())
        patches = SurfacePatches(*full_surface, cell=within)
    positions, methods, lines, chords, toe_tips = [], [], [], [], {}
    thick_joints = roles.thick
    for j, (name, point) in enumerate(zip(names, markers)):
        role, thick = roles.roles[j], bool(thick_joints[j])
        normal = normals[seeds[j][:NORMAL_NEIGHBOURS]].sum(axis=0)
        normal = normal / max(np.linalg.norm(normal), 1e-300)
        if from_front is not None and from_front[j]:
            normal = axes.front  # a normal facing the front: the front-back line
        seen = viewed(seeds[j][0])
        direction, entry, length, front_chord = _viewing_line(point, normal, axes, seen, reach,
                                                              outward, midplane, widest=thick)
        if full_surface is not None and length > 0:
            entry, length = patches.chord(entry, direction, length, within, outward=outward)
        lines.append((entry, direction, length))
        chords.append(front_chord)
        knn_centre = contracted[seeds[j]].mean(axis=0)
        off_surface = _surface_gap(point, direction, seen, reach) if length > 0 else distances[j, 0]
        if off_surface > INSIDE_DEPTH * size and length > 0 and any(
                a < reach < b for a, b in seen.spans(point - direction * reach, direction,
                                                     outward=outward)):
            positions.append(point)  # where the joint is, not where the skin is
            methods.append("inside")
            continue
        if off_surface > FAR_FROM_SURFACE * size and not (worn is not None and worn[j]):
            warnings.warn(f"marker {name!r} is {off_surface / size:.3g} of the mesh's size away "
                          "from the surface; its joint may be misplaced", stacklevel=2)
        if length == 0:  # the line misses the body (open mesh, marker off the surface)
            positions.append(knn_centre)
            methods.append("contracted")
            continue
        if not thick:
            radius = max(length, distances[j, -1])
            local = np.union1d(tree.query_ball_point(entry, radius), seeds[j])
            depth = curve_depth(entry, direction, length, contracted[local], knn_centre,
                                runs_along=np.inf if role == "toe" else ALONG_CURVE)
            if depth is not None:
                positions.append(entry + direction * depth[0])
                methods.append(depth[1])
                share = toe_tip_share(depth[2]) if role == "toe" and depth[2] is not None else 0.0
                if share > 0:  # the tip's part, taken to the ball of the foot below
                    tip = entry + direction * tip_depth(entry, direction, length, knn_centre)
                    toe_tips[j], methods[-1] = (share, tip), "contracted-tip"
                continue
        fraction = (trunk_depth or {}).get(role, 0.5) if axes.facing_known else 0.5
        if direction @ axes.front > 0:  # clicked on the back
            fraction = 1.0 - fraction
        positions.append(entry + direction * (fraction * length))
        methods.append("cross-section")
    positions = np.array(positions)
    for foot, shin in one_side_pairs(roles, "foot", "shin"):
        if methods[foot] == "inside" or (
                methods[foot] != "contracted-tip" and part[seeds[foot][0]] == part[seeds[shin][0]]
                and has_heel(vertices, positions[foot], axes.up, axes.front)):
            continue  # the foot's own curve crosses the viewing line under the shin
        ankle = ankle_under_the_shin(contracted, positions[shin], lines[foot], axes.up,
                                     across=ACROSS_CURVE)
        if ankle is not None:
            positions[foot], methods[foot] = ankle, "under-shin"
    for j in range(len(markers)):
        if not thick_joints[j] and methods[j] not in ("under-shin", "inside") and lines[j][2] > 0:
            # the body's thickness from the front (a line along the normal at a part's
            # end runs along the limb; one grazing its rounded end is shorter than the
            # limb is thick)
            middle = across_the_gap(vertices, contracted, part, tree, seeds[j][0], positions[j],
                                    max(chords[j], 2 * distances[j, -1]), markers[j])
            if middle is not None:
                positions[j], methods[j] = middle, "gap"
    for j, child in segment_roots(roles):
        if methods[j] == "inside":
            continue
        root = along_the_bone(vertices, triangles, contracted, part, markers[j],
                              positions[child], outward=outward)
        if root is not None:
            positions[j], methods[j] = root, "gap"
    for toe, foot in one_side_pairs(roles, "toe", "foot"):
        if methods[toe] == "contracted-tip":
            share, tip = toe_tips[toe]
            ball = ball_of_the_foot(lines[toe], positions[foot], tip)
            positions[toe] = (1.0 - share) * positions[toe] + share * ball
            methods[toe] = "ball-of-foot"
    for toe, (share, tip) in toe_tips.items():
        if methods[toe] == "contracted-tip":  # no foot to take the ball from: the tip
            positions[toe] = (1.0 - share) * positions[toe] + share * tip
    # a vertex seeds only the marker it is nearest to, so that seeds never overlap on
    # coarse meshes; each marker keeps at least its nearest vertex
    nearest_marker = cKDTree(markers).query(vertices[seeds.ravel()])[1].reshape(seeds.shape)
    own = [seeds[j][(nearest_marker[j] == j) | (np.arange(k) == 0)] for j in range(len(markers))]
    return JointPlacement(positions, tuple(methods), own, axes)


def _viewed_surfaces(vertices, triangles, parts, rays):
    """``seen(vertex)``: the rays a marker's viewing line is cast against, given the vertex
    it lies nearest: the body's main part and that vertex's own part (of ``parts``), where
    one part holds most of the surface (:func:`~kinskel_usd.geometry.surface.main_label`),
    so that a prop (a backpack behind the shoulders) is no stretch of the body; else the
    whole surface (``rays``)."""
    main = main_label(vertices, triangles, parts)
    if main < 0:
        return lambda vertex: rays
    triangle_part = parts[triangles[:, 0]]
    cast = {}

    def seen(vertex):
        part = int(parts[vertex])
        if part not in cast:
            cast[part] = RayCaster(vertices, triangles[(triangle_part == main)
                                                       | (triangle_part == part)])
        return cast[part]
    return seen


def _viewing_line(point, normal, axes, rays, reach, outward, midplane, *, widest):
    """The line a marker was clicked along: the body's front-back axis, unless the marker
    sits on a flank (see ``FACING_SIDE``) or that line misses the body, then the surface
    normal, as far as the body's ``midplane`` (a point on it) when it crosses it.

    Returns ``(direction into the body, entry point, length inside, length inside along
    the front-back line)``.
    """
    facing = -axes.front if axes.front @ normal > 0 else axes.front
    entry, length = _cross_section(point, facing, rays, reach, outward, widest=widest)
    if abs(axes.left @ normal) < FACING_SIDE and length > 0:
        return facing, entry, length, length
    # along the normal only the stretch the marker is on: the widest one may be another
    # part (the trunk beside a hip)
    side_entry, side_length = _cross_section(point, -normal, rays, reach, outward)
    if length >= SIDE_CHORD * side_length and length > 0:
        return facing, entry, length, length
    # a flank of the trunk (a shoulder's or a hip's outside): the joint lies on the
    # marker's side of the midplane, so the line stops there, not at the other flank
    inward = float(normal @ axes.left)
    beyond = float((side_entry - midplane) @ axes.left)
    if inward * beyond > 0 and side_length > abs(beyond / inward):
        side_length = abs(beyond / inward)
    return -normal, side_entry, side_length, length
