"""Props: parts of a character apart from its body (a staff or a sword in the hand, a shield
on the forearm, a backpack) and the joint that holds each.

A prop's own points say little about what holds it. A staff's eight corners lie by the
foot and over the head, none by the hand that grips it, so the weights they would take
(bone heat's, or the body's closest points') are a toe's and the head's. What holds a prop
is the body where it comes nearest: the joint that weighs most on the skin there. A part
that lies along the skin over most of its surface (an eye in its socket, a belt) is no
prop: another mesh's keeps the blend of the skin beneath it, a part of the body's own mesh
follows its heaviest joint, as a mannequin's segments do (see
:func:`~kinskel_usd.geometry.skinning.parts_follow_one_bone`).
"""
from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from .body_volume import surface_samples
from .rays import RayCaster, encloses_any
from .surface import closed_parts, main_label, mesh_parts

#: Shares of the body's bounding-box diagonal: a part is sampled this finely; the skin
#: within CONTACT beyond the nearest approach is where the body holds it; a part with
#: SKIN_SHARE of its samples within ALONG_THE_SKIN of the skin lies along it.
SPACING = 0.01
CONTACT = 0.01
ALONG_THE_SKIN = 0.02
SKIN_SHARE = 0.5


class HoldingBody:
    """The body that holds props: its skin's points and their skin weights.

    Parameters
    ----------
    vertices : (v, 3) float64 ndarray
    indices, weights : (v, m) ndarrays
        Skin weights per vertex.
    joint_count : int
    members : (v,) int64 ndarray, optional
        Where the body is a part of the mesh whose props it holds (a character modelled
        with its sword), its vertices' indices in that mesh.
    """

    def __init__(self, vertices, indices, weights, joint_count, members=None):
        self.vertices = np.asarray(vertices, dtype=np.float64)
        self.indices, self.weights, self.joint_count = indices, weights, joint_count
        self.members = members
        self.size = float(np.linalg.norm(np.ptp(self.vertices, axis=0)))
        self._tree = cKDTree(self.vertices)

    def holders(self, vertices, triangles, parts, which):
        """The joint holding each part in ``which`` (labels in ``parts``, per vertex), or
        -1 for one that lies along the skin."""
        samples, labels = _samples(vertices, triangles, parts, which, SPACING * self.size)
        distance, nearest = self._tree.query(samples)
        found = np.full(len(which), -1, dtype=np.int64)
        slot = np.full(int(parts.max()) + 1, -1, dtype=np.int64)
        slot[which] = np.arange(len(which))
        labels = slot[labels]
        skin = np.bincount(labels, distance <= ALONG_THE_SKIN * self.size, minlength=len(which))
        share = skin / np.maximum(np.bincount(labels, minlength=len(which)), 1)
        closest = np.full(len(which), np.inf)
        np.minimum.at(closest, labels, distance)
        contact = distance <= closest[labels] + CONTACT * self.size
        rows = np.repeat(labels[contact], self.indices.shape[1])
        totals = np.bincount(rows * self.joint_count + self.indices[nearest[contact]].ravel(),
                             self.weights[nearest[contact]].ravel(),
                             minlength=len(which) * self.joint_count)
        totals = totals.reshape(len(which), self.joint_count)
        held = share < SKIN_SHARE
        found[held] = np.argmax(totals[held], axis=1)
        return found


def _samples(vertices, triangles, parts, which, spacing):
    """Points on the parts in ``which`` no farther apart than about ``spacing`` (their
    vertices too), and the part of each."""
    wanted = np.zeros(int(parts.max()) + 1, dtype=bool)
    wanted[which] = True
    points, labels = surface_samples(vertices, triangles[wanted[parts[triangles[:, 0]]]],
                                     spacing, labels=parts)
    keep = wanted[labels]
    return points[keep], labels[keep]


def props_apart(vertices, triangles, skeleton):
    """``(t,)`` bool: the triangles of props standing apart from the body, to leave out of
    what markers are proposed on (a shield held in front of the chest would take the
    markers clicked from the front). A prop is a closed part other than the body's own
    (:func:`~kinskel_usd.geometry.surface.main_label`), whose middle lies outside the body
    and inside which lies no point of ``skeleton`` (points along the bones: a head modelled
    apart from the neck is a piece of the body). All False without a main part."""
    parts = mesh_parts(vertices, triangles)
    main = main_label(vertices, triangles, parts)
    apart = np.zeros(len(triangles), dtype=bool)
    if main < 0:
        return apart
    triangle_part = parts[triangles[:, 0]]
    closed = closed_parts(triangles, parts)
    candidates = np.setdiff1d(np.unique(triangle_part[closed[triangle_part]]), [main])
    if not len(candidates):
        return apart
    body = RayCaster(vertices, triangles[triangle_part == main])
    for part in candidates:
        own = triangle_part == part
        points = vertices[np.unique(triangles[own])]
        if body.encloses(points.mean(axis=0)):
            continue  # an eye, teeth: inside the body
        if not encloses_any(vertices, triangles[own], skeleton):
            apart |= own
    return apart
