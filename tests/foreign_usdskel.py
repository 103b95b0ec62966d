"""A UsdSkel file as other tools write them, not as kinskel does: joint paths of their own,
the mesh's own ``skel:joints`` in another order than the skeleton's, six influences per
point (four of them empty), a ``geomBindTransform``, a rigidly bound prop (one joint for the whole prim), the
skeleton moved off the origin, Z up, and an animation of rotations, translations and scales
over a few frames."""
import numpy as np
from pxr import Gf, Usd, UsdGeom, UsdSkel, Vt

JOINTS = ("hip", "hip/knee", "hip/knee/ankle")
FRAMES = 4


def _box(lo, hi, rows=6):
    """A closed box mesh split into ``rows`` bands along Z, points ``(n, 3)``, quads."""
    zs = np.linspace(lo[2], hi[2], rows + 1)
    ring = [(lo[0], lo[1]), (hi[0], lo[1]), (hi[0], hi[1]), (lo[0], hi[1])]
    points = [(x, y, z) for z in zs for x, y in ring]
    quads = []
    for r in range(rows):
        for k in range(4):
            a, b = r * 4 + k, r * 4 + (k + 1) % 4
            quads.append((a, b, b + 4, a + 4))
    top = len(zs) - 1
    quads += [(3, 2, 1, 0), (top * 4, top * 4 + 1, top * 4 + 2, top * 4 + 3)]
    return np.array(points, dtype=np.float64), np.array(quads)


def write_foreign_usdskel(path):
    """Write the file; returns its path."""
    stage = Usd.Stage.CreateNew(str(path))
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z)
    UsdGeom.SetStageMetersPerUnit(stage, 0.01)
    stage.SetStartTimeCode(1)
    stage.SetEndTimeCode(FRAMES)
    stage.SetFramesPerSecond(30)
    root = UsdSkel.Root.Define(stage, "/Character")
    stage.SetDefaultPrim(root.GetPrim())
    skeleton = UsdSkel.Skeleton.Define(stage, "/Character/Rig")
    UsdGeom.Xformable(skeleton).AddTranslateOp().Set(Gf.Vec3d(20, 5, 0))
    skeleton.CreateJointsAttr(list(JOINTS))
    local = [Gf.Matrix4d(1).SetTranslate(Gf.Vec3d(0, 0, 90)),
             Gf.Matrix4d(1).SetTranslate(Gf.Vec3d(0, 0, -45)),
             Gf.Matrix4d(1).SetTranslate(Gf.Vec3d(0, 0, -40))]
    world = [local[0], local[1] * local[0], local[2] * local[1] * local[0]]
    skeleton.CreateBindTransformsAttr(Vt.Matrix4dArray(world))
    skeleton.CreateRestTransformsAttr(Vt.Matrix4dArray(local))

    points, quads = _box((-6, -6, 8), (6, 6, 92), rows=12)
    mesh = UsdGeom.Mesh.Define(stage, "/Character/Leg")
    geom_bind = Gf.Matrix4d(1).SetTranslate(Gf.Vec3d(0, 0, -2))  # points authored 2 units up
    mesh.CreatePointsAttr(Vt.Vec3fArray.FromNumpy((points + [0, 0, 2]).astype(np.float32)))
    mesh.CreateFaceVertexCountsAttr([4] * len(quads))
    mesh.CreateFaceVertexIndicesAttr(quads.ravel().tolist())
    binding = UsdSkel.BindingAPI.Apply(mesh.GetPrim())
    binding.CreateSkeletonRel().SetTargets([skeleton.GetPath()])
    mesh_joints = ["hip/knee/ankle", "hip", "hip/knee"]  # the mesh's own order
    binding.CreateJointsAttr(mesh_joints)
    z = points[:, 2]
    knee_share = np.clip((70 - z) / 40, 0, 1)  # thigh above 70, shin below 30 … blended
    ankle_share = np.clip((25 - z) / 15, 0, 1)
    first = np.where(ankle_share > 0, 0, 1)  # ankle, else hip
    first_weight = np.where(ankle_share > 0, ankle_share, 1 - knee_share)
    # six influences per point, the four empty ones first: a viewer that keeps the first
    # four of the file's order (three.js skins with four) would drop the real ones
    indices = np.stack([np.zeros(len(z), int)] * 4 + [first, np.full(len(z), 2)], axis=1)
    weights = np.stack([np.zeros(len(z))] * 4 + [first_weight, 1 - first_weight], axis=1)
    binding.CreateJointIndicesPrimvar(False, 6).Set(Vt.IntArray(indices.ravel().tolist()))
    binding.CreateJointWeightsPrimvar(False, 6).Set(Vt.FloatArray(weights.ravel().tolist()))
    binding.CreateGeomBindTransformAttr(geom_bind)

    prop_points, prop_quads = _box((-3, 5, 40), (3, 9, 46), rows=1)
    prop = UsdGeom.Mesh.Define(stage, "/Character/KneePad")
    prop.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(prop_points.astype(np.float32)))
    prop.CreateFaceVertexCountsAttr([4] * len(prop_quads))
    prop.CreateFaceVertexIndicesAttr(prop_quads.ravel().tolist())
    rigid = UsdSkel.BindingAPI.Apply(prop.GetPrim())
    rigid.CreateSkeletonRel().SetTargets([skeleton.GetPath()])
    rigid.CreateJointIndicesPrimvar(True, 1).Set(Vt.IntArray([1]))
    rigid.CreateJointWeightsPrimvar(True, 1).Set(Vt.FloatArray([1.0]))

    animation = UsdSkel.Animation.Define(stage, "/Character/Rig/Kick")
    animation.CreateJointsAttr(["hip/knee", "hip"])  # a subset, in its own order
    for frame in range(1, FRAMES + 1):
        bend = Gf.Rotation(Gf.Vec3d(1, 0, 0), 25.0 * frame)
        sway = Gf.Rotation(Gf.Vec3d(0, 1, 0), -8.0 * frame)
        animation.CreateRotationsAttr().Set(
            Vt.QuatfArray([Gf.Quatf(bend.GetQuat()), Gf.Quatf(sway.GetQuat())]), frame)
        animation.CreateTranslationsAttr().Set(
            Vt.Vec3fArray([Gf.Vec3f(0, 0, -45), Gf.Vec3f(0, 2.0 * frame, 90)]), frame)
        animation.CreateScalesAttr().Set(
            Vt.Vec3hArray([Gf.Vec3h(1, 1, 1), Gf.Vec3h(1, 1, 1 + 0.05 * frame)]), frame)
    UsdSkel.BindingAPI.Apply(skeleton.GetPrim()).CreateAnimationSourceRel().SetTargets(
        [animation.GetPath()])
    loose = UsdGeom.Mesh.Define(stage, "/Character/Stand")  # bound to nothing
    stand_points, stand_quads = _box((-15, -15, -3), (15, 15, 0), rows=1)
    loose.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(stand_points.astype(np.float32)))
    loose.CreateFaceVertexCountsAttr([4] * len(stand_quads))
    loose.CreateFaceVertexIndicesAttr(stand_quads.ravel().tolist())
    stage.GetRootLayer().Save()
    return path
