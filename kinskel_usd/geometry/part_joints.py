"""Joints between separate parts: a mannequin's or a robot's segments, a shoe on a foot.

Where a body is made of separate closed parts, a joint sits between the facing ends of the
two parts it links, in the gap between them. The contracted curve of one part stops short
of that place (a part's curve ends about its radius inside its rounded end), and the
middle of a cross-section there is the middle of whichever part the viewing line grazes,
so both limb rules of :mod:`kinskel_usd.geometry.correspondence` miss it by about a gap's
width. Where the two parts pass into each other instead (a socket: a hip ball in the
pelvis, a robot's plates), the joint is inside them and those rules keep it.

- :func:`across_the_gap`: a limb joint at the end of its marker's part (an elbow, a knee):
  the middle of the closest pair of vertices of that part and the next one.
- :func:`along_the_bone`: a joint at the root of a segment (a shoulder, a hip, the neck),
  whose marker lies on the trunk beside the gap: the place where the child segment's axis
  leaves that segment and meets the next part.
"""
from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from .rays import RayCaster

#: Two parts a gap of between these shares of the body's thickness apart at a joint are
#: the two sides of a gap the joint sits in (see :func:`across_the_gap`). Measured: the
#: generated mannequin's 2 cm gaps are 0.35-0.64 of its limbs' thickness seen from the
#: front, its 3 cm gaps up to 0.7; RobotExpressive's forearm plates, whose elbow lies
#: inside the forearm part, 0.09 apart.
GAP_SHARES = (0.2, 1.0)
#: A gap runs along the limb when it is within acos(0.9) = 26 degrees of the part's
#: contracted curve there.
ALONG_THE_LIMB = 0.9
#: The joint at the root of a segment, and the next joint down the limb it starts: the bone
#: whose segment :func:`along_the_bone` follows.
SEGMENT_BONES = {"neck": "head", "clavicle": "upper_arm", "upper_arm": "forearm",
                 "thigh": "shin"}
#: :func:`along_the_bone` takes a gap up to this share of the bone's length, and a segment
#: whose contracted curve runs at most LONGEST_SEGMENT bones along it (the mannequin's head
#: 2.1 times its neck-to-head bone; a whole body 3.5-20 times any of its bones).
LONGEST_GAP = 0.35
LONGEST_SEGMENT = 3.0


def segment_roots(roles):
    """``(joint, child)`` pairs: each joint whose role starts a segment (``SEGMENT_BONES``)
    and the one joint of the next role on its side (the neck's head in the middle)."""
    for joint, role in enumerate(roles.roles):
        if role in SEGMENT_BONES:
            children = np.flatnonzero(roles.having(SEGMENT_BONES[role])
                                      & (roles.sides == roles.sides[joint]))
            if len(children) == 1:
                yield joint, int(children[0])


def across_the_gap(vertices, contracted, part, tree, seed, joint, reach, marker=None):
    """The middle of the gap between two separate parts where a joint sits at the end of
    one of them (a mannequin's knee between thigh and shin), or None.

    The marker's part (that of vertex ``seed``) and the nearest other part must both come
    within ``reach`` (the body's thickness along the viewing line) of the joint without
    touching, a gap of ``GAP_SHARES`` of ``reach`` between them (a narrower one is a socket
    the joint turns in, inside one part), and the gap must run along the limb (within
    acos(``ALONG_THE_LIMB``) of the part's contracted curve there): the joint goes to the
    middle of the closest pair of their vertices. Parts that touch or pass into each other,
    or a plate beside the limb (a robot's knee cap), keep the joint where it is.
    ``tree`` is a KD-tree of ``vertices``; ``part`` their part numbers. With ``marker``,
    the vertices within ``reach`` of the marker count too (a joint placed along a line
    that ran into one of the parts' ends lies deep in it, away from the gap).
    """
    near = np.asarray(tree.query_ball_point(joint, reach), dtype=np.int64)
    if marker is not None:  # the joint may have been placed deep in one of the two parts
        near = np.union1d(near, tree.query_ball_point(marker, reach)).astype(np.int64)
    own = near[part[near] == part[seed]]
    others = near[part[near] != part[seed]]
    if len(own) < 3 or not len(others):
        return None
    gaps, nearest = cKDTree(vertices[others]).query(vertices[own])
    closest = int(np.argmin(gaps))
    if not GAP_SHARES[0] * reach < gaps[closest] < GAP_SHARES[1] * reach:
        return None
    a, b = vertices[own[closest]], vertices[others[nearest[closest]]]
    curve = contracted[own] - contracted[own].mean(axis=0)
    along = np.linalg.svd(curve, full_matrices=False)[2][0]
    if abs(along @ (b - a)) < ALONG_THE_LIMB * np.linalg.norm(b - a):
        return None
    return (a + b) / 2


def along_the_bone(vertices, triangles, contracted, part, marker, child, *, outward=True):
    """Where the segment of the bone from a joint to its ``child`` joint begins, for a joint
    at the root of a separate part (the shoulder of a mannequin's upper arm), or None.

    The bone runs from the ``marker`` clicked for the joint to the child. Its segment is the
    part whose contracted vertices pass nearest the bone's middle, which must lie inside it
    (not a plate beside the limb), and which must not be the biggest part (the trunk, or
    the whole of a one-piece body) nor run along the bone for more than
    ``LONGEST_SEGMENT`` bones (a one-piece body inside bigger clothes). The segment's axis
    is the principal line of the contracted vertices of its half nearer the joint. Followed towards the joint, the axis
    leaves the segment at its near end; the joint lies beyond that end by half the
    clearance between it and the nearest other part (the middle of the gap between the two
    ends). None when that end passes into another part (a socket: the joint sits inside),
    no other part comes within ``LONGEST_GAP`` of the bone's length of it, or the place is
    farther from the marker than the segment is thick (a click at a joint between parts
    lands on one of the two ends). ``outward``: whether the triangles' normals point out of
    the body.
    """
    bone = child - marker
    length = float(np.linalg.norm(bone))
    if length == 0.0:
        return None
    middle = (marker + child) / 2
    segment = part[int(np.argmin(np.einsum("ij,ij->i", contracted - middle, contracted - middle)))]
    sizes = np.bincount(part)
    if sizes[segment] == sizes.max():
        return None
    mine = part == segment
    curve = contracted[mine]
    if np.ptp(curve @ (bone / length)) > LONGEST_SEGMENT * length:
        return None  # a whole body (clothes around it can be bigger parts), not a segment
    for _ in range(2):  # the whole segment's axis, then that of its half nearer the joint
        centre = curve.mean(axis=0)
        axis = np.linalg.svd(curve - centre, full_matrices=False)[2][0]
        axis = -axis if axis @ bone > 0 else axis  # from the segment towards the joint
        along = (curve - centre) @ axis
        curve = curve[along >= np.median(along)]
    behind = float(((vertices[mine] - centre) @ axis).min()) - length  # past its far end
    origin = centre + axis * behind
    by_triangle = part[triangles[:, 0]]
    own = RayCaster(vertices, triangles[by_triangle == segment])
    spans = own.spans(origin, axis, outward=outward)
    if not spans or not _inside(own, middle, axis, outward):
        return None  # a plate beside the limb, not the limb's own segment
    leaves = spans[-1][1]
    end = origin + axis * leaves  # the segment's near end on the axis
    beside = RayCaster(vertices, triangles[by_triangle != segment]).spans(origin, axis,
                                                                           outward=outward)
    if any(a < leaves < b for a, b in beside):
        return None  # the end passes into another part: a socket, not a gap
    to_others = vertices[~mine] - end
    clearance = float(np.sqrt(np.einsum("ij,ij->i", to_others, to_others).min()))
    if clearance > LONGEST_GAP * length:
        return None
    place = end + axis * (clearance / 2)
    offsets = vertices[mine] - centre
    radius = float(np.median(np.linalg.norm(offsets - np.outer(offsets @ axis, axis), axis=1)))
    return place if np.linalg.norm(place - marker) <= 2 * radius + clearance else None


def _inside(rays, point, direction, outward):
    """Whether ``point`` lies inside the surface of ``rays``: a ray from far behind it
    (its parameter 1 at ``point``) enters and has not left there."""
    back = np.asarray(direction) * 1e3
    return any(a < 1.0 < b for a, b in rays.spans(point - back, back, outward=outward))
