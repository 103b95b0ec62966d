"""What the viewer draws, read from any UsdSkel stage: the body mesh and the stage's other
meshes (world space, skinned as authored), the skeleton's bind pose and each frame of its
animation, the markers. Plain lists, ready to be sent as JSON."""
from __future__ import annotations

import numpy as np
from pxr import Usd, UsdGeom, UsdSkel

from ..geometry.surface import triangulate
from .query import sampled_at
from .character import character_markers
from .read import choose_mesh, meshes, read_mesh

#: Joints a point of the page's GPU skinning can follow (three.js's skinIndex holds four).
DRAWN_INFLUENCES = 4


def scene_of(stage, *, mesh=None):
    """The drawable content of a stage as a dict (see the module docstring).

    Keys: ``points`` (n, 3) float32 and ``triangles`` (t, 3) uint32 arrays of the body mesh
    in world space;
    ``joints`` (names), ``parents``, ``bind`` (k, 4, 4 row-major, joint-to-world at bind
    time); ``indices`` (uint32) and ``weights`` (float32) arrays (n, at most
    ``DRAWN_INFLUENCES``) when the mesh is bound, else empty; ``others``, the stage's other meshes as ``{"mesh", "points", "triangles",
    "indices", "weights"}`` (bound ones skinned by the same skeleton, the rest with empty
    ``indices``); ``frames`` (f, k, 4, 4) joint-to-world per frame of the animation (empty
    without one) and ``fps``; ``markers`` {name: [x, y, z]}; ``up`` the stage's up axis
    letter.
    """
    found = character_markers(stage, mesh)
    prim, _ = choose_mesh(stage, mesh, found.positions)
    out = {**_as_it_stands(prim), "others": [],
           "markers": {n: p.tolist() for n, p in zip(found.names, found.positions)},
           "joints": [], "parents": [], "bind": [], "frames": [],
           "fps": float(stage.GetFramesPerSecond() or 24.0), "up": UsdGeom.GetStageUpAxis(stage)}
    bound = set()
    root = UsdSkel.Root.Find(prim)
    cache = UsdSkel.Cache()
    bindings = []
    if root:
        cache.Populate(root, Usd.TraverseInstanceProxies())
        bindings = list(cache.ComputeSkelBindings(root, Usd.TraverseInstanceProxies()))
    # the skeleton the body is bound to (the first one if it is bound to none)
    binding = next((b for b in bindings if any(t.GetPrim().GetPath() == prim.GetPath()
                                               for t in b.GetSkinningTargets())),
                   bindings[0] if bindings else None)
    if binding is not None:
        skeleton = cache.GetSkelQuery(binding.GetSkeleton())
        names = [str(j).split("/")[-1] for j in skeleton.GetJointOrder()]
        topology = skeleton.GetTopology()
        out["joints"] = names
        out["parents"] = [int(topology.GetParent(i)) for i in range(len(names))]
        bind = skeleton.GetSkeleton().GetBindTransformsAttr().Get()
        skeleton_to_world = np.array(UsdGeom.Xformable(skeleton.GetPrim()).ComputeLocalToWorldTransform(
            Usd.TimeCode.Default()))
        out["bind"] = [(np.array(m) @ skeleton_to_world).T.tolist() for m in bind]
        for target in binding.GetSkinningTargets():
            path = str(target.GetPrim().GetPath())
            bound.add(path)
            skinned = _skinning(target, skeleton, skeleton_to_world)
            if path == out["mesh"]:  # the body's faces are read already
                out.update(skinned)
            else:
                out["others"].append({**_as_it_stands(target.GetPrim()), **skinned})
        animation = skeleton.GetAnimQuery()
        if animation:
            times = animation.GetJointTransformTimeSamples() or []
            for time in times:
                world = skeleton.ComputeJointWorldTransforms(UsdGeom.XformCache(time))
                out["frames"].append([np.array(m).T.tolist() for m in world])
    out["others"] += [_as_it_stands(other) for other in meshes(stage)
                      if str(other.GetPath()) not in bound | {out["mesh"]}]
    return out


def _as_it_stands(prim):
    """A mesh in world space as it stands, not skinned."""
    polygons, _ = read_mesh(prim)
    triangles, _ = triangulate(polygons.face_counts, polygons.face_indices)
    return {"mesh": str(prim.GetPath()), "points": polygons.points.astype(np.float32),
            "triangles": triangles.astype(np.uint32), "indices": np.zeros((0, 0), np.uint32),
            "weights": np.zeros((0, 0), np.float32)}


def _skinning(target, skeleton, skeleton_to_world):
    """A bound mesh as UsdSkel skins it: its points through the ``geomBindTransform`` into
    the skeleton's space, placed where the skeleton is (a skinned prim's own transform is
    not used), and its influences per point (a rigidly bound prim's one joint given to
    every point) as indices into the skeleton's joint order (the mesh may list its own
    ``skel:joints``; a joint the skeleton lacks weighs nothing), the ``DRAWN_INFLUENCES``
    heaviest kept and renormalised."""
    local = np.array(UsdGeom.Mesh(target.GetPrim()).GetPointsAttr().Get(sampled_at(target.GetPrim())),
                     dtype=np.float64)
    geom_bind = np.array(target.GetGeomBindTransform())  # row vectors, like every Gf matrix
    points = (np.c_[local, np.ones(len(local))] @ geom_bind @ skeleton_to_world)[:, :3]
    indices, weights = target.ComputeVaryingJointInfluences(len(local))
    size = target.GetNumInfluencesPerComponent()
    indices = np.array(indices, dtype=np.int64).reshape(-1, size)
    weights = np.array(weights, dtype=np.float64).reshape(-1, size)
    order = target.GetJointOrder()
    if order:
        index_of = {str(j): i for i, j in enumerate(skeleton.GetJointOrder())}
        remap = np.array([index_of.get(str(j), -1) for j in order], dtype=np.int64)
        indices = remap[indices]
        weights[indices < 0] = 0.0
        indices[indices < 0] = 0
    if size > DRAWN_INFLUENCES:
        heaviest = np.argsort(-weights, axis=1, kind="stable")[:, :DRAWN_INFLUENCES]
        indices = np.take_along_axis(indices, heaviest, axis=1)
        weights = np.take_along_axis(weights, heaviest, axis=1)
        total = weights.sum(axis=1, keepdims=True)
        weights = weights / np.where(total > 0, total, 1.0)
    return {"points": points.astype(np.float32), "indices": indices.astype(np.uint32),
            "weights": weights.astype(np.float32)}
