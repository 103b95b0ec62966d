"""A standing humanoid's midplane: the plane its left and right joints mirror each other in.

It holds the body's up-down line (from between its ankles to its neck), so a body standing
a few degrees off the stage's up (a scan taken on a slope, a sculpt a little askew) leans
its midplane with it: the trunk's joints are put on that plane, each left or right joint is
checked against the mirror image of its twin in it, and the crotch is looked for along it.
"""
from __future__ import annotations

import numpy as np

from ..roles import CENTRE

#: Leans below this (degrees) are taken for none: on the 8 upright bodies with ground truth,
#: in five facings and two grid offsets, the line from between the ankles to the neck
#: leans 1.41 degrees at most.
LEAN_NOISE = 2.0
#: A proposal's confidence falls to 0 when it differs from its mirrored twin by this share
#: of the height.
ASYMMETRY_SCALE = 0.05


def standing_line(lower, upper, up):
    """The unit direction from ``lower`` to ``upper`` (points on the body's up-down line),
    or ``up`` itself when that leans less than ``LEAN_NOISE`` from it."""
    up = np.asarray(up, dtype=np.float64)
    line = np.asarray(upper, dtype=np.float64) - lower
    line = line / max(np.linalg.norm(line), 1e-300)
    lean = np.degrees(np.arccos(np.clip(line @ up, -1.0, 1.0)))
    return line if lean >= LEAN_NOISE else up


def across_the_body(left, standing):
    """The unit left-right direction: ``left`` square to the body's up-down line
    ``standing`` (a unit vector, see :func:`standing_line`)."""
    across = left - (left @ standing) * standing
    return across / max(np.linalg.norm(across), 1e-300)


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
