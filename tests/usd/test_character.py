"""A whole character: the body and its other meshes bound to one skeleton."""
import numpy as np
import pytest
import trimesh
from pxr import Gf, Usd, UsdGeom, UsdSkel, Vt

import kinskel_usd
from kinskel_usd.mesh_files import MeshPart
from kinskel_usd.model import PolygonMesh
from kinskel_usd.motion.pose import turned_pose
from kinskel_usd.sample import sample_humanoid
from kinskel_usd.usd.asset import build_asset, define_mesh
from usdcheck import assert_valid_usdskel


def _part(name, mesh):
    faces = np.asarray(mesh.faces)
    return MeshPart(name, PolygonMesh(np.asarray(mesh.vertices), np.full(len(faces), 3), faces.ravel()))


@pytest.fixture(scope="module")
def character(tmp_path_factory):
    body, markers, truth = sample_humanoid()
    stage = Usd.Stage.CreateInMemory()
    build_asset(stage, "Char", [MeshPart("Body", body)], markers, up_axis="Y", meters_per_unit=1)
    eye = trimesh.creation.icosphere(2, radius=0.012)
    eye.apply_translation(truth["Head"] + [0.03, 0.06, 0.07])  # a loose eyeball in the face
    belt = trimesh.creation.annulus(r_min=0.14, r_max=0.15, height=0.04)
    belt.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0]))
    belt.apply_translation(truth["Hips"] + [0, 0.05, 0])
    define_mesh(stage, "/Char/Eye", _part("Eye", eye))
    define_mesh(stage, "/Char/Clothes/Belt", _part("Belt", belt))
    stage.DefinePrim("/Prop", "Xform")
    define_mesh(stage, "/Prop/Box", _part("Box", trimesh.creation.box(extents=(0.1, 0.1, 0.1))))
    with pytest.warns(UserWarning) as caught:
        result = kinskel_usd.rig(stage)
    path = tmp_path_factory.mktemp("character") / "character.usda"
    stage.GetRootLayer().Export(str(path))
    return stage, result, truth, [str(w.message) for w in caught], path


def test_the_largest_closed_mesh_is_the_body_and_the_choice_is_reported(character):
    _, result, _, messages, _ = character
    assert result.mesh_path == "/Char/Body"
    assert "largest closed mesh of 4" in result.report["body_choice"]
    assert any("body mesh: </Char/Body>" in m for m in messages)
    assert result.report["bound_meshes"] == ["/Char/Body", "/Char/Eye", "/Char/Clothes/Belt"]
    assert result.report["unbound_meshes"] == ["/Prop/Box"]
    assert any("</Prop/Box> is not under the SkelRoot" in m for m in messages)


def test_every_mesh_under_the_root_is_bound_and_the_file_passes(character):
    stage, _, _, _, path = character
    assert_valid_usdskel(path)
    for mesh in ("/Char/Body", "/Char/Eye", "/Char/Clothes/Belt"):
        prim = stage.GetPrimAtPath(mesh)
        binding = UsdSkel.BindingAPI(prim)
        assert prim.HasAPI(UsdSkel.BindingAPI)
        weights = np.array(binding.GetJointWeightsPrimvar().Get()).reshape(-1, 4)
        assert len(weights) == len(UsdGeom.Mesh(prim).GetPointsAttr().Get())
        assert np.allclose(weights.sum(axis=1), 1, atol=1e-6) and (weights >= 0).all()


def _skinned(stage, mesh_path, skeleton_path, time):
    cache = UsdSkel.Cache()
    cache.Populate(UsdSkel.Root(stage.GetPrimAtPath("/Char")), Usd.TraverseInstanceProxies())
    query = cache.GetSkelQuery(UsdSkel.Skeleton(stage.GetPrimAtPath(skeleton_path)))
    mesh = stage.GetPrimAtPath(mesh_path)
    points = Vt.Vec3fArray(UsdGeom.Mesh(mesh).GetPointsAttr().Get())
    cache.GetSkinningQuery(mesh).ComputeSkinnedPoints(query.ComputeSkinningTransforms(time), points, time)
    return np.array(points, dtype=np.float64)


def test_the_eyeball_follows_the_head_and_the_belt_the_hips(character):
    stage, result, truth, _, _ = character
    local, world = turned_pose(result.skeleton, {"Neck": ("X", 40), "Hips": ("Y", 30)})
    anim = UsdSkel.Animation.Define(stage, "/Char/Skel/Turn")
    skel = UsdSkel.Skeleton(stage.GetPrimAtPath(result.skeleton_path))
    anim.CreateJointsAttr(skel.GetJointsAttr().Get())
    from scipy.spatial.transform import Rotation

    anim.CreateTranslationsAttr(Vt.Vec3fArray.FromNumpy(local[:, :3, 3].astype(np.float32)), )
    anim.CreateRotationsAttr(Vt.QuatfArray.FromNumpy(
        Rotation.from_matrix(local[:, :3, :3]).as_quat().astype(np.float32)))
    anim.CreateScalesAttr(Vt.Vec3hArray([Gf.Vec3h(1, 1, 1)] * len(local)))
    UsdSkel.BindingAPI.Apply(skel.GetPrim()).CreateAnimationSourceRel().SetTargets([anim.GetPath()])
    names = list(result.skeleton.names)
    bind = result.skeleton.bind_transforms
    for mesh, joint in (("/Char/Eye", "Head"), ("/Char/Clothes/Belt", "Hips")):
        rest = np.array(UsdGeom.Mesh(stage.GetPrimAtPath(mesh)).GetPointsAttr().Get(), float)
        moved = _skinned(stage, mesh, result.skeleton_path, Usd.TimeCode.Default())
        j = names.index(joint)
        rigid = rest @ (world[j] @ np.linalg.inv(bind[j]))[:3, :3].T + (world[j] @ np.linalg.inv(bind[j]))[:3, 3]
        assert np.abs(moved - rigid).max() < 0.02, mesh  # within 2 cm of moving with that joint
