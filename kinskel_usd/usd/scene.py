"""What the viewer draws, read from any UsdSkel stage: the body mesh (world space, its
skinning as authored), the skeleton's bind pose and each frame of its animation, the
markers. Plain lists, ready to be sent as JSON."""
from __future__ import annotations

import numpy as np
from pxr import Usd, UsdGeom, UsdSkel

from ..geometry.surface import triangulate
from .read import choose_mesh, read_markers, read_mesh


def scene_of(stage, *, mesh=None):
    """The drawable content of a stage as a dict (see the module docstring).

    Keys: ``points`` (n, 3) and ``triangles`` (t, 3) of the body mesh in world space;
    ``joints`` (names), ``parents``, ``bind`` (k, 4, 4 row-major, joint-to-world at bind
    time); ``indices`` and ``weights`` (n, s) when the mesh is bound; ``frames`` (f, k, 4,
    4) joint-to-world per frame of the animation (empty without one) and ``fps``;
    ``markers`` {name: [x, y, z]}; ``up`` the stage's up axis letter.
    """
    prim, _ = choose_mesh(stage, mesh)
    polygons, _ = read_mesh(prim)
    triangles, _ = triangulate(polygons.face_counts, polygons.face_indices)
    found = read_markers(stage)
    out = {"points": polygons.points.tolist(), "triangles": triangles.tolist(),
           "markers": {n: p.tolist() for n, p in zip(found.names, found.positions)},
           "joints": [], "parents": [], "bind": [], "indices": [], "weights": [], "frames": [],
           "fps": float(stage.GetFramesPerSecond() or 24.0), "up": UsdGeom.GetStageUpAxis(stage),
           "mesh": str(prim.GetPath())}
    cache = UsdSkel.Cache()
    root = UsdSkel.Root.Find(prim)
    if not root:
        return out
    cache.Populate(root, Usd.TraverseInstanceProxies())
    binding = next(iter(cache.ComputeSkelBindings(root, Usd.TraverseInstanceProxies())), None)
    if binding is None:
        return out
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
        if target.GetPrim().GetPath() == prim.GetPath():
            out.update(_skinning(target, skeleton, skeleton_to_world))
    animation = skeleton.GetAnimQuery()
    if animation:
        times = animation.GetJointTransformTimeSamples() or []
        for time in times:
            world = skeleton.ComputeJointWorldTransforms(UsdGeom.XformCache(time))
            out["frames"].append([np.array(m).T.tolist() for m in world])
    return out


def _skinning(target, skeleton, skeleton_to_world):
    """A bound mesh as UsdSkel skins it: its points through the ``geomBindTransform`` into
    the skeleton's space, placed where the skeleton is (a skinned prim's own transform is
    not used), and its influences per point (a rigidly bound prim's one joint given to
    every point) as indices into the skeleton's joint order (the mesh may list its own
    ``skel:joints``; a joint the skeleton lacks weighs nothing)."""
    local = np.array(UsdGeom.Mesh(target.GetPrim()).GetPointsAttr().Get(), dtype=np.float64)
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
    return {"points": points.tolist(), "indices": indices.tolist(), "weights": weights.tolist()}
