"""Roles for markers whose names say nothing (``j01`` … ``j19``), from where they are.

A standing humanoid has its trunk on the midline and four limbs off it. Joints within
``MIDLINE`` of the body's left-right middle are the trunk, bottom to top: pelvis, spine …,
neck, head. The others take the side they are on, and go with the leg or the arm of that
side by which trunk joint they reach first *along touching clusters*: the pelvis or the
chest (the highest trunk joint below the neck). Along each limb, joints are thigh, shin,
foot, toe or clavicle, upper arm, forearm, hand by distance from the trunk.

Contact says what distance cannot (a robot's hands hang beside its knees), so a joint no
chain of touching clusters links to the trunk on its own side (a part apart from the
body) cannot be placed, and neither can a limb that does not run away from the trunk;
:func:`humanoid_roles` names those joints instead of guessing.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

from ..roles import ARM, CENTRE, LEFT, LEG, RIGHT, JointRoles

#: Trunk joints lie within this fraction of the body's height of its left-right middle.
MIDLINE = 0.04


def humanoid_roles(positions, links, vertices, axes):
    """Roles and sides of unnamed joints, or the joints that fit no humanoid.

    Parameters
    ----------
    positions : (k, 3) float64 ndarray
    links : (k, k) bool ndarray
        Joints whose clusters touch.
    vertices : (v, 3) float64 ndarray
        The body surface (for its height and middle).
    axes : BodyAxes

    Returns
    -------
    roles : JointRoles or None
    unplaced : list of int
        Joints that could not be given a role (empty when ``roles`` is given).
    """
    k = len(positions)
    height_of = positions @ axes.up
    lateral, span = midline_offsets(positions, vertices, axes)
    centre = np.abs(lateral) < MIDLINE * span
    trunk = sorted(np.flatnonzero(centre), key=lambda j: height_of[j])
    if len(trunk) < 2:
        return None, [int(j) for j in np.flatnonzero(~centre)] or list(range(k))
    roles = [None] * k
    sides = np.where(centre, CENTRE, np.where(lateral > 0, LEFT, RIGHT)).astype(np.int8)
    roles[trunk[0]], roles[trunk[-1]] = "pelvis", "head"
    if len(trunk) >= 3:
        roles[trunk[-2]] = "neck"
    for j in trunk[1:-2]:
        roles[j] = "spine"
    pelvis = trunk[0]
    chest = trunk[-3] if len(trunk) >= 4 else trunk[0]
    unplaced = []
    for side in (LEFT, RIGHT):
        members = np.flatnonzero(sides == side)
        if not len(members):
            continue
        allowed = np.flatnonzero((sides == side) | centre)
        graph = _contact_graph(positions, links, allowed)
        reach = dijkstra(graph, directed=False, indices=[pelvis, chest])
        leg = [j for j in members if reach[0, j] < reach[1, j]]
        arm = [j for j in members if reach[1, j] <= reach[0, j] and np.isfinite(reach[1, j])]
        unplaced += [int(j) for j in members if not np.isfinite(reach[:, j]).any()]
        for chain, names, anchor in ((leg, LEG, pelvis), (arm, ARM, chest)):
            order = sorted(chain, key=lambda j: reach[0 if names is LEG else 1, j])
            if not _runs_outward(order, positions, positions[anchor]):
                unplaced += [int(j) for j in order]
                continue
            start = max(0, len(names) - len(order)) if names is ARM else 0
            for n, j in enumerate(order):
                roles[j] = names[min(start + n, len(names) - 1)]
    if unplaced:
        return None, sorted(set(unplaced))
    return JointRoles(tuple(roles), sides), []


def midline_offsets(positions, vertices, axes):
    """``(offsets, height)``: how far each position lies left of the body's left-right
    middle (the middle of its extent along ``axes.left``), and the body's height."""
    across = vertices @ axes.left
    return (positions @ axes.left - (across.min() + across.max()) / 2,
            float(np.ptp(vertices @ axes.up)))


def _contact_graph(positions, links, allowed):
    """Touching clusters among ``allowed`` joints, weighted by the distance between them."""
    k = len(positions)
    mask = np.zeros(k, dtype=bool)
    mask[allowed] = True
    i, j = np.nonzero(np.triu(links & mask[:, None] & mask[None, :], 1))
    w = np.maximum(np.linalg.norm(positions[i] - positions[j], axis=1), 1e-12)
    return sp.coo_matrix((w, (i, j)), shape=(k, k)).tocsr()


def _runs_outward(order, positions, anchor):
    """Whether each joint of a limb, in order, lies farther from the trunk than the last."""
    distance = [float(np.linalg.norm(positions[j] - anchor)) for j in order]
    return all(b > a for a, b in zip(distance, distance[1:]))


def unnamed_roles(roles, positions, links, vertices, axes):
    """``roles`` with those of the joints whose names say nothing (``Hüfte``, ``Knie.L``
    among standard names) taken from where they are (:func:`humanoid_roles`), when that
    puts every named joint where its name does (their sides all as named or all mirrored,
    and an unnamed joint's side as its name says, if it says one); else ``roles`` as they
    are, so that extra joints (a tail, an eye) hang from the tree by contact."""
    guessed, _ = humanoid_roles(positions, links, vertices, axes)
    if guessed is None:
        return roles
    named = np.array([r is not None for r in roles.roles])
    if any(guessed.roles[j] != roles.roles[j] for j in np.flatnonzero(named)):
        return roles
    for flip in (1, -1):
        sides = np.where(named, roles.sides, flip * guessed.sides).astype(np.int8)
        said = ~named & (roles.sides != CENTRE)
        if (sides[named] == flip * guessed.sides[named]).all() and (
                sides[said] == roles.sides[said]).all():
            return JointRoles(tuple(r if r is not None else g
                                    for r, g in zip(roles.roles, guessed.roles)), sides)
    return roles
