"""An arm's joints on its medial path: where the shoulder is, then the elbow and wrist.

Coming from the hand, the arm's path (:class:`~kinskel_usd.geometry.limbs.LimbPath`)
passes over the trunk just past the armpit; the shoulder is a little before that, and the
elbow and wrist at their human shares of the hand-to-shoulder length. The place over the
trunk is found on the surface with rays, not on the voxels: on a forearm two cells thick,
the voxels' clearance moves in whole steps with where the grid happens to lie.
"""
from __future__ import annotations

import numpy as np

from .rays import stretches_inside

#: An arm's path is over the trunk where the body below it runs down this far (fraction of
#: the height): over an arm or a hand it is as thick as the limb; :func:`over_the_trunk`.
TRUNK_BELOW = 0.1
#: Rays down from the arm's path cast together, from the hand inwards.
TRUNK_RAYS = 8
#: Halvings of the path step that place the armpit between two path points.
ARMPIT_HALVINGS = 4
#: The arm's path reaches the shoulder this share of the height before it first passes
#: over the trunk (:func:`over_the_trunk`, looked for beyond the forearm's span). The 8
#: humanoids with ground truth put the shoulder 0-0.04 short of it; 0.015 gave the lowest
#: limb errors over four phases of the voxel grid (the limbs' mean over 8 bodies and four
#: phases 1.55 -> 1.45 %; the MakeHuman male's 1.34-2.24 -> 1.35-1.48 %).
SHOULDER_BEFORE_ARMPIT = 0.015
#: Without it (an arm held against the body), where the path's clearance first exceeds
#: SHOULDER_THICKENING times the forearm's, measured over FOREARM_SPAN of the height.
SHOULDER_THICKENING = 1.45
FOREARM_SPAN = (0.12, 0.22)
#: The shoulder is on the upper arm's line, drawn from the elbow through the path at this
#: share (the path itself bends down into the trunk before the shoulder joint).
UPPER_ARM_LINE = 0.85
#: Elbow and wrist shares of the way from the hand's tip to the shoulder (measured on the
#: MakeHuman base, Cesium Man, Quaternius and the generated body: 0.57-0.63, 0.24-0.29).
ELBOW_SHARE, WRIST_SHARE = 0.60, 0.27


def over_the_trunk(arm, rays, up, height, start):
    """Arc length along an arm's path (from the hand) where it first passes over the
    trunk, beyond ``start``; None if it never does, or does from ``start`` on (an arm
    hanging down beside or in front of the body: below it the body runs down the arm).

    Over the trunk, the body below the path runs down ``TRUNK_BELOW`` of the height or
    more; over the arm, it ends within the arm's thickness. Taken on the surface (``rays``:
    a :class:`~kinskel_usd.geometry.rays.RayCaster`) and placed to a sixteenth of the
    path's step, so that where the voxels' grid happens to lie does not move it.
    """
    top = 2.0 * height

    def below(points):  # length of the body under each point, down from it
        lengths = np.zeros(len(points))
        for k, crossings in enumerate(rays.crossings_from(points + up * top, -up)):
            for entry, exit_ in stretches_inside(*crossings):
                if entry <= top <= exit_:
                    lengths[k] = exit_ - top
        return lengths

    candidates = np.flatnonzero(arm.arc > start)
    found = None
    for first in range(0, len(candidates), TRUNK_RAYS):  # a few rays at a time, in turn
        group = candidates[first:first + TRUNK_RAYS]
        over = np.flatnonzero(below(arm.points[group]) >= TRUNK_BELOW * height)
        if len(over):
            found = group[over[0]]
            break
    if found is None or found == candidates[0]:
        return None  # never over the trunk, or from the start: the arm hangs down its side
    low, high = float(arm.arc[found - 1]), float(arm.arc[found])
    for _ in range(ARMPIT_HALVINGS):
        middle = 0.5 * (low + high)
        if below(arm.at(middle)[None])[0] >= TRUNK_BELOW * height:
            high = middle
        else:
            low = middle
    return high


def arm_reach(arm, height, rays, up, shoulder=None, *, lowest=-np.inf):
    """``(arc length, quality)`` from the hand's tip to the shoulder: just before the arm's
    path first passes over the trunk, else where it first thickens to trunk clearance (or
    nearest a given shoulder). A place over the trunk lower than ``lowest`` (along ``up``)
    is not an armpit: the arm is held against the body there."""
    if shoulder is not None:
        return float(arm.arc[arm.nearest(shoulder)]), 1.0
    armpit = over_the_trunk(arm, rays, up, height, FOREARM_SPAN[1] * height)
    if armpit is not None and arm.at(armpit) @ up >= lowest:
        return armpit - SHOULDER_BEFORE_ARMPIT * height, 1.0
    span = (arm.arc >= FOREARM_SPAN[0] * height) & (arm.arc <= FOREARM_SPAN[1] * height)
    forearm = float(np.median(arm.clearance[span] if span.any() else arm.clearance))
    thick = (arm.arc > FOREARM_SPAN[1] * height) & (arm.clearance >= SHOULDER_THICKENING * forearm)
    return (float(arm.arc[int(np.argmax(thick))]), 1.0) if thick.any() else (float(arm.arc[-1]), 0.3)


def arm_joints(arm, reach, shoulder=None):
    """``(shoulder, elbow, wrist)`` on an arm's path: the elbow and wrist at their human
    shares of the reach, the shoulder on the upper arm's line from the elbow (the path bends
    down into the trunk before the joint)."""
    elbow = arm.at(ELBOW_SHARE * reach)
    along = arm.at(UPPER_ARM_LINE * reach) - elbow
    along /= max(np.linalg.norm(along), 1e-12)
    if shoulder is None:
        shoulder = elbow + along * (1.0 - ELBOW_SHARE) * reach
    return shoulder, elbow, arm.at(WRIST_SHARE * reach)
