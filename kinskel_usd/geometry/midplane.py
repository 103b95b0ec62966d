"""A standing humanoid's midplane: the plane its left and right joints mirror each other in.

It holds the body's up-down line, so a body standing a few degrees off the stage's up (a
scan taken on a slope, a sculpt a little askew) leans its midplane with it: the trunk's
joints are put on that plane, and each left or right joint is checked against the mirror
image of its twin in it.
"""
from __future__ import annotations

import numpy as np

from ..roles import CENTRE

#: Leans below this (degrees) are taken for none: on the 9 upright bodies with ground truth
#: the line between the ankles' and the shoulders' middles leans 0.07-0.37 degrees.
LEAN_NOISE = 1.0
#: A proposal's confidence falls to 0 when it differs from its mirrored twin by this share
#: of the height.
ASYMMETRY_SCALE = 0.05


def across_the_body(left, shoulders, ankles):
    """The unit left-right direction square to the body's up-down line, which runs from
    the middle of its ``ankles`` to the middle of its ``shoulders`` (two points each);
    ``left`` itself (square to the stage's up) when the line leans less than
    ``LEAN_NOISE``."""
    standing = np.mean(shoulders, axis=0) - np.mean(ankles, axis=0)
    standing = standing / max(np.linalg.norm(standing), 1e-300)
    across = left - (left @ standing) * standing
    across = across / max(np.linalg.norm(across), 1e-300)
    lean = np.degrees(np.arccos(np.clip(across @ left, -1.0, 1.0)))
    return across if lean >= LEAN_NOISE else np.asarray(left, dtype=np.float64)


def mirror_confidence(positions, feature, known, entries, middle, across, height):
    """Each joint's confidence: its feature's quality times how close it is to the mirror
    image of its twin (the same role, the other side) in the plane through ``middle``
    square to ``across``; 1 for the ``known`` ones (indices), and a joint whose twin is
    known is not compared (a known marker is on the skin, not a joint inside).

    Parameters
    ----------
    positions : (j, 3) ndarray
    feature : (j,) ndarray
        How clearly each joint's feature was found, in [0, 1].
    known : collection of int
    entries : sequence of (role, side)
        Each joint's role and side (``side`` one of LEFT, RIGHT, CENTRE).
    middle, across : (3,) ndarray
    height : float
    """
    mirrored = positions - 2.0 * np.outer((positions - middle) @ across, across)
    confidence = np.array(feature, dtype=np.float64)
    for k, (role, side) in enumerate(entries):
        twin = entries.index((role, -side)) if side != CENTRE else None
        if twin is not None and twin not in known:
            asymmetry = np.linalg.norm(positions[k] - mirrored[twin]) / height
            confidence[k] *= float(np.clip(1.0 - asymmetry / ASYMMETRY_SCALE, 0.0, 1.0))
    confidence[list(known)] = 1.0
    return confidence
