"""A whole character: which meshes are bound with the body, and authoring its rig.

Every other mesh under the body's SkelRoot (clothes, eyes, teeth, hair cards) is bound to
the skeleton too, with the weights of the body's closest point; meshes outside it, or
inside an instance, are left unbound with a warning.
"""
from __future__ import annotations

import warnings

import numpy as np

from .read import meshes, read_mesh
from .write import skel_root_path, write_rig


def character_meshes(stage, body):
    """``(others, skipped)``: the meshes bound with ``body`` and those left unbound (warned)."""
    root = skel_root_path(body)
    others, skipped = [], []
    for prim in meshes(stage):
        if prim.GetPath() == body.GetPath():
            continue
        if prim.GetPath().HasPrefix(root) and not prim.IsInstanceProxy():
            others.append(prim)
        else:
            skipped.append(prim)
            warnings.warn(f"mesh <{prim.GetPath()}> is not under the SkelRoot <{root}> of the "
                          "body; left unbound")
    return others, skipped


def write_character_rig(stage, body, rig):
    """Author ``rig`` (a :class:`~kinskel_usd.pipeline.rig.MeshRig`) for the body and every
    other mesh of its character. Returns ``(RigPaths, bound prims, skipped prims)``."""
    others, skipped = character_meshes(stage, body)
    slots = rig.weights.indices.shape[1]
    bound = [(prim, rig.carried_weights(read_mesh(prim)[0].points, slots)) for prim in others]
    paths = write_rig(stage, body, rig.skeleton, rig.weights, others=bound)
    return paths, others, skipped


def record_markers(stage, body, markers):
    """The markers a rig was made from, as marker prims on the stage, so the output shows
    what made it (and can be rigged again): prims of the same joints moved where the rig
    took them (a markers file's positions), the others (a file's, proposed ones, with their
    source and confidence) made under the asset's root."""
    from ..model import Markers
    from .asset import define_markers, move_markers
    from .read import read_markers

    present = read_markers(stage)
    at = dict(zip(present.names, present.positions))
    moved = {n: p for n, p in zip(markers.names, markers.positions)
             if n in at and not np.allclose(at[n], p, rtol=0, atol=1e-9 * max(1.0, np.abs(p).max()))}
    default = stage.GetDefaultPrim()
    root = default.GetPath() if default else body.GetPath().GetPrefixes()[0]
    if moved:
        move_markers(stage, moved, root)
    new = [j for j, name in enumerate(markers.names) if name not in at]
    if new:
        define_markers(stage, root, Markers(tuple(markers.names[j] for j in new), markers.positions[new],
                                            tuple(markers.sources[j] for j in new),
                                            markers.confidence[new]))
