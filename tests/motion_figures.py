"""Comparing a retargeted skeleton with its source (used by tests and benchmarks)."""
import numpy as np

from kinskel_usd.motion.retarget import _rotation_between

UP = np.array([0.0, 1.0, 0.0])


def segment_angles(world, names, source, source_names, pairs, source_up, segments):
    """Angles in degrees ``(f * len(segments),)`` between each target segment (a, b) and the
    segment between the source joints mapped to a and b, with the source's up turned onto
    +Y.

    Parameters
    ----------
    world : (f, k, 4, 4) ndarray
        Target joint transforms per frame.
    source : (f, m, 4, 4) ndarray
        Source joint transforms for the same frames.
    pairs : dict
        Target joint -> source joint.
    """
    change = _rotation_between(np.asarray(source_up, float), UP)
    index = {n: i for i, n in enumerate(source_names)}
    names = list(names)
    angles = []
    for a, b in segments:
        ours = world[:, names.index(b), :3, 3] - world[:, names.index(a), :3, 3]
        theirs = (source[:, index[pairs[b]], :3, 3] - source[:, index[pairs[a]], :3, 3]) @ change.T
        cos = np.einsum("ij,ij->i", ours, theirs) / (
            np.linalg.norm(ours, axis=1) * np.linalg.norm(theirs, axis=1))
        angles.append(np.degrees(np.arccos(np.clip(cos, -1, 1))))
    return np.concatenate(angles)
