"""Writing a rig as UsdSkel: SkelRoot, Skeleton, and the mesh bound with SkelBindingAPI.

Layout (see ``shared/docs/usdskel.md``): the mesh's top-level ancestor becomes the
``SkelRoot`` (it stays where it is, its type changes), the ``Skeleton`` is authored beside
the mesh as ``<SkelRoot>/Skel``, and the mesh gets ``SkelBindingAPI`` with
``skel:skeleton``, ``primvars:skel:jointIndices``/``jointWeights`` and
``primvars:skel:geomBindTransform``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pxr import Gf, Sdf, Usd, UsdGeom, UsdSkel, Vt

from ..errors import BadInputError
from .convert import matrices_to_usd, matrix_to_usd, transform_points
from .read import world_matrix

#: Prim types a SkelRoot may replace (they are grouping prims with no data of their own).
GROUPING_TYPES = ("", "Xform", "Scope")


@dataclass(frozen=True)
class RigPaths:
    """Where the rig was authored."""

    skel_root: Sdf.Path
    skeleton: Sdf.Path
    mesh: Sdf.Path


def joint_paths(names, parents):
    """Relative joint paths ("Hips/Spine/Spine1") from leaf names and parents."""
    paths = []
    for name, parent in zip(names, parents):
        paths.append(f"{paths[parent]}/{name}" if parent >= 0 else name)
    return paths


def skel_root_for(mesh_prim):
    """The SkelRoot that will hold the mesh: an existing SkelRoot ancestor, else the mesh's
    top-level ancestor made a SkelRoot.

    Raises
    ------
    BadInputError
        If the mesh is a root prim, or its top-level ancestor is a prim of another kind.
    """
    for ancestor in mesh_prim.GetPath().GetAncestorsRange():
        prim = mesh_prim.GetStage().GetPrimAtPath(ancestor)
        if prim.IsA(UsdSkel.Root):
            return prim
    path = mesh_prim.GetPath()
    if path.GetParentPath() == Sdf.Path.absoluteRootPath:
        raise BadInputError(f"mesh <{path}> is a root prim; put it under an Xform so that a "
                            "SkelRoot can hold it")
    top = mesh_prim.GetStage().GetPrimAtPath(path.GetPrefixes()[0])
    if top.GetTypeName() not in GROUPING_TYPES:
        raise BadInputError(f"<{top.GetPath()}> (a {top.GetTypeName()}) holds mesh <{path}>; only an "
                            "Xform or Scope can become its SkelRoot")
    top.SetTypeName("SkelRoot")
    return top


def _free_child_path(prim, name):
    path = prim.GetPath().AppendChild(name)
    k = 1
    while prim.GetStage().GetPrimAtPath(path) and not prim.GetStage().GetPrimAtPath(path).IsA(UsdSkel.Skeleton):
        path = prim.GetPath().AppendChild(f"{name}{k}")
        k += 1
    return path


def write_rig(stage, mesh_prim, skeleton, weights):
    """Author a skeleton and bind a mesh to it on ``stage`` (at its current edit target).

    Parameters
    ----------
    stage : Usd.Stage
    mesh_prim : Usd.Prim
        The mesh the skeleton was built for.
    skeleton : kinskel_usd.model.Skeleton
        Bind transforms in world space.
    weights : kinskel_usd.model.SkinWeights
        One row per mesh point.

    Returns
    -------
    RigPaths
    """
    root = skel_root_for(mesh_prim)
    root_world = world_matrix(root)
    to_skeleton = np.linalg.inv(root_world)

    skel = UsdSkel.Skeleton.Define(stage, _free_child_path(root, "Skel"))
    bind = to_skeleton @ skeleton.bind_transforms
    local = bind.copy()
    for j, p in enumerate(skeleton.parents):
        if p >= 0:
            local[j] = np.linalg.inv(bind[p]) @ bind[j]
    skel.CreateJointsAttr(Vt.TokenArray(joint_paths(skeleton.names, skeleton.parents)))
    skel.CreateJointNamesAttr(Vt.TokenArray(list(skeleton.names)))
    skel.CreateBindTransformsAttr(matrices_to_usd(bind))
    skel.CreateRestTransformsAttr(matrices_to_usd(local))

    binding = UsdSkel.BindingAPI.Apply(mesh_prim)
    binding.CreateSkeletonRel().SetTargets([skel.GetPath()])
    k = weights.indices.shape[1]
    indices = binding.CreateJointIndicesPrimvar(False, k)
    indices.Set(Vt.IntArray.FromNumpy(weights.indices.astype(np.int32).ravel()))
    values = binding.CreateJointWeightsPrimvar(False, k)
    values.Set(Vt.FloatArray.FromNumpy(weights.weights.astype(np.float32).ravel()))
    mesh_world = world_matrix(mesh_prim)
    binding.CreateGeomBindTransformAttr(matrix_to_usd(to_skeleton @ mesh_world))

    points = np.array(UsdGeom.Mesh(mesh_prim).GetPointsAttr().Get(), dtype=np.float64)
    in_root = transform_points(to_skeleton @ mesh_world, points)
    lo, hi = in_root.min(axis=0), in_root.max(axis=0)
    UsdGeom.Boundable(root).CreateExtentAttr(
        Vt.Vec3fArray([Gf.Vec3f(*lo.tolist()), Gf.Vec3f(*hi.tolist())]))
    return RigPaths(root.GetPath(), skel.GetPath(), mesh_prim.GetPath())


def skinned_points(stage, skel_root, time):
    """Skinned points of every mesh bound under ``skel_root`` at ``time``, in the SkelRoot's
    space, through UsdSkel itself (``SkinningQuery.ComputeSkinnedPoints``)."""
    cache = UsdSkel.Cache()
    root = UsdSkel.Root(skel_root)
    cache.Populate(root, Usd.TraverseInstanceProxies())
    out = []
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
                out.append(transform_points(skeleton_to_root, np.array(points, dtype=np.float64)))
    return np.concatenate(out) if out else np.zeros((0, 3))


def write_animation(stage, skeleton_prim, local, times, *, name="Anim", extent=True):
    """Author a SkelAnimation of joint-local matrices and bind it to the skeleton.

    Parameters
    ----------
    stage : Usd.Stage
    skeleton_prim : Usd.Prim
    local : (f, k, 4, 4) float64 ndarray
        Joint-local matrices per frame, in the Skeleton's joint order (rotation and
        translation only).
    times : (f,) sequence of float
        Time codes of the frames.
    name : str
        Name of the SkelAnimation prim, under the Skeleton.
    extent : bool
        Author a time-sampled extent on the SkelRoot from the skinned points.

    Returns
    -------
    Sdf.Path
    """
    from scipy.spatial.transform import Rotation

    skel = UsdSkel.Skeleton(skeleton_prim)
    anim = UsdSkel.Animation.Define(stage, skeleton_prim.GetPath().AppendChild(name))
    anim.CreateJointsAttr(skel.GetJointsAttr().Get())
    translations = anim.CreateTranslationsAttr()
    rotations = anim.CreateRotationsAttr()
    scales = anim.CreateScalesAttr()
    count = local.shape[1]
    previous = None
    for frame, time in enumerate(times):
        quats = Rotation.from_matrix(local[frame, :, :3, :3]).as_quat()  # x, y, z, w
        if previous is not None:  # keep signs continuous over time
            quats[np.einsum("ij,ij->i", quats, previous) < 0] *= -1
        previous = quats
        translations.Set(Vt.Vec3fArray.FromNumpy(local[frame, :, :3, 3].astype(np.float32)), time)
        rotations.Set(Vt.QuatfArray.FromNumpy(quats.astype(np.float32)), time)
        scales.Set(Vt.Vec3hArray([Gf.Vec3h(1, 1, 1)] * count), time)
    UsdSkel.BindingAPI.Apply(skeleton_prim).CreateAnimationSourceRel().SetTargets([anim.GetPath()])
    root = UsdSkel.Root.Find(skeleton_prim)
    if extent and root:
        attr = UsdGeom.Boundable(root.GetPrim()).CreateExtentAttr()
        for time in times:
            points = skinned_points(stage, root.GetPrim(), time)
            if len(points):
                lo, hi = points.min(axis=0), points.max(axis=0)
                attr.Set(Vt.Vec3fArray([Gf.Vec3f(*lo.tolist()), Gf.Vec3f(*hi.tolist())]), time)
    return anim.GetPath()
