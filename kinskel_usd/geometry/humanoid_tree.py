"""The kinematic tree of a humanoid: what the joints' roles say, checked by the geometry.

Where joints have known roles the humanoid topology is the tree, whatever touches what on
the mesh: pelvis → spine → … → neck → head up the middle, pelvis → thigh → shin → foot → toe
down each leg, top of the spine → clavicle → upper arm → forearm → hand along each arm.
Several joints with one role (``Spine``, ``Spine1``, ``Spine2``) are chained in order of
distance from where their chain starts; a role nobody marked is skipped (a foot hangs from
the thigh when no knee is marked). Joints without a role hang from the joint their cluster
touches nearest, never from a joint of the other side.

Only the geometry can tell whether the names were put on the right markers, so the named
tree is checked against it (:func:`named_link_gaps`), and every tree, however it was made,
is checked for what no rig does (:func:`tree_faults`): a left joint hanging from a right
one, a leg from the trunk above the pelvis or from an arm, an arm from a leg.
"""
from __future__ import annotations

import warnings

import numpy as np
from scipy.spatial import cKDTree

from ..roles import ARM, CENTRE, LEFT, LEG, RIGHT

#: The trunk, bottom to top.
TRUNK = ("pelvis", "spine", "neck", "head")
#: A named link whose two clusters are farther apart on the mesh than this fraction of the
#: bone's length disagrees with the geometry (parts meeting at a joint leave smaller gaps).
GAP_OVER_BONE = 0.5


def _chain(members, positions, anchor):
    """``members`` ordered by distance from ``anchor`` (a position), nearest first."""
    members = list(members)
    if anchor is None:
        return members
    return sorted(members, key=lambda j: float(np.linalg.norm(positions[j] - anchor)))


def named_parents(roles, positions, up):
    """The parents the roles give.

    Parameters
    ----------
    roles : JointRoles
    positions : (k, 3) float64 ndarray
    up : (3,) float64 ndarray

    Returns
    -------
    parents : (k,) int64 ndarray
        -1 for the root and for joints the roles do not place (unknown role, or a limb with
        no trunk joint to hang from).
    root : int or None
        The lowest pelvis joint, else the lowest trunk joint; None without trunk joints.
    """
    k = len(roles)
    parents = np.full(k, -1, dtype=np.int64)
    height = positions @ (np.asarray(up, float) / np.linalg.norm(up))
    trunk = []
    for role in TRUNK:
        members = [j for j in range(k) if roles.roles[j] == role and roles.sides[j] == CENTRE]
        if role == "pelvis":
            members.sort(key=lambda j: height[j])
        else:
            members = _chain(members, positions, positions[trunk[0]] if trunk else None)
        trunk += members
    for child, parent in zip(trunk[1:], trunk[:-1]):
        parents[child] = parent
    root = trunk[0] if trunk else None
    pelvis = [j for j in trunk if roles.roles[j] == "pelvis"]
    spine = [j for j in trunk if roles.roles[j] == "spine"]
    leg_anchor = pelvis[-1] if pelvis else root
    arm_anchor = spine[-1] if spine else leg_anchor
    for side in (LEFT, RIGHT):
        for chain_roles, anchor in ((LEG, leg_anchor), (ARM, arm_anchor)):
            previous = anchor
            for role in chain_roles:
                members = [j for j in range(k) if roles.roles[j] == role and roles.sides[j] == side]
                reference = positions[previous] if previous is not None else None
                for j in _chain(members, positions, reference):
                    if previous is not None:
                        parents[j] = previous
                    previous = j
    return parents, root


def attach_unplaced(parents, placed, positions, links, roles, names=None, midline=None):
    """Hang every joint not yet in the tree from the joint in it that its cluster touches
    nearest (Prim's algorithm from the placed joints), never across sides, and a joint on
    the midline whose role is unknown (a tail) from the trunk's.

    Joints whose clusters touch nothing in the tree (separate parts) take the nearest joint
    in it, with a warning naming both.

    Parameters
    ----------
    parents : (k,) int64 ndarray
    placed : (k,) bool ndarray
        Joints already in the tree (the root among them).
    positions : (k, 3) float64 ndarray
    links : (k, k) bool ndarray
        Joints whose clusters touch.
    roles : JointRoles
    names : sequence of str, optional
        For warnings.
    midline : (k,) bool ndarray, optional
        Joints that lie on the body's midline.
    """
    parents, placed = parents.copy(), placed.copy()
    distance = np.linalg.norm(positions[:, None] - positions[None], axis=2)
    crosses = (roles.sides[:, None] * roles.sides[None]) < 0
    if midline is not None:  # an unknown joint on the midline hangs from the trunk
        unknown = np.array([r is None for r in roles.roles]) & midline
        crosses |= unknown[:, None] & (roles.sides[None] != CENTRE)
    while not placed.all():
        allowed = placed[None, :] & ~placed[:, None] & ~crosses
        touching = np.where(allowed & links, distance, np.inf)
        by_contact = np.isfinite(touching).any()
        candidates = touching if by_contact else np.where(allowed, distance, np.inf)
        if not np.isfinite(candidates).any():  # only the other side is placed
            candidates = np.where(placed[None, :] & ~placed[:, None], distance, np.inf)
        child, parent = np.unravel_index(np.argmin(candidates), candidates.shape)
        parents[child], placed[child] = parent, True
        if not by_contact and names is not None:
            warnings.warn(f"joint {names[child]!r} hangs from {names[parent]!r}, the nearest joint: "
                          "their clusters do not touch on the mesh (separate parts?)", stacklevel=2)
    return parents


def cluster_gaps(vertices, labels, joint, count):
    """``(count,)``: the shortest distance from the vertices of ``joint``'s cluster to
    those of every cluster (inf for empty ones, 0 for its own)."""
    own = vertices[labels == joint]
    gaps = np.full(count, np.inf)
    if not len(own):
        return gaps
    distance, _ = cKDTree(own).query(vertices)
    np.minimum.at(gaps, labels, distance)
    return gaps


def named_link_gaps(vertices, labels, links, positions, parents, named):
    """Named links the geometry disagrees with, as ``(child, parent, gap)``.

    A link between two named joints disagrees when their clusters do not touch, are
    farther apart than ``GAP_OVER_BONE`` of the bone's length, and the child's cluster
    lies nearer another joint's cluster than to its parent's by more than that much again
    (left and right names swapped: the named parent is across the body, the real one
    touches). Separate parts far apart (a robot's floating head) do not disagree when
    nothing else is nearer, nor does a joint whose cluster or its parent's is empty (a mesh
    too coarse to give every joint a vertex of its own says nothing about the link).
    """
    out = []
    for child in np.flatnonzero(named & (parents >= 0)):
        parent = parents[child]
        if not named[parent] or links[child, parent]:
            continue
        bone = float(np.linalg.norm(positions[child] - positions[parent]))
        gaps = cluster_gaps(vertices, labels, child, len(parents))
        gaps[child] = np.inf
        gap = gaps[parent]
        if np.isfinite(gap) and gap > GAP_OVER_BONE * bone and gaps.min() + GAP_OVER_BONE * bone < gap:
            out.append((int(child), int(parent), float(gap)))
    return out


def tree_faults(parents, roles):
    """What no humanoid rig does, as ``(child, parent, what)`` triples.

    A sided joint hanging from the other side; a leg joint hanging from the spine, neck or
    head or from an arm; an arm joint hanging from a leg. A spine joint at the root stands
    for the pelvis when none is marked.
    """
    faults = []
    for child, parent in enumerate(parents):
        if parent < 0:
            continue
        rc, rp = roles.roles[child], roles.roles[parent]
        if rp == "spine" and parents[parent] < 0:
            rp = "pelvis"
        if roles.sides[child] * roles.sides[parent] < 0:
            faults.append((child, int(parent), "a joint of one side hangs from the other side"))
        elif rc in LEG and (rp in ("spine", "neck", "head") or rp in ARM):
            faults.append((child, int(parent), f"a leg hangs from the {'arm' if rp in ARM else rp}"))
        elif rc in ARM and rp in LEG:
            faults.append((child, int(parent), "an arm hangs from a leg"))
    return faults


#: A trunk leaning further than this from the up axis, degrees, does not stand on it: a
#: body lying down or upside down is one whose up axis was not said right (Z-up data on a
#: Y-up stage lies on its back), and its joints' frames would point the wrong way.
STANDING_TILT = 60.0


def trunk_tilt(roles, positions, up):
    """``(degrees, direction)``: how far the line from the hips (the pelvis, else the thighs'
    middle) to the head (else the neck) leans from ``up``, and its unit direction; None
    where those joints are not all known."""
    named = np.array([r for r in roles.roles], dtype=object)

    def middle(*wanted):
        for role in wanted:
            members = np.flatnonzero(named == role)
            if len(members):
                return positions[members].mean(axis=0)
        return None

    bottom, top = middle("pelvis", "thigh"), middle("head", "neck")
    if bottom is None or top is None or np.allclose(bottom, top):
        return None
    direction = (top - bottom) / np.linalg.norm(top - bottom)
    cosine = float(np.clip(direction @ (np.asarray(up, float) / np.linalg.norm(up)), -1.0, 1.0))
    return float(np.degrees(np.arccos(cosine))), direction


#: Feet (ankle to toe, both sides added) shorter than this share of the height, seen from
#: above, say nothing of which way the body faces; nor does a limb whose two roots are
#: closer than that across the body.
SIDE_SPAN = 0.02


def crossed_sides(roles, positions, up):
    """``(limb roots, front)``: the left joints at the root of a limb (an arm's clavicle or
    upper arm, a thigh) that lie on the body's right, and the way it faces; ``([], None)``
    where the feet do not tell.

    The toes point forwards, so the body's left lies along ``up`` x ``front``. The sum of
    both sides' ankle-to-toe lines is the same whichever foot is called left, so it tells
    the front even when the names are the wrong way round (markers clicked from the
    viewer's side: its left is the body's right). Only a limb's root is judged: hands or
    feet may cross in a pose; the root's joints cannot.
    """
    up = np.asarray(up, dtype=np.float64) / np.linalg.norm(up)
    named = np.array(roles.roles, dtype=object)

    def joint(role, side):
        found = np.flatnonzero((named == role) & (roles.sides == side))
        return int(found[0]) if len(found) == 1 else None

    def across(vector):
        return vector - (vector @ up) * up

    height = float(np.ptp(positions @ up))
    ends = [joint(role, side) for role in ("toe", "foot") for side in (LEFT, RIGHT)]
    if None in ends or height <= 0:
        return [], None
    front = across(positions[ends[0]] + positions[ends[1]] - positions[ends[2]] - positions[ends[3]])
    if np.linalg.norm(front) < SIDE_SPAN * height:
        return [], None
    front /= np.linalg.norm(front)
    left = np.cross(up, front)
    crossed = []
    for roots in (("clavicle", "upper_arm"), ("thigh",)):
        for role in roots:
            pair = joint(role, LEFT), joint(role, RIGHT)
            if None in pair:
                continue
            gap = across(positions[pair[0]] - positions[pair[1]]) @ left
            if gap < -SIDE_SPAN * height:
                crossed.append(pair[0])
            break  # the limb's first root marked on both sides judges it
    return crossed, front
