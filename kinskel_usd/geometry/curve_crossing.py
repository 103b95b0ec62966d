"""Where a marker's viewing line passes the contracted curve skeleton.

The joint behind a limb marker lies where the line from the surface into the body passes
closest to the contracted mesh; where the line crosses the curve squarely, the middle of
the body's cross-section is the steadier estimate, and where it runs along the curve (a toe
seen from the front), the depth of the marker's own neighbours on the contracted mesh.
"""
from __future__ import annotations

import numpy as np

#: The contracted curve counts as passing under a marker when it comes this close to the
#: viewing line, as a fraction of the cross-section's length.
CURVE_MISS_RATIO = 0.3
#: Contracted points this much farther than the closest one still count as the crossing.
CURVE_BAND = 0.02
#: The viewing line runs along the contracted curve, rather than across it, when the
#: curve's direction where they meet is within acos(0.9) = 26 degrees of the line.
ALONG_CURVE = 0.9
#: A toe's line, clicked from the front, runs along the foot, and its joint is taken on the
#: ball of the foot from the tip (:func:`~kinskel_usd.geometry.feet.ball_of_the_foot`):
#: wholly from ALONG_CURVE on, not at all below TOE_TIP_FROM, in proportion between. With a
#: step at ALONG_CURVE alone, the proposed toes' lines of the MakeHuman base and male lay
#: either side of it (cosines 0.885-0.900) and their joints flipped between the ball and
#: the curve's crossing, 0.9-1.4 % of the height apart, as a prop was added or from one foot
#: to the other. The proposed toes of the 8 bodies with ground truth lie at 0.65-0.98;
#: from 0.75, Cesium Man's (0.78-0.81; its rig's toe joint lies nearer the ankle) had taken
#: some of the ball too, its clicked toes 1.19-1.55 -> 2.31-2.91 % off.
TOE_TIP_FROM = 0.85
#: Where the line crosses a straight stretch of the curve (within acos(0.2) = 78 degrees
#: of square), the middle of the cross-section is the steadier estimate of the same point.
#: Between ACROSS_CURVE and ALONG_CURVE the depth slides from that middle to the curve's
#: own, in proportion: the curve's depth moves with the triangulation (the MakeHuman base
#: subdivided to 54-856k vertices and rigged on a 16k proxy: elbows and wrists 0.33-0.45 %
#: of the height from the 13k rig's, 0.24-0.28 % sliding), and stepping from one to the
#: other at one angle flipped joints from one triangulation to the next. Measured against
#: the rigs (9 elbows, 14 wrists, 12 ankles of 8 bodies): elbows 0.95 -> 0.71 % mean, ankles
#: 0.53 -> 0.44 % (worst 1.93 -> 0.69 %), wrists 0.26 -> 0.40 %.
ACROSS_CURVE = 0.2


def toe_tip_share(tilt):
    """How much of a toe's joint comes from the tip of its contracted branch, for the
    cosine ``tilt`` between its viewing line and the curve (:data:`TOE_TIP_FROM`)."""
    return float(np.clip((tilt - TOE_TIP_FROM) / (ALONG_CURVE - TOE_TIP_FROM), 0.0, 1.0))


def tip_depth(entry, direction, length, knn_centre):
    """The depth along the viewing line of the marker's nearest neighbours on the contracted
    mesh (a branch's tip), within the line's stretch inside the body."""
    return float(np.clip((knn_centre - entry) @ direction, 0.0, length))


def curve_depth(entry, direction, length, contracted, knn_centre, *, runs_along=ALONG_CURVE):
    """How deep along the viewing line the contracted curve passes, or None if it does not.

    Returns ``(depth, method, tilt)``: where the line passes closest to the curve, drawn towards
    the middle of the section the more squarely the curve crosses the line (``"contracted"``;
    the middle itself, ``"cross-section"``, within acos(``ACROSS_CURVE``) of square), or,
    when the line runs along the curve (a toe seen from the front), the depth of the
    marker's nearest neighbours on the contracted mesh (``"contracted-tip"``): when the
    cosine between the line and the curve's direction where they meet, ``tilt`` (None
    where too few contracted points are near to tell), exceeds ``runs_along``.
    """
    offsets = contracted - entry
    along = offsets @ direction
    across = np.linalg.norm(offsets - np.outer(along, direction), axis=1)
    inside = (along > 0) & (along < length)
    if not inside.any():
        return None
    closest = across[inside].min()
    if closest >= CURVE_MISS_RATIO * length:
        return None
    band = inside & (across < closest + CURVE_BAND * length)
    depth = float(np.median(along[band]))
    meeting = contracted[inside][np.argmin(across[inside])]
    nearby = contracted[np.linalg.norm(contracted - meeting, axis=1) < 0.5 * length]
    if len(nearby) >= 3:
        spread = nearby - nearby.mean(axis=0)
        tilt = abs(np.linalg.svd(spread, full_matrices=False)[2][0] @ direction)
        if tilt > runs_along:
            return tip_depth(entry, direction, length, knn_centre), "contracted-tip", tilt
        # from the middle of the section where the curve crosses the line square to the
        # curve's own depth as it tilts towards the line, with no step between them
        middle = float(np.clip((ALONG_CURVE - tilt) / (ALONG_CURVE - ACROSS_CURVE), 0.0, 1.0))
        if middle == 1.0:
            return length / 2, "cross-section", tilt
        return middle * length / 2 + (1.0 - middle) * depth, "contracted", tilt
    return depth, "contracted", None
