"""Ankles and toes, which a marker clicked from the front sees along the foot's length.

Seen from the front, a foot's contracted curve runs along the viewing line, so the curve
does not say how deep along that line the ankle or the toe joint lies: the shin above the
ankle does, and the ankle behind the toe. Proposing markers finds the ankle where a leg's
medial path turns from the foot's line to the shin's (:func:`ankle_on_the_path`).
"""
from __future__ import annotations

import numpy as np

from ..errors import NotHumanoidError

#: A toe seen head-on is placed at the contracted tip of its marker's nearest vertices, the
#: end of the foot's curve, ahead of the ball of the foot where rigs put the toe joint; it
#: goes back to this share of the way from the ankle, along its viewing line. Measured: the
#: tip lies 0.76-1.0 of the way on the MakeHuman, Quaternius and generated bodies, their toe
#: joints 0.64-0.94 (Cesium Man's and the Rigged Figure's, mid-foot, 0.04-0.18).
BALL_SHARE = 0.85
#: A foot has a heel when its sole reaches behind the ankle by more than this share of the
#: foot's length. Measured with the ankle where the foot's own curve puts it: the real and
#: game feet here 0.20-0.42 (MakeHuman, Quaternius, Cesium Man, the Rigged Figure), the
#: generated bodies' capsule feet, which have no heel, 0.11-0.14.
HEEL_SHARE = 0.17
#: The foot is the surface within this share of the height beside the ankle, below it.
FOOT_HALF_WIDTH = 0.03
#: A leg's path is upright where its direction is within acos(0.85) = 32 degrees of up.
UPRIGHT = 0.85
#: A foot's line and a shin's whose directions' cosine is at most this (53 degrees or more
#: apart) meet at a clear ankle: measured 0.11-0.60 on the 8 bodies with ground truth
#: proposed in five facings, where the proposed ankles are among the best joints (0.83 % of
#: the height median). (The quality had been 1 - cosine, 0.40-0.89: 16 of those 40 rigs
#: named a foot as unsure, and no other joint.)
CLEAR_ANKLE = 0.6
#: Lines whose cosine is over this are one line: the path shows no corner to find.
NO_CORNER = 0.9
#: The shin's line is fitted over this share of the height above the ankle.
SHIN_FIT = 0.15


def one_side_pairs(roles, role, other):
    """``(joint, joint)`` pairs of ``role`` and ``other`` on one side (a foot and its knee),
    one pair per marked ``role`` joint whose side has one ``other``."""
    for joint in np.flatnonzero(roles.having(role) & roles.sided):
        others = np.flatnonzero(roles.having(other) & (roles.sides == roles.sides[joint]))
        if len(others) == 1:
            yield int(joint), int(others[0])


def ankle_under_the_shin(contracted, knee, line, up, *, across):
    """The ankle where a foot's viewing line passes under the shin's axis.

    A foot seen from the front is seen along its length, and on a foot of its own (a shoe,
    a robot's foot part) or at the toes its contracted curve runs along the viewing line
    too, so neither says how deep the ankle is; the shin above it does. The shin's axis
    runs from the knee joint through the middle of the contracted shin halfway down to the
    marker. Returns
    None when the line misses the body, or when it meets that axis along it rather than
    across, or not within twice the foot's depth (beyond the foot's back a little is the
    gap between a shin and a foot made as separate parts). ``across`` is the largest cosine
    between the line and the axis that still counts as crossing it.
    """
    entry, direction, length = line
    if length <= 0:
        return None
    drop = (knee - entry) @ up
    if drop <= 0:
        return None
    middle = knee - 0.5 * drop * up
    height = (contracted - middle) @ up
    flat = contracted - middle - np.outer(height, up)
    near = (np.abs(height) < 0.15 * drop) & (np.linalg.norm(flat, axis=1) < 0.25 * drop)
    if near.sum() < 3:
        return None
    axis = contracted[near].mean(axis=0) - knee
    axis /= np.linalg.norm(axis)
    if abs(axis @ direction) > across:
        return None
    # the point of the viewing line nearest the axis line
    w = entry - knee
    b = direction @ axis
    depth = (b * (w @ axis) - w @ direction) / (1.0 - b * b)
    if not 0.0 < depth < 2.0 * length:  # a little past the foot: the ankle in a gap
        return None
    return entry + direction * depth


def ball_of_the_foot(line, ankle, tip):
    """The toe joint on its viewing line ``(entry, direction, length)``: ``BALL_SHARE`` of
    the way from the ankle to the toe's contracted ``tip``, measured along the line."""
    entry, direction, _ = line
    behind, ahead = (np.array([ankle, tip]) - entry) @ direction
    return entry + direction * (behind + BALL_SHARE * (ahead - behind))


def has_heel(vertices, ankle, up, front):
    """Whether the foot under ``ankle`` reaches back behind it at the sole (a heel), by
    ``HEEL_SHARE`` of its length from heel to toe tip along ``front``.

    Without a heel (a capsule foot, a boot with none) the contracted foot cuts the corner
    between shin and foot, and the ankle is better taken under the shin.
    """
    height = float(np.ptp(vertices @ up))
    offsets = vertices - ankle
    rise, ahead = offsets @ up, offsets @ front
    beside = np.linalg.norm(offsets - np.outer(rise, up) - np.outer(ahead, front), axis=1)
    foot = (beside < FOOT_HALF_WIDTH * height) & (rise < 0)
    if not foot.any():
        return True
    sole = foot & (rise < 0.5 * rise[foot].min())
    behind, length = -ahead[sole].min(), ahead[foot].max() - ahead[sole].min()
    return bool(length > 0 and behind > HEEL_SHARE * length)


def ankle_on_the_path(leg, up, height):
    """``(index, point, quality)`` of the ankle on a leg's medial path (a
    :class:`~kinskel_usd.geometry.limbs.LimbPath` from the toes up).

    The smoothed path turns upright above the joint (it rounds the corner), and the
    corner where the foot's line meets the shin's lies below it (the foot's line runs
    low, nearer the sole than the instep); the ankle is halfway between the two. Quality
    is how clear the corner is: 1 where the shin's and the foot's lines meet at
    :data:`CLEAR_ANKLE` or more, down to 0.5 where they are nearly one line (no corner)."""
    upright = leg.tangents @ up > UPRIGHT
    if not upright.any():
        raise NotHumanoidError("found no upright leg: the legs do not stand (a sitting or "
                               "lying pose?)", "leg")
    ankle_i = int(np.argmax(upright))
    turn = leg.arc[ankle_i]
    shin = _line(leg.points[(leg.arc >= turn) & (leg.arc <= turn + SHIN_FIT * height)])
    foot = _line(leg.points[(leg.arc >= 0.1 * turn) & (leg.arc <= 0.6 * turn)])
    if shin is None or foot is None or abs(shin[1] @ foot[1]) > NO_CORNER:
        return ankle_i, leg.points[ankle_i], 0.5
    corner = _closest_between(shin, foot)
    bend = abs(shin[1] @ foot[1])
    quality = 1.0 - 0.5 * float(np.clip((bend - CLEAR_ANKLE) / (NO_CORNER - CLEAR_ANKLE), 0.0, 1.0))
    return ankle_i, 0.5 * (corner + leg.points[ankle_i]), quality


def _line(points):
    """``(centre, unit direction)`` of the points' best-fitting line, or None."""
    if len(points) < 3:
        return None
    centre = points.mean(axis=0)
    return centre, np.linalg.svd(points - centre, full_matrices=False)[2][0]


def _closest_between(a, b):
    """The middle of the shortest segment between two (non-parallel) lines."""
    (p, u), (q, v) = a, b
    w, uv = p - q, u @ v
    s = (uv * (v @ w) - (u @ w)) / (1.0 - uv * uv)
    t = ((v @ w) - uv * (u @ w)) / (1.0 - uv * uv)
    return 0.5 * ((p + s * u) + (q + t * v))
