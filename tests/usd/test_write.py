"""kinskel import + kinskel rig on a real body, read back through UsdSkel."""
import hashlib
import json

import numpy as np
import pytest
from pxr import Gf, Usd, UsdGeom, UsdSkel, Vt

import kinskel_usd
from kinskel_usd.geometry.skinning import linear_blend_skinning
from kinskel_usd.usd.convert import matrix_from_usd
from realdata import MARKED, import_makehuman_asset, need_data
from usdcheck import assert_valid_usdskel


@pytest.fixture(scope="module")
def imported(tmp_path_factory):
    need_data()
    folder = tmp_path_factory.mktemp("mh")
    asset, markers = import_makehuman_asset(folder)
    return folder, asset, markers


@pytest.fixture(scope="module")
def rigged(imported):
    folder, asset, _ = imported
    before = hashlib.sha256(asset.read_bytes()).hexdigest()
    output = folder / "rigged.usda"
    result = kinskel_usd.rig_file(asset, output, report_path=folder / "rig.json")
    return output, result, before


def test_import_keeps_polygons_metadata_and_markers(imported):
    _, asset, markers = imported
    stage = Usd.Stage.Open(str(asset))
    assert UsdGeom.GetStageUpAxis(stage) == "Y"
    assert UsdGeom.GetStageMetersPerUnit(stage) == pytest.approx(0.1)
    assert stage.GetDefaultPrim().GetName() == "mh_base_neutral"
    mesh = UsdGeom.Mesh(stage.GetPrimAtPath("/mh_base_neutral/Body"))
    counts = np.array(mesh.GetFaceVertexCountsAttr().Get())
    assert len(counts) == 13378 and (counts == 4).all()
    assert len(mesh.GetPointsAttr().Get()) == 13380
    found = {}
    for prim in stage.Traverse():
        if "KinskelJointMarkerAPI" in prim.GetAppliedSchemas():
            position = UsdGeom.Xformable(prim).ComputeLocalToWorldTransform(0).ExtractTranslation()
            found[prim.GetAttribute("kinskel:joint").Get()] = np.array(position)
    assert set(found) == set(MARKED)
    for name, position in found.items():
        assert np.allclose(position, markers[name], atol=1e-9)


def test_rig_output_passes_the_usdskel_checks(rigged):
    output, _, _ = rigged
    assert_valid_usdskel(output)


def test_rig_never_modifies_its_input(rigged, imported):
    _, asset, _ = imported
    _, _, before = rigged
    assert hashlib.sha256(asset.read_bytes()).hexdigest() == before


def test_skeleton_layout_and_joint_frames(rigged):
    output, result, _ = rigged
    stage = Usd.Stage.Open(str(output))
    root = stage.GetDefaultPrim()
    assert root.IsA(UsdSkel.Root)
    skel = UsdSkel.Skeleton(stage.GetPrimAtPath(result.skeleton_path))
    joints = list(skel.GetJointsAttr().Get())
    assert len(joints) == 19
    leaves = [j.split("/")[-1] for j in joints]
    assert sorted(leaves) == sorted(MARKED)
    assert UsdSkel.Topology(joints).Validate()[0]
    binds = np.array([matrix_from_usd(m) for m in skel.GetBindTransformsAttr().Get()])
    rotation = binds[:, :3, :3]
    assert np.allclose(rotation @ rotation.transpose(0, 2, 1), np.eye(3), atol=1e-9)
    assert np.allclose(np.linalg.det(rotation), 1.0)
    # +Y of each joint points at its main child: the knee's at the ankle
    by_name = dict(zip(leaves, binds))
    shin = by_name["LeftFoot"][:3, 3] - by_name["LeftLeg"][:3, 3]
    assert np.dot(by_name["LeftLeg"][:3, 1], shin / np.linalg.norm(shin)) == pytest.approx(1.0)
    # rest transforms are the bind pose, joint-local
    rest = np.array([matrix_from_usd(m) for m in skel.GetRestTransformsAttr().Get()])
    topology = UsdSkel.Topology(joints)
    for j in range(len(joints)):
        parent = topology.GetParent(j)
        world = binds[parent] @ rest[j] if parent >= 0 else rest[j]
        assert np.allclose(world, binds[j], atol=1e-9)


def test_report_lists_joints_contraction_and_timings(rigged, imported):
    folder, _, _ = imported
    report = json.loads((folder / "rig.json").read_text())
    assert {j["name"] for j in report["joints"]} == set(MARKED)
    hips = next(j for j in report["joints"] if j["name"] == "Hips")
    assert hips["parent"] is None and len(hips["position"]) == 3
    assert report["contraction"]["iterations"] >= 1
    assert 0 < report["contraction"]["area_ratio"] < 0.1
    for stage in ("contract", "place", "tree", "weights", "read", "save"):
        assert report["timings_s"][stage] >= 0


def _pose(stage, skel_path, angles):
    """Author a one-frame SkelAnimation turning every joint by ``angles`` (degrees about X)."""
    skel = UsdSkel.Skeleton(stage.GetPrimAtPath(skel_path))
    joints = skel.GetJointsAttr().Get()
    rest = [matrix_from_usd(m) for m in skel.GetRestTransformsAttr().Get()]
    anim = UsdSkel.Animation.Define(stage, skel.GetPath().AppendChild("Pose"))
    anim.CreateJointsAttr(joints)
    from scipy.spatial.transform import Rotation

    local = []
    for matrix, angle in zip(rest, angles):
        turned = matrix.copy()
        turned[:3, :3] = matrix[:3, :3] @ Rotation.from_euler("x", angle, degrees=True).as_matrix()
        local.append(turned)
    local = np.array(local)
    quats = Rotation.from_matrix(local[:, :3, :3]).as_quat()  # x, y, z, w
    anim.CreateTranslationsAttr(Vt.Vec3fArray.FromNumpy(local[:, :3, 3].astype(np.float32)))
    anim.CreateRotationsAttr(Vt.QuatfArray.FromNumpy(quats.astype(np.float32)))
    anim.CreateScalesAttr(Vt.Vec3hArray([Gf.Vec3h(1, 1, 1)] * len(joints)))
    binding = UsdSkel.BindingAPI.Apply(skel.GetPrim())
    binding.CreateAnimationSourceRel().SetTargets([anim.GetPath()])
    return local


def test_usdskel_skinning_equals_our_linear_blend_skinning(rigged):
    output, result, _ = rigged
    stage = Usd.Stage.Open(str(output))
    angles = np.linspace(-40, 40, len(result.skeleton.names))
    local = _pose(stage, result.skeleton_path, angles)
    cache = UsdSkel.Cache()
    root = UsdSkel.Root(stage.GetDefaultPrim())
    cache.Populate(root, Usd.TraverseInstanceProxies())
    skel_query = cache.GetSkelQuery(UsdSkel.Skeleton(stage.GetPrimAtPath(result.skeleton_path)))
    mesh = stage.GetPrimAtPath(result.mesh_path)
    skinning = cache.GetSkinningQuery(mesh)
    points = Vt.Vec3fArray(UsdGeom.Mesh(mesh).GetPointsAttr().Get())
    transforms = skel_query.ComputeSkinningTransforms(Usd.TimeCode(0))
    assert skinning.ComputeSkinnedPoints(transforms, points, Usd.TimeCode(0))
    theirs = np.array(points, dtype=np.float64)

    parents = result.skeleton.parents
    world = np.zeros_like(local)
    for j in range(len(local)):
        world[j] = world[parents[j]] @ local[j] if parents[j] >= 0 else local[j]
    indices = np.array(skinning.GetJointIndicesPrimvar().Get()).reshape(len(theirs), -1)
    weights = np.array(skinning.GetJointWeightsPrimvar().Get()).reshape(len(theirs), -1)
    rest_points = np.array(UsdGeom.Mesh(mesh).GetPointsAttr().Get(), dtype=np.float64)
    ours = linear_blend_skinning(rest_points, result.skeleton.bind_transforms, world, indices, weights)
    height = np.ptp(rest_points[:, 1])
    assert np.abs(theirs - ours).max() <= 1e-5 * height
    assert np.abs(ours - rest_points).max() > 0.05 * height  # the pose really moved the mesh


def test_mesh_under_a_transformed_parent(tmp_path):
    """A body under a rotated, scaled, moved Xform: joints follow into world space and the
    skinned rest pose is the world-space mesh."""
    from kinskel_usd.sample import sample_humanoid

    mesh, markers, truth = sample_humanoid()
    from kinskel_usd.mesh_files import MeshPart
    from kinskel_usd.usd.asset import build_asset

    stage = Usd.Stage.CreateInMemory()
    build_asset(stage, "Char", [MeshPart("Body", mesh)], None, up_axis="Y", meters_per_unit=1)
    xform = UsdGeom.Xformable(stage.GetPrimAtPath("/Char"))
    xform.AddTranslateOp().Set(Gf.Vec3d(3, 0.5, -2))
    xform.AddRotateYOp().Set(90.0)
    xform.AddScaleOp().Set(Gf.Vec3f(2, 2, 2))
    world = matrix_from_usd(xform.ComputeLocalToWorldTransform(0))
    to_world = lambda p: p @ world[:3, :3].T + world[:3, 3]
    moved = {n: to_world(p[None])[0] for n, p in zip(markers.names, markers.positions)}
    result = kinskel_usd.rig(stage, markers=moved)
    placed = dict(zip(result.skeleton.names, result.skeleton.positions))
    for name in ("LeftLeg", "RightForeArm", "Head"):
        assert np.linalg.norm(placed[name] - to_world(truth[name][None])[0]) < 0.02 * 2 * 1.75
    path = tmp_path / "moved.usda"
    stage.GetRootLayer().Export(str(path))
    assert_valid_usdskel(path)
    cache = UsdSkel.Cache()
    root = UsdSkel.Root(stage.GetPrimAtPath("/Char"))
    cache.Populate(root, Usd.TraverseInstanceProxies())
    skinning = cache.GetSkinningQuery(stage.GetPrimAtPath("/Char/Body"))
    skel_query = cache.GetSkelQuery(UsdSkel.Skeleton(stage.GetPrimAtPath(result.skeleton_path)))
    points = Vt.Vec3fArray(UsdGeom.Mesh(stage.GetPrimAtPath("/Char/Body")).GetPointsAttr().Get())
    skinning.ComputeSkinnedPoints(skel_query.ComputeSkinningTransforms(0), points, 0)
    skinned_world = to_world(np.array(points, dtype=np.float64))  # skeleton space = /Char's
    assert np.abs(skinned_world - to_world(mesh.points)).max() < 1e-5 * 3.5


def _sample_stage(points, markers, up_axis):
    from kinskel_usd.mesh_files import MeshPart
    from kinskel_usd.model import Markers, PolygonMesh
    from kinskel_usd.sample import sample_humanoid
    from kinskel_usd.usd.asset import build_asset

    mesh, _, _ = sample_humanoid()
    stage = Usd.Stage.CreateInMemory()
    part = MeshPart("Body", PolygonMesh(points, mesh.face_counts, mesh.face_indices))
    build_asset(stage, "Char", [part], Markers(tuple(markers), np.array(list(markers.values()))),
                up_axis=up_axis, meters_per_unit=1)
    return stage


def test_z_up_stage_gives_the_same_skeleton_turned():
    from kinskel_usd.sample import sample_humanoid

    mesh, markers, _ = sample_humanoid()
    y_up = dict(zip(markers.names, markers.positions))
    turn = np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]], float)  # +Y -> +Z
    z_up = {k: turn @ v for k, v in y_up.items()}
    first = kinskel_usd.rig(_sample_stage(mesh.points, y_up, "Y"))
    second = kinskel_usd.rig(_sample_stage(mesh.points @ turn.T, z_up, "Z"))
    assert first.skeleton.names == second.skeleton.names
    assert np.array_equal(first.skeleton.parents, second.skeleton.parents)
    turned = np.einsum("ij,kjl->kil", turn, first.skeleton.bind_transforms[:, :3, :])
    assert np.abs(second.skeleton.bind_transforms[:, :3, 3] - turned[:, :, 3]).max() < 1e-4 * 1.75
    assert np.abs(second.skeleton.bind_transforms[:, :3, :3] - turned[:, :, :3]).max() < 1e-4


def test_usdz_output_passes_the_checks(imported, tmp_path):
    _, asset, _ = imported
    output = tmp_path / "rigged.usdz"
    kinskel_usd.rig_file(asset, output)
    assert_valid_usdskel(output)


def test_pose_command_bends_the_elbow_and_passes_the_checks(rigged, tmp_path):
    from kinskel_usd.cli.main import main
    from kinskel_usd.motion.pose import turned_pose

    output, result, _ = rigged
    posed = tmp_path / "posed.usda"
    assert main(["--quiet", "pose", str(output), "--joint", "LeftForeArm", "--rotate", "X", "90",
                 "-o", str(posed)]) == 0
    assert_valid_usdskel(posed)
    stage = Usd.Stage.Open(str(posed))
    assert stage.GetStartTimeCode() == stage.GetEndTimeCode() == 1
    root = UsdSkel.Root(stage.GetDefaultPrim())
    cache = UsdSkel.Cache()
    cache.Populate(root, Usd.TraverseInstanceProxies())
    skel_query = cache.GetSkelQuery(UsdSkel.Skeleton(stage.GetPrimAtPath(result.skeleton_path)))
    mesh = stage.GetPrimAtPath(result.mesh_path)
    skinning = cache.GetSkinningQuery(mesh)
    points = Vt.Vec3fArray(UsdGeom.Mesh(mesh).GetPointsAttr().Get())
    assert skinning.ComputeSkinnedPoints(skel_query.ComputeSkinningTransforms(1), points, 1)
    theirs = np.array(points, dtype=np.float64)
    _, world = turned_pose(result.skeleton, {"LeftForeArm": ("X", 90)})
    rest = np.array(UsdGeom.Mesh(mesh).GetPointsAttr().Get(), dtype=np.float64)
    n = len(rest)
    indices = np.array(skinning.GetJointIndicesPrimvar().Get()).reshape(n, -1)
    weights = np.array(skinning.GetJointWeightsPrimvar().Get()).reshape(n, -1)
    ours = linear_blend_skinning(rest, result.skeleton.bind_transforms, world, indices, weights)
    height = np.ptp(rest[:, 1])
    assert np.abs(theirs - ours).max() <= 1e-5 * height
    hand = result.skeleton.positions[result.skeleton.names.index("LeftHand")]
    moved = np.linalg.norm(theirs - rest, axis=1)
    assert moved[np.linalg.norm(rest - hand, axis=1) < 0.03 * height].min() > 0.05 * height
    extent = np.array(UsdGeom.Boundable(root.GetPrim()).GetExtentAttr().Get(1))
    assert np.allclose(extent, [theirs.min(axis=0), theirs.max(axis=0)], atol=1e-4 * height)


def test_pose_of_an_unknown_joint_is_bad_input(rigged, tmp_path, capsys):
    from kinskel_usd.cli.main import main

    output, _, _ = rigged
    code = main(["pose", str(output), "--joint", "Elbow", "--rotate", "X", "90", "-o",
                 str(tmp_path / "p.usda")])
    assert code == 2 and "no joint 'Elbow'" in capsys.readouterr().err
