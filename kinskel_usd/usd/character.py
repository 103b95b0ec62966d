"""A whole character: which meshes are bound with the body, and authoring its rig.

Every other mesh under the body's SkelRoot (clothes, eyes, teeth, hair cards) is bound to
the skeleton too, with the weights of the body's closest point; meshes outside it, or
inside an instance, are left unbound with a warning.
"""
from __future__ import annotations

import warnings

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
