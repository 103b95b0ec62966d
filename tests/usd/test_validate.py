"""kinskel validate: each defect of a small skinned asset is found, naming its prim."""
import pytest
from pxr import Gf, Usd, UsdGeom, UsdSkel, Vt

from kinskel_usd.cli.main import main
from kinskel_usd.usd.validate import validate_stage


def _asset(path, defect=None):
    stage = Usd.Stage.CreateNew(str(path))
    UsdGeom.SetStageUpAxis(stage, "Y")
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    root = UsdSkel.Root.Define(stage, "/Char")
    stage.SetDefaultPrim(root.GetPrim())
    skel = UsdSkel.Skeleton.Define(stage, "/Char/Skel")
    joints = ["Hips", "Hips/Spine", "Hips/Spine/Head"]
    bind = [Gf.Matrix4d(1).SetTranslate(Gf.Vec3d(0, y, 0)) for y in (1, 1.3, 1.6)]
    rest = [bind[0], Gf.Matrix4d(1).SetTranslate(Gf.Vec3d(0, 0.3, 0)),
            Gf.Matrix4d(1).SetTranslate(Gf.Vec3d(0, 0.3, 0))]
    if defect == "leaf names":
        joints = ["Hips", "Hips/Spine", "Hips/Spine/Spine"]
    if defect == "joint path":
        joints = ["mixamorig:Hips", "mixamorig:Hips/Spine", "mixamorig:Hips/Spine/Head"]
    if defect == "order":
        joints = ["Hips/Spine", "Hips", "Hips/Spine/Head"]
    if defect == "bind count":
        bind = bind[:2]
    if defect == "mirrored":
        bind[1] = Gf.Matrix4d(-1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 1.3, 0, 1)
    if defect == "rest":
        rest[2] = Gf.Matrix4d(1).SetTranslate(Gf.Vec3d(0, 0.5, 0))
    skel.CreateJointsAttr(joints)
    skel.CreateBindTransformsAttr(Vt.Matrix4dArray(bind))
    skel.CreateRestTransformsAttr(Vt.Matrix4dArray(rest))
    mesh = UsdGeom.Mesh.Define(stage, "/Char/Body")
    mesh.CreatePointsAttr([(0, 1, 0), (0.1, 1.3, 0), (0, 1.6, 0.1), (0.1, 1.0, 0.1)])
    mesh.CreateFaceVertexCountsAttr([3, 3])
    mesh.CreateFaceVertexIndicesAttr([0, 1, 2, 0, 2, 3])
    if defect == "no binding api":
        UsdGeom.PrimvarsAPI(mesh).CreatePrimvar("skel:jointIndices", Sdf_int_array(), "vertex", 1).Set([0, 1, 2, 0])
    else:
        binding = UsdSkel.BindingAPI.Apply(mesh.GetPrim())
        binding.CreateSkeletonRel().SetTargets([skel.GetPath()])
        indices = [0, 0, 1, 0, 2, 0, 0, 0]
        weights = [1, 0, 1, 0, 1, 0, 1, 0]
        if defect == "range":
            indices[2] = 7
        if defect == "normalisation":
            weights[2] = 0.5
        binding.CreateJointIndicesPrimvar(False, 2).Set(indices)
        binding.CreateJointWeightsPrimvar(False, 1 if defect == "element size" else 2).Set(weights)
        if defect == "interpolation":
            binding.GetJointWeightsPrimvar().SetInterpolation("constant")
        binding.CreateGeomBindTransformAttr(Gf.Matrix4d(1))
    anim = UsdSkel.Animation.Define(stage, "/Char/Skel/Anim")
    anim.CreateJointsAttr(joints)
    count = 2 if defect == "animation" else 3
    anim.CreateTranslationsAttr([Gf.Vec3f(0, 0.3, 0)] * count)
    anim.CreateRotationsAttr([Gf.Quatf(1, 0, 0, 0)] * 3)
    anim.CreateScalesAttr([Gf.Vec3h(1, 1, 1)] * 3)
    UsdSkel.BindingAPI.Apply(skel.GetPrim()).CreateAnimationSourceRel().SetTargets([anim.GetPath()])
    stage.GetRootLayer().Save()
    return path


def Sdf_int_array():
    from pxr import Sdf

    return Sdf.ValueTypeNames.IntArray


def test_a_clean_asset_passes(tmp_path, capsys):
    path = _asset(tmp_path / "clean.usda")
    assert main(["validate", str(path)]) == 0
    assert "0 error(s), 0 warning(s)" in capsys.readouterr().out


@pytest.mark.parametrize("defect, prim, message, code", [
    ("leaf names", "/Char/Skel", "leaf joint names must be unique", 1),
    ("joint path", "/Char/Skel", "identifiers", 1),
    ("order", "/Char/Skel", "joint order", 1),
    ("bind count", "/Char/Skel", "bindTransforms must have one matrix per joint", 1),
    ("mirrored", "/Char/Skel", "mirrored", 1),
    ("rest", "/Char/Skel", "do not compose to bindTransforms", 0),
    ("range", "/Char/Body", "joint indices outside", 1),
    ("normalisation", "/Char/Body", "do not sum to 1", 1),
    ("element size", "/Char/Body", "elementSize differ", 1),
    ("interpolation", "/Char/Body", "interpolations differ", 1),
    ("animation", "/Char/Skel/Anim", "translations at", 1),
    ("no binding api", "/Char/Body", "SkelBindingAPI is not applied", 1),
])
def test_each_defect_is_reported_on_its_prim(defect, prim, message, code, tmp_path, capsys):
    path = _asset(tmp_path / "bad.usda", defect)
    assert main(["validate", str(path)]) == code
    out = capsys.readouterr().out
    assert any(f"<{prim}>" in line and message in line for line in out.splitlines()), out


def test_strict_fails_on_warnings_and_every_written_file_is_clean(tmp_path):
    path = _asset(tmp_path / "rest.usda", "rest")
    assert main(["--quiet", "validate", str(path), "--strict"]) == 1
    assert main(["--quiet", "sample", "-o", str(tmp_path)]) == 0
    assert main(["--quiet", "rig", str(tmp_path / "humanoid.usda"), "-o", str(tmp_path / "r.usdz")]) == 0
    assert not validate_stage(Usd.Stage.Open(str(tmp_path / "r.usdz")), usdz=True)
