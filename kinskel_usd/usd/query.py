"""Questions asked of a composed stage: world matrices, skinned points, posed frames.

Both :mod:`.read` and :mod:`.write` ask them; they import this module and never each other.
"""
from __future__ import annotations

import numpy as np
from pxr import Usd, UsdGeom, UsdSkel, Vt

from ..errors import BadInputError
from .convert import matrix_from_usd, transform_points


def sampled_at(prim):
    """When to read a mesh's points: at their default value, or, where they have time
    samples only (an exporter that writes every frame, a one-frame cache), at the first."""
    points = UsdGeom.Mesh(prim).GetPointsAttr()
    if points.Get() is not None:
        return Usd.TimeCode.Default()
    samples = points.GetTimeSamples()
    return Usd.TimeCode(samples[0]) if samples else Usd.TimeCode.Default()


def transform_sampled_at(prim):
    """When to read a prim's world transform: at the default time, or, where an op of it or
    of an ancestor has time samples only (a locator keyed in its DCC), at the earliest of
    their first samples. Returns ``(time, samples)``: how many samples those ops have."""
    first, count = [], 0
    while prim and not prim.IsPseudoRoot():
        if prim.IsA(UsdGeom.Xformable):
            for op in UsdGeom.Xformable(prim).GetOrderedXformOps():
                attr = op.GetAttr()
                if attr.GetNumTimeSamples() and attr.Get() is None:
                    first.append(attr.GetTimeSamples()[0])
                    count = max(count, attr.GetNumTimeSamples())
        prim = prim.GetParent()
    return (Usd.TimeCode(min(first)) if first else Usd.TimeCode.Default()), count


def box_cache(*purposes):
    """A bounding-box cache at the default time, counting prims of these purposes."""
    return UsdGeom.BBoxCache(Usd.TimeCode.Default(), list(purposes))


def grown_box(cache, prim, share):
    """``(low, high)``: the prim's world-space bounding box grown on every side by
    ``share`` of its diagonal; None for an empty one."""
    box = cache.ComputeWorldBound(prim).ComputeAlignedRange()
    if box.IsEmpty():
        return None
    low, high = np.array(box.GetMin()), np.array(box.GetMax())
    grow = share * float(np.linalg.norm(high - low))
    return low - grow, high + grow


def world_matrix(prim, time=Usd.TimeCode.Default()):
    """The prim's local-to-world transform as a column-vector ``(4, 4)`` ndarray."""
    return matrix_from_usd(UsdGeom.Xformable(prim).ComputeLocalToWorldTransform(time))


def skinned_meshes(stage, skel_root, time):
    """Skinned points of every mesh bound under ``skel_root`` at ``time``, in the SkelRoot's
    space, through UsdSkel itself (``SkinningQuery.ComputeSkinnedPoints``).

    Returns
    -------
    dict of str to (n, 3) float64 ndarray
        Mesh prim path -> its skinned points, in traversal order.
    """
    cache = UsdSkel.Cache()
    root = UsdSkel.Root(skel_root)
    cache.Populate(root, Usd.TraverseInstanceProxies())
    out = {}
    for binding in cache.ComputeSkelBindings(root, Usd.TraverseInstanceProxies()):
        query = cache.GetSkelQuery(binding.GetSkeleton())
        transforms = query.ComputeSkinningTransforms(time)
        for target in binding.GetSkinningTargets():
            points = UsdGeom.Mesh(target.GetPrim()).GetPointsAttr().Get(time)
            if points is None:
                continue
            points = Vt.Vec3fArray(points)
            if target.ComputeSkinnedPoints(transforms, points, time):
                skeleton_to_root = (np.linalg.inv(world_matrix(skel_root, time))
                                    @ world_matrix(binding.GetSkeleton().GetPrim(), time))
                out[str(target.GetPrim().GetPath())] = transform_points(
                    skeleton_to_root, np.array(points, dtype=np.float64))
    return out


def skinned_points(stage, skel_root, time):
    """The points of :func:`skinned_meshes`, all meshes one after the other, ``(n, 3)``."""
    meshes = list(skinned_meshes(stage, skel_root, time).values())
    return np.concatenate(meshes) if meshes else np.zeros((0, 3))


def posed_frames(stage, mesh_prim, skeleton_prim, count):
    """``count`` evenly spread frames of an animated rig: ``(time, skinned points of
    ``mesh_prim``, joint positions)``, in the SkelRoot's space."""

    query = UsdSkel.Cache().GetSkelQuery(UsdSkel.Skeleton(skeleton_prim))
    start, end = stage.GetStartTimeCode(), stage.GetEndTimeCode()
    times = np.unique(np.round(np.linspace(start, end, max(count, 1)))) if end > start else [start]
    root = UsdSkel.Root.Find(mesh_prim).GetPrim()
    frames = []
    for code in times:
        time = Usd.TimeCode(float(code))
        points = skinned_meshes(stage, root, time).get(str(mesh_prim.GetPath()))
        if points is None:
            raise BadInputError(f"mesh <{mesh_prim.GetPath()}> is not bound to skeleton "
                                f"<{skeleton_prim.GetPath()}>")
        joints = np.array([matrix_from_usd(m)[:3, 3] for m in query.ComputeJointSkelTransforms(time)])
        frames.append((float(code), points, joints))
    return frames
