"""The neck on the path down from the crown: its narrowest section and the shoulders.

Going down from the crown, the body's width doubles at the shoulders; above them the neck
is the narrowest section (width times depth) below the head's widest, measured on the
surface with rays (voxels are too coarse for it).
"""
from __future__ import annotations

import numpy as np

from .rays import RayCaster

#: The head and neck lie within this span of the path from the crown (shares of the
#: height), above where the body's width doubles (the shoulders).
HEAD_SPAN = (0.02, 0.45)
SHOULDER_WIDENING = 2.0


def neck_along(volume, crown, height, axes, rays):
    """``(narrowest, shoulders, quality)``: arc lengths from the crown of the neck's
    narrowest section and of the shoulders (None when not found), and how clear the neck is.

    Going down from the crown, the body's width (along ``left``) doubles at the shoulders;
    above them, the neck is the narrowest section (width times depth) below the head's
    widest. Quality is how much narrower than the head the neck is.
    """
    along = np.flatnonzero((crown.arc >= HEAD_SPAN[0] * height) & (crown.arc <= HEAD_SPAN[1] * height))
    if len(along) < 3:
        return float(crown.arc[-1]), None, 0.0
    width = np.array([volume.chord(crown.points[k], axes.left) for k in along])
    shoulders = np.flatnonzero(width > SHOULDER_WIDENING * np.minimum.accumulate(width))
    end = int(shoulders[0]) if len(shoulders) else len(along)
    if end < 3:
        return float(crown.arc[along[0]]), None, 0.0
    # voxels are too coarse for the neck (a few cells across, ties up to the chin): it is
    # measured on the surface (parts a cell apart as one), at the points inside it; voxel
    # chords, wider, are used alone where few are (a hole), never mixed in (RobotExpressive)
    chords = np.column_stack([[c or np.nan for c in rays.chords(crown.points[along[:end]], d,
                                                                 bridge=volume.cell)]
                              for d in (axes.left, axes.front)])
    inside = np.flatnonzero(np.isfinite(chords).all(axis=1))
    if len(inside) < 3:
        chords = np.array([[volume.chord(crown.points[k], d) for d in (axes.left, axes.front)]
                           for k in along[:end]])
        inside = np.arange(end)
    section = np.sqrt(chords[:, 0] * chords[:, 1])
    widest = inside[np.argmax(section[inside])]
    after = inside[inside >= widest]
    narrowest = int(after[np.argmin(section[after])])
    quality = float(np.clip(5.0 * (1.0 - section[narrowest] / section[widest]), 0.0, 1.0))
    return (float(crown.arc[along[narrowest]]),
            float(crown.arc[along[end]]) if len(shoulders) else None, quality)


def head_rays(vertices, triangles, crown, up, height):
    """Rays against the triangles within ``HEAD_SPAN`` of the crown (fewer to test)."""
    low = crown.points[0] @ up - (HEAD_SPAN[1] + 0.05) * height
    keep = (np.asarray(vertices)[triangles] @ up).max(axis=1) > low
    return RayCaster(vertices, np.asarray(triangles)[keep])
