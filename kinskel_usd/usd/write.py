"""Writing a rig as UsdSkel: SkelRoot, Skeleton, and the mesh bound with SkelBindingAPI.

Layout (see ``shared/docs/usdskel.md``): the mesh's ancestor that holds the character
(:func:`skel_root_path`) becomes the ``SkelRoot`` (it stays where it is, its type
changes), the ``Skeleton`` is authored as ``<SkelRoot>/Skel``, and the mesh gets
``SkelBindingAPI`` with
``skel:skeleton``, ``primvars:skel:jointIndices``/``jointWeights`` and
``primvars:skel:geomBindTransform``.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from pxr import Gf, Kind, Sdf, Usd, UsdGeom, UsdSkel, Vt

from ..errors import BadInputError
from ..skeleton_tree import local_from_world
from .convert import matrices_to_usd, matrix_from_usd, matrix_to_usd, transform_points
from .query import box_cache, grown_box, sampled_at, skinned_points, world_matrix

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


def skel_root_path(mesh_prim):
    """Where the SkelRoot holding the mesh is or will be: an existing SkelRoot ancestor,
    else the asset's root in the model hierarchy (the ancestor of kind ``component``),
    else the highest ancestor that holds the character alone: the mesh's top-level
    ancestor, or, in a scene (``/World/Chars/Hero/Body`` beside ``/World/Props``), the
    highest one below it whose meshes all reach into the body's bounding box; never a
    ``group`` or ``assembly`` (a scene's grouping, not the character).

    Raises
    ------
    BadInputError
        If the mesh is a root prim, or that ancestor is a prim of another kind.
    """
    stage = mesh_prim.GetStage()
    for ancestor in mesh_prim.GetPath().GetAncestorsRange():
        if stage.GetPrimAtPath(ancestor).IsA(UsdSkel.Root):
            return ancestor
    path = mesh_prim.GetPath()
    if path.GetParentPath() == Sdf.Path.absoluteRootPath:
        raise BadInputError(f"mesh <{path}> is a root prim; put it under an Xform so that a "
                            "SkelRoot can hold it (from Maya: group it, or export with a "
                            "root prim: Create Root Prim)")
    holder = _character_holder(mesh_prim)
    top = stage.GetPrimAtPath(holder)
    if top.GetTypeName() not in GROUPING_TYPES:
        raise BadInputError(f"<{top.GetPath()}> (a {top.GetTypeName()}) holds mesh <{path}>; only an "
                            "Xform or Scope can become its SkelRoot")
    return top.GetPath()


#: A mesh reaching this far (a share of the body's size) outside the body's bounding box
#: is still the character's (hair, a cape, a floor under the feet).
CHARACTER_REACH = 0.1


def _character_holder(mesh_prim):
    """The mesh's ancestor of kind ``component``; else the highest ancestor of the mesh
    below any ``group`` (its top-level one at most) under which every mesh overlaps the
    body's bounding box, grown by ``CHARACTER_REACH`` of its size."""
    stage = mesh_prim.GetStage()
    ancestors = mesh_prim.GetPath().GetPrefixes()[:-1]  # the top-level one first
    kinds = [Usd.ModelAPI(stage.GetPrimAtPath(a)) for a in ancestors]
    for ancestor, model in zip(ancestors, kinds):
        if model.IsKind(Kind.Tokens.component, Usd.ModelAPI.KindValidationNone):
            return ancestor
    groups = [k for k, model in enumerate(kinds)
              if model.IsKind(Kind.Tokens.group, Usd.ModelAPI.KindValidationNone)]
    ancestors = ancestors[groups[-1] + 1:] if groups else ancestors
    if not ancestors:
        return mesh_prim.GetPath().GetParentPath()
    cache = box_cache(UsdGeom.Tokens.default_, UsdGeom.Tokens.render, UsdGeom.Tokens.proxy)
    body = grown_box(cache, mesh_prim, CHARACTER_REACH)
    if body is None:
        return ancestors[0]
    for ancestor in ancestors:
        others = [p for p in Usd.PrimRange(stage.GetPrimAtPath(ancestor))
                  if p.IsA(UsdGeom.Mesh) and p != mesh_prim]
        if all(_overlaps(grown_box(cache, p, 0.0), body) for p in others):
            return ancestor
    return mesh_prim.GetPath().GetParentPath()


def _overlaps(box, body):
    if box is None:
        return True  # nothing to say it lies elsewhere
    return bool((box[0] <= body[1]).all() and (box[1] >= body[0]).all())


def skel_root_for(mesh_prim):
    """The SkelRoot prim that holds the mesh, made one if needed (see :func:`skel_root_path`)."""
    root = mesh_prim.GetStage().GetPrimAtPath(skel_root_path(mesh_prim))
    if not root.IsA(UsdSkel.Root):
        root.SetTypeName("SkelRoot")
    return root


def _free_child_path(prim, name):
    path = prim.GetPath().AppendChild(name)
    k = 1
    while prim.GetStage().GetPrimAtPath(path) and not prim.GetStage().GetPrimAtPath(path).IsA(UsdSkel.Skeleton):
        path = prim.GetPath().AppendChild(f"{name}{k}")
        k += 1
    return path


def write_rig(stage, mesh_prim, skeleton, weights, *, others=()):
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
    others : sequence of (Usd.Prim, SkinWeights)
        More meshes under the same SkelRoot to bind to the skeleton (clothes, eyes, hair).

    Returns
    -------
    RigPaths
    """
    root = skel_root_for(mesh_prim)
    to_skeleton = np.linalg.inv(world_matrix(root))

    skel = UsdSkel.Skeleton.Define(stage, _free_child_path(root, "Skel"))
    bind = to_skeleton @ skeleton.bind_transforms
    local = local_from_world(bind, skeleton.parents)
    skel.CreateJointsAttr(Vt.TokenArray(joint_paths(skeleton.names, skeleton.parents)))
    skel.CreateJointNamesAttr(Vt.TokenArray(list(skeleton.names)))
    skel.CreateBindTransformsAttr(matrices_to_usd(bind))
    skel.CreateRestTransformsAttr(matrices_to_usd(local))

    bounds = []
    for prim, prim_weights in [(mesh_prim, weights), *others]:
        bounds.append(bind_mesh(prim, skel.GetPath(), to_skeleton, prim_weights))
    bounds = np.concatenate(bounds)
    UsdGeom.Boundable(root).CreateExtentAttr(Vt.Vec3fArray(
        [Gf.Vec3f(*bounds.min(axis=0).tolist()), Gf.Vec3f(*bounds.max(axis=0).tolist())]))
    return RigPaths(root.GetPath(), skel.GetPath(), mesh_prim.GetPath())


def bind_mesh(prim, skeleton_path, to_skeleton, weights):
    """Apply SkelBindingAPI to a mesh with its influences; returns its points in skeleton space.

    Typeless prims between the SkelRoot and the mesh become Scopes: UsdSkel does not look
    for bindings below a prim without a type.
    """
    stage = prim.GetStage()
    for ancestor in prim.GetPath().GetParentPath().GetAncestorsRange():
        holder = stage.GetPrimAtPath(ancestor)
        if holder.IsA(UsdSkel.Root):
            break
        if not holder.GetTypeName():
            holder.SetTypeName("Scope")
            warnings.warn(f"typeless prim <{ancestor}> became a Scope so that UsdSkel finds the "
                          "meshes under it")
    binding = UsdSkel.BindingAPI.Apply(prim)
    before = [t for t in binding.GetSkeletonRel().GetTargets() if t != skeleton_path]
    if before:
        warnings.warn(f"mesh <{prim.GetPath()}> was bound to <{before[0]}>; now bound to "
                      f"<{skeleton_path}>")
    binding.CreateSkeletonRel().SetTargets([skeleton_path])
    order = binding.GetJointsAttr()
    if order.HasAuthoredValue():  # another rig's joint order for the indices: ours now
        order.Set(UsdSkel.Skeleton(stage.GetPrimAtPath(skeleton_path)).GetJointsAttr().Get())
    k = weights.indices.shape[1]
    binding.CreateJointIndicesPrimvar(False, k).Set(
        Vt.IntArray.FromNumpy(weights.indices.astype(np.int32).ravel()))
    binding.CreateJointWeightsPrimvar(False, k).Set(
        Vt.FloatArray.FromNumpy(weights.weights.astype(np.float32).ravel()))
    time = sampled_at(prim)  # the mesh as the rig read it
    geom_bind = to_skeleton @ world_matrix(prim, time)
    binding.CreateGeomBindTransformAttr(matrix_to_usd(geom_bind))
    points = np.array(UsdGeom.Mesh(prim).GetPointsAttr().Get(time), dtype=np.float64)
    return transform_points(geom_bind, points)



def write_animation(stage, skeleton_prim, local, times, *, name="Anim", extent=True,
                    world=None):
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
        Author a time-sampled extent on the SkelRoot: from the skinned points, or, given
        ``world`` (the joints' skeleton-space matrices per frame, for long clips), from the
        joints' box grown by how far the bound points reach from their nearest joint.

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
    frames, count = local.shape[:2]
    quats = Rotation.from_matrix(local[:, :, :3, :3].reshape(-1, 3, 3)).as_quat().reshape(frames, count, 4)
    # keep quaternion signs continuous over time: flip where a frame turns away from the last
    if frames > 1:
        turned = np.einsum("fkq,fkq->fk", quats[1:], quats[:-1]) < 0
        flips = np.cumsum(turned, axis=0) % 2 == 1
        quats[1:][flips] *= -1
    quats = quats.astype(np.float32)  # x, y, z, w: the layout of Vt.QuatfArray
    moves = local[:, :, :3, 3].astype(np.float32)
    unit = Vt.Vec3hArray([Gf.Vec3h(1, 1, 1)] * count)
    for frame, time in enumerate(times):
        translations.Set(Vt.Vec3fArray.FromNumpy(moves[frame]), time)
        rotations.Set(Vt.QuatfArray.FromNumpy(quats[frame]), time)
        scales.Set(unit, time)
    UsdSkel.BindingAPI.Apply(skeleton_prim).CreateAnimationSourceRel().SetTargets([anim.GetPath()])
    root = UsdSkel.Root.Find(skeleton_prim)
    if extent and root:
        attr = UsdGeom.Boundable(root.GetPrim()).CreateExtentAttr()
        reach = _reach_from_joints(stage, root.GetPrim(), skel) if world is not None else None
        for frame, time in enumerate(times):
            if world is None:
                points = skinned_points(stage, root.GetPrim(), time)
                if not len(points):
                    continue
                lo, hi = points.min(axis=0), points.max(axis=0)
            else:
                joints = world[frame, :, :3, 3]
                lo, hi = joints.min(axis=0) - reach, joints.max(axis=0) + reach
            attr.Set(Vt.Vec3fArray([Gf.Vec3f(*lo.tolist()), Gf.Vec3f(*hi.tolist())]), time)
    return anim.GetPath()


def _reach_from_joints(stage, root, skel):
    """How far the bound points reach from their nearest joint in the bind pose."""
    from scipy.spatial import cKDTree

    binds = np.array([matrix_from_usd(m) for m in skel.GetBindTransformsAttr().Get()])
    tree = cKDTree(binds[:, :3, 3])
    reach = 0.0
    for prim in Usd.PrimRange(root):
        if prim.HasAPI(UsdSkel.BindingAPI) and prim.IsA(UsdGeom.Mesh):
            binding = UsdSkel.BindingAPI(prim)
            geom_bind = matrix_from_usd(binding.GetGeomBindTransformAttr().Get() or Gf.Matrix4d(1))
            points = transform_points(geom_bind, np.array(
                UsdGeom.Mesh(prim).GetPointsAttr().Get(sampled_at(prim)), float))
            reach = max(reach, float(tree.query(points)[0].max()))
    return reach


def set_playback(stage, start, end, fps=None):
    """Author start/end time codes (and the rate) on the stage's edit target layer.

    Stage metadata lives on layers; authoring it on the edit target (not always the root
    layer) keeps a pipeline's rig or animation layer self-describing.
    """
    layer = stage.GetEditTarget().GetLayer()
    layer.startTimeCode, layer.endTimeCode = float(start), float(end)
    if fps is not None:
        layer.timeCodesPerSecond = layer.framesPerSecond = float(fps)
    else:
        if not layer.HasTimeCodesPerSecond():
            layer.timeCodesPerSecond = 24.0
        if not layer.HasFramesPerSecond():
            layer.framesPerSecond = 24.0
