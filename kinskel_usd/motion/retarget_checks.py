"""Checks on a retargeted motion before it is written: a result kinskel cannot vouch for is
an error, never a file that validates and is wrong.

- **Upright**: the target's head is above its feet in most frames (a clip read upside
  down, or with its up axis wrong, fails here).
- **Limbs**: each thigh, shin, upper arm and forearm points where the source's own limb of
  that side does, told from the source's names and pose, not from the joint map (a map
  that puts a knee on the spine fails here).
- **Travel**: the root covers the source's ground, in proportion to the bodies' sizes
  (a root that stays put while the source walks off fails here).
"""
from __future__ import annotations

import numpy as np

from .. import naming

#: Share of frames in which the head must be above both feet.
UPRIGHT_SHARE = 0.9
#: Mean angle (degrees) a mapped limb bone may be off the source's segment.
LIMB_ANGLE = 25.0
#: The root's ground covered over the source's (scaled), allowed between these.
TRAVEL_RATIO = (0.7, 1.4)
#: Sources travelling less than this share of the target's height are not checked for it.
TRAVEL_MIN = 0.1

_LIMB_BONES = (("thigh", "shin"), ("shin", "foot"), ("upper_arm", "forearm"), ("forearm", "hand"))


def retarget_faults(world, names, parents, pairs, source_world, source_names, source_parents,
                    change, up, scale, *, in_place=False):
    """What is wrong with a retargeted motion, as one-line reasons (empty when nothing is).

    Parameters
    ----------
    world : (f, k, 4, 4) ndarray
        The target's joint transforms per frame.
    names, parents : the target's joints
    pairs : dict
        Target joint -> source joint.
    source_world : (f, m, 4, 4) ndarray
        The source's joint transforms for the same frames.
    source_names, source_parents : the source's joints
    change : (3, 3) ndarray
        Source world -> target world rotation.
    up : (3,) ndarray
    scale : float
        Target size over source size.
    """
    names = list(names)
    roles = [naming.role(n) for n in names]
    height = float(np.ptp(world[0, :, :3, 3] @ up)) or 1.0
    faults = []
    heads = [k for k, r in enumerate(roles) if r == "head"]
    feet = [k for k, r in enumerate(roles) if r == "foot"]
    if heads and feet:
        heights = world[:, :, :3, 3] @ up
        upright = float(np.mean(heights[:, heads[0]] > heights[:, feet].max(axis=1)))
        if upright < UPRIGHT_SHARE:
            faults.append(f"the character's head is below its feet in {1 - upright:.0%} of the "
                          "frames (upside down: is the clip's up axis right? --source-up)")
    index = {n: i for i, n in enumerate(source_names)}
    own = _own_limbs(source_names, source_parents, source_world[0, :, :3, 3])
    for a_role, b_role in _LIMB_BONES:
        for b in [k for k, r in enumerate(roles) if r == b_role]:
            a = parents[b]
            side = naming.side(names[b])
            if a < 0 or roles[a] != a_role or names[a] not in pairs or (a_role, side) not in own:
                continue  # a bone the map leaves alone stays at rest
            ours = world[:, b, :3, 3] - world[:, a, :3, 3]
            start, end = own[a_role, side]
            theirs = (source_world[:, end, :3, 3] - source_world[:, start, :3, 3]) @ change.T
            cos = np.einsum("ij,ij->i", ours, theirs) / np.maximum(
                np.linalg.norm(ours, axis=1) * np.linalg.norm(theirs, axis=1), 1e-12)
            angle = float(np.degrees(np.arccos(np.clip(cos, -1, 1))).mean())
            if angle > LIMB_ANGLE:
                faults.append(f"joint {names[a]!r} points {angle:.0f} degrees away from the "
                              f"source's own {side} {a_role.replace('_', ' ')} on average "
                              f"(mapped from {pairs[names[a]]!r}: a wrong joint map? --map)")
    root = int(np.flatnonzero(np.asarray(parents) < 0)[0])
    if not in_place and names[root] in pairs:
        # the source's travel: on its mapped root, a joint above it or one just below
        # (a static joint_Root above a travelling Hips, or the other way round)
        mapped = index[pairs[names[root]]]
        near = [j for j in range(len(source_names))
                if j == mapped or source_parents[j] == mapped or _above(j, mapped, source_parents)]
        theirs = max(_ground(source_world[:, j, :3, 3] @ change.T, up) for j in near) * scale
        ours = _ground(world[:, root, :3, 3], up)
        if theirs > TRAVEL_MIN * height and not TRAVEL_RATIO[0] <= ours / theirs <= TRAVEL_RATIO[1]:
            faults.append(f"the root covers {ours / theirs:.0%} of the source's ground for its "
                          "size")
    return faults


def _own_limbs(names, parents, positions):
    """``{(role, side): (start joint, end joint)}`` of the source's own limb bones, from its
    names and pose alone (not from the joint map): the first joint of each role along each
    side's chain, and the first of the next role below it."""
    from .source_clip import clip_sides_and_roles

    sides, roles = clip_sides_and_roles(names, parents, positions)
    bones = {}
    for a_role, b_role in _LIMB_BONES:
        for a in range(len(names)):
            if roles[a] != a_role or (a_role, sides[a]) in bones:
                continue
            ends = [b for b in range(len(names)) if roles[b] == b_role and _above(a, b, parents)]
            if ends:
                bones[a_role, sides[a]] = (a, min(ends, key=lambda b: _depth(b, parents)))
    return bones


def _depth(joint, parents):
    depth = 0
    while parents[joint] >= 0:
        joint, depth = parents[joint], depth + 1
    return depth


def _above(joint, below, parents):
    """Whether ``joint`` is an ancestor of ``below``."""
    j = parents[below]
    while j >= 0:
        if j == joint:
            return True
        j = parents[j]
    return False


def _ground(track, up):
    """Horizontal length of a path (its steps summed, after light smoothing)."""
    flat = track - np.outer(track @ up, up)
    if len(flat) > 5:
        kernel = np.ones(5) / 5
        flat = np.column_stack([np.convolve(flat[:, k], kernel, mode="valid") for k in range(3)])
    return float(np.linalg.norm(np.diff(flat, axis=0), axis=1).sum())
