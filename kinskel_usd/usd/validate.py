"""Checking UsdSkel assets: usd-core's own validators plus the skeleton rules they miss.

Any file, not only ours. Each problem is a :class:`Problem` naming the prim; errors make a
file fail, warnings do not.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pxr import Sdf, Tf, Usd, UsdGeom, UsdSkel, UsdValidation

from ..errors import KinskelError
from ..skeleton_tree import forward_kinematics
from .convert import matrix_from_usd
from .query import sampled_at
from .read import stage_name

#: Joint weights of a point may sum to 1 within this.
WEIGHT_SUM_TOLERANCE = 1e-3
#: Rest transforms composed down the hierarchy match the bind transforms within this.
REST_BIND_TOLERANCE = 1e-4


@dataclass(frozen=True)
class Problem:
    """One finding: ``severity`` is "error" or "warning"."""

    severity: str
    prim: str
    message: str

    def line(self):
        return f"{self.severity}: <{self.prim}> {self.message}"


def validate_stage(stage, *, usdz=False):
    """All problems found on a stage, errors first."""
    problems = _stock(stage, usdz)
    for prim in Usd.PrimRange.Stage(stage, Usd.TraverseInstanceProxies()):
        if prim.IsA(UsdSkel.Skeleton):
            problems += _skeleton(prim)
        if prim.IsA(UsdSkel.Animation):
            problems += _animation(prim)
        if prim.IsA(UsdGeom.Mesh) and prim.HasAPI(UsdSkel.BindingAPI):
            problems += _binding(prim)
        elif prim.IsA(UsdGeom.Mesh) and any(
                a.GetName().startswith("primvars:skel:") for a in prim.GetAttributes()):
            problems.append(Problem("error", str(prim.GetPath()), "has skel primvars but "
                                    "SkelBindingAPI is not applied"))
    problems += _skinning(stage)
    return sorted(problems, key=lambda p: p.severity != "error")


def authored_rig(stage, skeleton_path, meshes):
    """Raise if what a rig just authored, its Skeleton and the bindings of the meshes it
    bound, fails the checks (before its file is written, so that such a rig never is)."""
    problems = _skeleton(stage.GetPrimAtPath(skeleton_path))
    for prim in meshes:
        problems += _binding(prim)
    _raise_errors(stage, problems, "the rig")


def authored_animation(stage, path):
    """Raise if the SkelAnimation at ``path``, just authored, fails the checks (before its
    file is written)."""
    _raise_errors(stage, _animation(stage.GetPrimAtPath(path)), "the animation")


def _raise_errors(stage, problems, what):
    errors = [p for p in problems if p.severity == "error"]
    if errors:
        raise KinskelError(f"{stage_name(stage)}: {what} as authored fails its own checks "
                           f"({errors[0].line()}); nothing was written")


def _stock(stage, usdz):
    registry = UsdValidation.ValidationRegistry()
    names = [m.name for m in registry.GetAllValidatorMetadata()
             if usdz or "usdz" not in m.name.lower() and "arkit" not in m.name.lower()]
    context = UsdValidation.ValidationContext(registry.GetOrLoadValidatorsByName(sorted(names)))
    out = []
    for error in context.Validate(stage):
        severity = "error" if error.GetType() == UsdValidation.ValidationErrorType.Error else "warning"
        if error.GetType() == UsdValidation.ValidationErrorType.Info:
            continue
        sites = [str(s.GetPrim().GetPath()) if s.IsPrim() else str(s.GetProperty().GetPath())
                 if s.IsProperty() else "/" for s in error.GetSites()]
        validator = error.GetValidator()
        name = validator.GetMetadata().name if validator else "usd"
        out.append(Problem(severity, sites[0] if sites else "/", f"{error.GetMessage()} ({name})"))
    return out


def _joint_problems(path, joints):
    bad = []
    for joint in joints:
        elements = joint.split("/")
        if not Sdf.Path.IsValidPathString(joint) or not all(Sdf.Path.IsValidIdentifier(e) for e in elements):
            bad.append(joint)
    out = []
    if bad:
        out.append(Problem("error", path, f"joint paths must be made of identifiers: {bad[:4]}"))
    if len(set(joints)) != len(joints):
        out.append(Problem("error", path, "joint paths repeat"))
    leaves = [j.split("/")[-1] for j in joints]
    repeated = sorted({n for n in leaves if leaves.count(n) > 1})
    if repeated:
        out.append(Problem("error", path, f"leaf joint names must be unique (Blender names bones "
                                          f"by them): {repeated[:4]}"))
    return out


def _skeleton(prim):
    path = str(prim.GetPath())
    skel = UsdSkel.Skeleton(prim)
    joints = list(skel.GetJointsAttr().Get() or [])
    if not joints:
        return [Problem("error", path, "has no joints")]
    out = _joint_problems(path, joints)
    ok, why = UsdSkel.Topology(joints).Validate()
    if not ok:
        return out + [Problem("error", path, f"joint order: {why}")]
    binds = skel.GetBindTransformsAttr().Get()
    rests = skel.GetRestTransformsAttr().Get()
    for name, values in (("bindTransforms", binds), ("restTransforms", rests)):
        if values is None or len(values) != len(joints):
            out.append(Problem("error", path, f"{name} must have one matrix per joint "
                                              f"({len(joints)}), has {0 if values is None else len(values)}"))
    if any(p.severity == "error" for p in out):
        return out
    bind = np.array([matrix_from_usd(m) for m in binds])
    rest = np.array([matrix_from_usd(m) for m in rests])
    det = np.linalg.det(bind[:, :3, :3])
    if (det <= 0).any():
        out.append(Problem("error", path, f"{int((det <= 0).sum())} bind matrices are mirrored or "
                                          "singular (Blender drops the animation)"))
    topology = UsdSkel.Topology(joints)
    world = forward_kinematics(rest, [topology.GetParent(j) for j in range(len(joints))])
    if np.abs(world - bind).max() > REST_BIND_TOLERANCE * max(1.0, np.abs(bind[:, :3, 3]).max()):
        out.append(Problem("warning", path, "restTransforms do not compose to bindTransforms "
                                            "(the rest pose is not the bind pose)"))
    return out


def _animation(prim):
    path = str(prim.GetPath())
    anim = UsdSkel.Animation(prim)
    joints = list(anim.GetJointsAttr().Get() or [])
    out = _joint_problems(path, joints) if joints else [Problem("error", path, "has no joints")]
    attributes = {"translations": anim.GetTranslationsAttr(), "rotations": anim.GetRotationsAttr(),
                  "scales": anim.GetScalesAttr()}
    for name, attr in attributes.items():
        if not attr.HasAuthoredValue():
            out.append(Problem("warning", path, f"{name} not authored"))
            continue
        times = attr.GetTimeSamples() or [Usd.TimeCode.Default()]
        for time in times[:: max(1, len(times) // 50)]:
            value = attr.Get(time)
            if value is None or len(value) != len(joints):
                out.append(Problem("error", path, f"{name} at {time} has "
                                                  f"{0 if value is None else len(value)} values for "
                                                  f"{len(joints)} joints"))
                break
            if not np.isfinite(np.array(value, dtype=float)).all():
                out.append(Problem("error", path, f"{name} at {time} is not finite"))
                break
    return out


def _binding(prim):
    path = str(prim.GetPath())
    binding = UsdSkel.BindingAPI(prim)
    out = []
    targets = binding.GetSkeletonRel().GetTargets() if binding.GetSkeletonRel() else []
    skeleton = UsdSkel.Skeleton(prim.GetStage().GetPrimAtPath(targets[0])) if targets else None
    if skeleton is None:
        inherited = binding.GetInheritedSkeleton()
        skeleton = inherited if inherited else None
    if not skeleton:
        return [Problem("error", path, "is bound but no skel:skeleton resolves")]
    joints = binding.GetJointsAttr().Get() or skeleton.GetJointsAttr().Get() or []
    indices, weights = binding.GetJointIndicesPrimvar(), binding.GetJointWeightsPrimvar()
    if not indices or not weights or not indices.HasValue() or not weights.HasValue():
        return [Problem("error", path, "jointIndices or jointWeights missing")]
    if indices.GetInterpolation() != weights.GetInterpolation():
        out.append(Problem("error", path, "jointIndices and jointWeights interpolations differ"))
    size = indices.GetElementSize()
    if size != weights.GetElementSize():
        out.append(Problem("error", path, "jointIndices and jointWeights elementSize differ"))
    index = np.array(indices.Get())
    weight = np.array(weights.Get(), dtype=float)
    if len(index) != len(weight):
        return out + [Problem("error", path, "jointIndices and jointWeights lengths differ")]
    points = UsdGeom.Mesh(prim).GetPointsAttr().Get(sampled_at(prim)) or []
    expected = size * (len(points) if indices.GetInterpolation() == UsdGeom.Tokens.vertex else 1)
    if len(index) != expected:
        out.append(Problem("error", path, f"{len(index)} influences for {expected // max(size, 1)} "
                                          f"points of {size}"))
        return out
    if len(index) and (index.min() < 0 or index.max() >= len(joints)):
        out.append(Problem("error", path, f"joint indices outside 0..{len(joints) - 1}"))
    if not np.isfinite(weight).all() or (weight < 0).any():
        out.append(Problem("error", path, "negative or non-finite joint weights"))
    elif len(weight):
        sums = weight.reshape(-1, size).sum(axis=1)
        off = np.abs(sums - 1) > WEIGHT_SUM_TOLERANCE
        if off.any():
            out.append(Problem("error", path, f"{int(off.sum())} points' weights do not sum to 1"))
    if not binding.GetGeomBindTransformAttr().HasAuthoredValue():
        out.append(Problem("warning", path, "no primvars:skel:geomBindTransform authored"))
    return out


def _skinning(stage):
    out = []
    cache = UsdSkel.Cache()
    for prim in stage.Traverse():
        if not prim.IsA(UsdSkel.Root):
            continue
        root = UsdSkel.Root(prim)
        cache.Populate(root, Usd.TraverseInstanceProxies())
        for binding in cache.ComputeSkelBindings(root, Usd.TraverseInstanceProxies()):
            query = cache.GetSkelQuery(binding.GetSkeleton())
            if not query:  # an invalid skeleton: reported with the Skeleton
                continue
            time = stage.GetStartTimeCode() if stage.HasAuthoredTimeCodeRange() else Usd.TimeCode.Default()
            for target in binding.GetSkinningTargets():
                where = str(target.GetPrim().GetPath())
                points = UsdGeom.Mesh(target.GetPrim()).GetPointsAttr().Get(sampled_at(target.GetPrim()))
                if points is None:
                    continue
                points = type(points)(points)
                try:
                    transforms = query.ComputeSkinningTransforms(time)
                    ok = target.ComputeSkinnedPoints(transforms, points, time)
                except Tf.ErrorException:
                    ok = False
                if not ok or not np.isfinite(np.array(points, dtype=float)).all():
                    out.append(Problem("error", where, "skinning does not evaluate to finite points"))
    return out
