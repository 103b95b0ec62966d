"""A whole character: the body and its other meshes bound to one skeleton."""
import warnings

import numpy as np
import pytest
import trimesh
from pxr import Gf, Sdf, Usd, UsdGeom, UsdSkel, Vt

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
    assert "largest closed mesh of 1 holding 19 of the 19 markers" in result.report["body_choice"]
    assert any("body mesh: </Char/Body>" in m for m in messages)
    assert result.report["bound_meshes"] == ["/Char/Body", "/Char/Eye", "/Char/Clothes/Belt"]
    assert result.report["unbound_meshes"] == ["/Prop/Box"]
    assert any("1 mesh(es) not under the SkelRoot </Char> of the body left unbound: </Prop/Box>" in m
               for m in messages)


def test_a_proxy_or_hidden_mesh_larger_than_the_body_is_not_taken_for_it():
    """A viewport proxy hull and a hidden helper, both closed and larger than the body, and
    no markers to tell: the body is the mesh that renders, rigged alone from proposals; the
    proxy is bound with it."""
    body, _, _ = sample_humanoid()
    stage = Usd.Stage.CreateInMemory()
    build_asset(stage, "Char", [MeshPart("Body", body)], None, up_axis="Y", meters_per_unit=1)
    hull = trimesh.creation.box(extents=(1.6, 1.9, 0.5))
    hull.apply_translation(body.points.mean(axis=0))
    UsdGeom.Imageable(define_mesh(stage, "/Char/Proxy", _part("Proxy", hull))).CreatePurposeAttr(
        UsdGeom.Tokens.proxy)
    UsdGeom.Imageable(define_mesh(stage, "/Char/Helper", _part("Helper", hull))).MakeInvisible()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = kinskel_usd.rig(stage)
    said = [str(w.message) for w in caught]
    assert any("largest closed mesh of 1 that render (of 3)" in m for m in said), said
    assert not any("made of" in m for m in said), said  # the hulls are not parts of the body
    assert result.mesh_path == "/Char/Body"
    assert "/Char/Proxy" in result.report["bound_meshes"]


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


def _split_in_three(body):
    """The body cut across into three meshes (each under half the surface, as a robot's
    parts are): legs, middle and top."""
    height = _centre_heights(body)
    low, high = np.quantile(height, [0.33, 0.66])
    return _cut(body, {"Legs": height < low, "Middle": (height >= low) & (height < high),
                       "Top": height >= high})


def _centre_heights(body):
    """The height of each of the body's triangles' centres (its polygons fanned)."""
    from kinskel_usd.geometry.surface import triangulate

    triangles, _ = triangulate(body.face_counts, body.face_indices)
    return body.points[triangles].mean(axis=1)[:, 1]


def _cut(body, pieces):
    """The body as meshes of its own, one per ``{name: mask of its triangles}``."""
    from kinskel_usd.geometry.surface import triangulate

    triangles, _ = triangulate(body.face_counts, body.face_indices)
    parts = []
    for name, keep in pieces.items():
        used = np.unique(triangles[keep])
        index = np.full(len(body.points), -1)
        index[used] = np.arange(len(used))
        parts.append(MeshPart(name, PolygonMesh(body.points[used], np.full(keep.sum(), 3),
                                                index[triangles[keep]].ravel())))
    return parts


def test_a_body_split_into_meshes_gets_the_whole_bodys_proposed_markers():
    """``propose_markers`` (and so ``kinskel markers``) works on the meshes the rig is made
    on: all three parts, not the one chosen as the body."""
    body, _, _ = sample_humanoid()
    stages = []
    for parts in ([MeshPart("Body", body)], _split_in_three(body)):
        stage = Usd.Stage.CreateInMemory()
        build_asset(stage, "Char", parts, {}, up_axis="Y", meters_per_unit=1)
        stages.append(stage)
    alone = kinskel_usd.propose_markers(stages[0])
    with pytest.warns(UserWarning, match="the body is made of 3 meshes"):
        split = kinskel_usd.propose_markers(stages[1])
    assert split.names == alone.names and len(alone.names) == 19
    assert np.abs(split.positions - alone.positions).max() < 1e-6 * np.ptp(body.points[:, 1])


def _pose(stage, rig, local):
    """Bind an animation of one frame holding ``local`` (joint-local matrices) to the rig."""
    from scipy.spatial.transform import Rotation

    skel = UsdSkel.Skeleton(stage.GetPrimAtPath(rig.skeleton_path))
    anim = UsdSkel.Animation.Define(stage, skel.GetPath().AppendChild("Turn"))
    anim.CreateJointsAttr(skel.GetJointsAttr().Get())
    anim.CreateTranslationsAttr(Vt.Vec3fArray.FromNumpy(local[:, :3, 3].astype(np.float32)))
    anim.CreateRotationsAttr(Vt.QuatfArray.FromNumpy(
        Rotation.from_matrix(local[:, :3, :3]).as_quat().astype(np.float32)))
    anim.CreateScalesAttr(Vt.Vec3hArray([Gf.Vec3h(1, 1, 1)] * len(local)))
    UsdSkel.BindingAPI.Apply(skel.GetPrim()).CreateAnimationSourceRel().SetTargets([anim.GetPath()])


def test_a_mesh_bound_by_another_rig_is_rigged_anew_and_skins_as_a_fresh_one(tmp_path):
    """The body bound to another tool's skeleton, with its own ``skel:joints`` order and six
    influences: rigged again, the mesh's joint order is the new skeleton's (left as it was,
    the new indices went through the old order, and the file failed the checks), and
    UsdSkel skins it in a turned pose as it skins a fresh rig."""
    body, markers, _ = sample_humanoid()
    fresh = Usd.Stage.CreateInMemory()
    build_asset(fresh, "Char", [MeshPart("Body", body)], markers, up_axis="Y", meters_per_unit=1)
    alone = kinskel_usd.rig(fresh)
    stage = Usd.Stage.CreateInMemory()
    build_asset(stage, "Char", [MeshPart("Body", body)], markers, up_axis="Y", meters_per_unit=1)
    other = UsdSkel.Skeleton.Define(stage, "/Char/Rig")
    other.CreateJointsAttr(Vt.TokenArray(["root", "root/a"]))
    other.CreateBindTransformsAttr(Vt.Matrix4dArray([Gf.Matrix4d(1)] * 2))
    other.CreateRestTransformsAttr(Vt.Matrix4dArray([Gf.Matrix4d(1)] * 2))
    binding = UsdSkel.BindingAPI.Apply(stage.GetPrimAtPath("/Char/Body"))
    binding.CreateSkeletonRel().SetTargets([other.GetPath()])
    binding.CreateJointsAttr(Vt.TokenArray(["root/a", "root"]))
    count = len(body.points)
    binding.CreateJointIndicesPrimvar(False, 6).Set(Vt.IntArray([1] * (6 * count)))
    binding.CreateJointWeightsPrimvar(False, 6).Set(Vt.FloatArray(([1.0] + [0.0] * 5) * count))
    with pytest.warns(UserWarning, match="was bound to </Char/Rig>; now bound to </Char/Skel>"):
        again = kinskel_usd.rig(stage)
    path = tmp_path / "again.usda"
    stage.GetRootLayer().Export(str(path))
    assert_valid_usdskel(path)
    local, _ = turned_pose(alone.skeleton, {"LeftUpLeg": ("X", -40), "Spine1": ("Y", 25)})
    for each, rig in ((fresh, alone), (stage, again)):
        _pose(each, rig, local)
    time = Usd.TimeCode.Default()
    assert np.abs(_skinned(stage, "/Char/Body", again.skeleton_path, time)
                  - _skinned(fresh, "/Char/Body", alone.skeleton_path, time)).max() < 1e-5


def test_a_body_split_into_meshes_rigs_as_the_whole_body_does():
    """The sample humanoid cut across into three meshes: rigged as one body, to the whole
    body's joints, and skinned by UsdSkel in a turned pose, every part's points land where
    the whole mesh's do."""
    body, markers, _ = sample_humanoid()
    pieces = _split_in_three(body)
    whole = Usd.Stage.CreateInMemory()
    build_asset(whole, "Char", [MeshPart("Body", body)], markers, up_axis="Y", meters_per_unit=1)
    alone = kinskel_usd.rig(whole)
    split = Usd.Stage.CreateInMemory()
    build_asset(split, "Char", pieces, markers, up_axis="Y", meters_per_unit=1)
    with pytest.warns(UserWarning, match="the body is made of 3 meshes"):
        result = kinskel_usd.rig(split)
    assert sorted(result.report["body_parts"]) == sorted(f"/Char/{p.name}" for p in pieces)
    assert np.abs(result.skeleton.bind_transforms - alone.skeleton.bind_transforms).max() < 1e-6
    local, _ = turned_pose(result.skeleton, {"LeftUpLeg": ("X", -40), "Spine1": ("Y", 25)})
    for stage, rig in ((whole, alone), (split, result)):
        _pose(stage, rig, local)
    rest = np.array(UsdGeom.Mesh(whole.GetPrimAtPath("/Char/Body")).GetPointsAttr().Get(), dtype=np.float64)
    posed = dict(zip(map(tuple, np.round(rest, 5)),
                     _skinned(whole, "/Char/Body", alone.skeleton_path, Usd.TimeCode.Default())))
    for piece in pieces:
        mesh = f"/Char/{piece.name}"
        points = np.array(UsdGeom.Mesh(split.GetPrimAtPath(mesh)).GetPointsAttr().Get(), dtype=np.float64)
        moved = _skinned(split, mesh, result.skeleton_path, Usd.TimeCode.Default())
        expected = np.array([posed[tuple(p)] for p in np.round(points, 5)])
        assert np.abs(moved - expected).max() < 1e-4, mesh


def test_a_rig_that_fails_its_own_checks_is_not_written(tmp_path, monkeypatch):
    """A defect in what the rig authored (here injected: a joint order on the mesh naming
    two joints the skeleton lacks) stops the rig before the file is written."""
    from kinskel_usd.errors import KinskelError
    from kinskel_usd.usd import character as authoring

    body, markers, _ = sample_humanoid()
    stage = Usd.Stage.CreateNew(str(tmp_path / "body.usda"))
    build_asset(stage, "Char", [MeshPart("Body", body)], markers, up_axis="Y", meters_per_unit=1)
    stage.GetRootLayer().Save()
    written = authoring.write_character_rig

    def broken(stage, body, rig, parts=None):
        done = written(stage, body, rig, parts)
        UsdSkel.BindingAPI(body).CreateJointsAttr(Vt.TokenArray(["a", "b"]))
        return done

    monkeypatch.setattr(authoring, "write_character_rig", broken)
    with pytest.raises(KinskelError, match="fails its own checks .*</Char/Body> joint indices "
                                           "outside 0..1.*nothing was written"):
        kinskel_usd.rig_file(tmp_path / "body.usda", tmp_path / "rigged.usda")
    assert not (tmp_path / "rigged.usda").exists()


def test_a_character_in_a_scene_gets_a_skelroot_of_its_own(tmp_path):
    """``/World/Chars/Hero/Body`` beside another character and a crate larger than either:
    the body is the mesh the markers are on, the SkelRoot the highest prim that holds the
    hero alone, and the others are left as they are."""
    from kinskel_usd.model import Markers
    from kinskel_usd.usd.asset import define_markers

    body, markers, _ = sample_humanoid()
    stage = Usd.Stage.CreateInMemory()
    for path in ("/World", "/World/Chars", "/World/Chars/Hero", "/World/Chars/Villain", "/World/Props"):
        UsdGeom.Xform.Define(stage, path)
    stage.SetDefaultPrim(stage.GetPrimAtPath("/World"))
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    define_mesh(stage, "/World/Chars/Hero/Body", MeshPart("Body", body))
    villain = PolygonMesh(body.points + [3.0, 0.0, 0.0], body.face_counts, body.face_indices)
    define_mesh(stage, "/World/Chars/Villain/Body", MeshPart("Body", villain))
    crate = trimesh.creation.box(extents=(1.0, 1.0, 1.0))
    crate.apply_translation([-3.0, 0.5, 0.0])
    define_mesh(stage, "/World/Props/Crate", _part("Crate", crate))
    define_markers(stage, "/World/Chars/Hero", Markers(markers.names[1:], markers.positions[1:]))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = kinskel_usd.rig(stage, options=kinskel_usd.RigOptions(propose="missing"))
    said = [str(w.message) for w in caught]
    assert result.mesh_path == "/World/Chars/Hero/Body"
    assert result.report["skel_root"] == "/World/Chars/Hero"
    assert result.report["bound_meshes"] == ["/World/Chars/Hero/Body"]
    assert any("2 mesh(es) not under the SkelRoot </World/Chars/Hero>" in m for m in said), said
    assert any("holding 18 of the 18 markers" in m for m in said), said
    assert stage.GetPrimAtPath("/World").GetTypeName() == "Xform"
    # the hips, left unmarked, proposed and written with the character, not under /World
    assert stage.GetPrimAtPath("/World/Chars/Hero/Markers/Hips")
    assert not stage.GetPrimAtPath("/World/Markers")
    path = tmp_path / "scene.usda"
    stage.GetRootLayer().Export(str(path))
    assert_valid_usdskel(path)


@pytest.mark.parametrize("kinds, skel_root", [
    ({"/World": "assembly", "/World/Chars": "group", "/World/Chars/Hero": "component"},
     "/World/Chars/Hero"),  # the asset's root, though /World holds the hero alone
    ({"/World": "group"}, "/World/Chars"),  # the highest prim below the scene's groups
    ({}, "/World"),
])
def test_the_skelroot_follows_the_model_hierarchy(kinds, skel_root):
    """A character alone in its scene: the SkelRoot is its ``component`` (the asset's
    root), never a ``group`` or ``assembly`` above it, and the kinds stay as they were."""
    from pxr import Kind

    from kinskel_usd.usd.asset import define_markers

    body, markers, _ = sample_humanoid()
    stage = Usd.Stage.CreateInMemory()
    for path in ("/World", "/World/Chars", "/World/Chars/Hero", "/World/Chars/Hero/Geo"):
        UsdGeom.Xform.Define(stage, path)
    for path, kind in kinds.items():
        Usd.ModelAPI(stage.GetPrimAtPath(path)).SetKind(getattr(Kind.Tokens, kind))
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    define_mesh(stage, "/World/Chars/Hero/Geo/Body", MeshPart("Body", body))
    define_markers(stage, "/World/Chars/Hero", markers)
    result = kinskel_usd.rig(stage)
    assert result.report["skel_root"] == skel_root
    assert stage.GetPrimAtPath(skel_root).IsA(UsdSkel.Root)
    assert [str(p.GetPath()) for p in stage.Traverse() if p.IsA(UsdSkel.Root)] == [skel_root]
    for path, kind in kinds.items():
        assert Usd.ModelAPI(stage.GetPrimAtPath(path)).GetKind() == kind


def test_a_head_exported_as_a_mesh_of_its_own_is_rigged_with_the_body():
    """The sample cut at the neck into a body (most of the surface) and a head: the head
    continues the body across the open seam, so both are rigged as one, to the whole
    mesh's joints, marked or proposed (the head's joint had been 9.7 % of the height off,
    and proposing refused the neck)."""
    body, markers, truth = sample_humanoid()
    above = _centre_heights(body) >= truth["Neck"][1] + 0.02
    for given in (markers, None):
        rigs = []
        for parts in (_cut(body, {"Body": np.ones(len(above), dtype=bool)}),
                      _cut(body, {"Body": ~above, "Head": above})):
            stage = Usd.Stage.CreateInMemory()
            build_asset(stage, "Char", parts, given, up_axis="Y", meters_per_unit=1)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                rigs.append(kinskel_usd.rig(stage))
        whole, split = rigs
        assert split.report["body_parts"] == ["/Char/Body", "/Char/Head"]
        assert np.abs(split.skeleton.positions - whole.skeleton.positions).max() < 1e-6


def test_meshes_inside_instances_under_the_skelroot_are_said_to_be_instanced():
    """Eyes referenced as instanceable prims under the character: their meshes are
    read-only instance proxies, left unbound; the warning names the instances to
    uninstance (it used to say they were not under the SkelRoot)."""
    body, markers, truth = sample_humanoid()
    stage = Usd.Stage.CreateInMemory()
    build_asset(stage, "Char", [MeshPart("Body", body)], markers, up_axis="Y", meters_per_unit=1)
    define_mesh(stage, "/Eye/Ball", _part("Ball", trimesh.creation.icosphere(2, radius=0.012)))
    stage.GetPrimAtPath("/Eye").SetSpecifier(Sdf.SpecifierClass)
    for name, side in (("EyeL", 1), ("EyeR", -1)):
        eye = UsdGeom.Xform.Define(stage, f"/Char/{name}")
        eye.GetPrim().GetReferences().AddInternalReference("/Eye")
        eye.GetPrim().SetInstanceable(True)
        eye.AddTranslateOp().Set(Gf.Vec3d(*(truth["Head"] + [side * 0.03, 0.06, 0.07])))
    with pytest.warns(UserWarning) as caught:
        result = kinskel_usd.rig(stage)
    said = [str(w.message) for w in caught]
    assert result.report["unbound_meshes"] == ["/Char/EyeL/Ball", "/Char/EyeR/Ball"]
    assert any("2 mesh(es) inside instances under the SkelRoot </Char> left unbound" in m
               and "make </Char/EyeL>, </Char/EyeR> not instanceable" in m for m in said), said
    assert not any("not under the SkelRoot" in m for m in said), said


def test_one_character_of_a_scene_of_two_is_rigged_with_its_own_markers(tmp_path, capsys):
    """Two copies of the sample referenced into one scene, each with its markers: rigging
    one named with --mesh takes its markers alone (it used to stop: both mark 'Hips'), and
    with none named the error says to name one."""
    from pathlib import Path

    from kinskel_usd.cli.main import main

    sample = Path(__file__).resolve().parents[2] / "samples" / "humanoid.usda"
    scene = tmp_path / "scene.usda"
    stage = Usd.Stage.CreateNew(str(scene))
    UsdGeom.SetStageUpAxis(stage, "Y")
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    stage.SetDefaultPrim(UsdGeom.Xform.Define(stage, "/World").GetPrim())
    for name, x in (("A", 0.0), ("B", 2.0)):
        character = UsdGeom.Xform.Define(stage, f"/World/{name}")
        character.GetPrim().GetReferences().AddReference(str(sample))
        character.AddTranslateOp().Set(Gf.Vec3d(x, 0, 0))
    stage.Save()
    assert main(["rig", str(scene), "-o", str(tmp_path / "no.usda")]) == 2
    error = capsys.readouterr().err
    assert "both mark joint 'Hips'" in error and "name the body to rig with --mesh" in error
    assert not (tmp_path / "no.usda").exists()

    rigged = tmp_path / "b.usda"
    assert main(["--quiet", "rig", str(scene), "--mesh", "/World/B/Body", "-o", str(rigged)]) == 0
    assert_valid_usdskel(rigged)
    alone = kinskel_usd.rig(Usd.Stage.Open(str(sample)))
    out = Usd.Stage.Open(str(rigged))
    skeleton = UsdSkel.Skeleton(out.GetPrimAtPath("/World/B/Skel"))
    assert skeleton
    to_world = np.array(UsdGeom.Xformable(skeleton.GetPrim()).ComputeLocalToWorldTransform(
        Usd.TimeCode.Default()))
    placed = np.array([(np.array(m) @ to_world)[3, :3]
                       for m in skeleton.GetBindTransformsAttr().Get()])
    assert np.allclose(placed, alone.skeleton.positions + [2.0, 0, 0], atol=1e-4)
    assert not out.GetPrimAtPath("/World/A/Body").HasAPI(UsdSkel.BindingAPI)
    from kinskel_usd.usd.read import skeleton_or_markers

    drawn = skeleton_or_markers(out, "/World/B")[2]  # what `kinskel preview` draws: in the
    assert np.allclose(drawn, placed, atol=1e-6)  # world, on the body (it was 2 m aside)
    proposed = kinskel_usd.propose_markers(Usd.Stage.Open(str(scene)), mesh="/World/B/Body")
    assert set(proposed.sources) == {"user"} and np.allclose(
        proposed.positions.mean(axis=0)[0], 2.0, atol=0.05)


def test_markers_kept_beside_a_named_body_are_still_its_own(tmp_path):
    """A body at </Char/Body> with its markers in </Markers> beside it, named with --mesh:
    the markers are read (none lies under the body's root), and not written again."""
    from kinskel_usd.cli.main import main

    body, markers, _ = sample_humanoid()
    stage = Usd.Stage.CreateNew(str(tmp_path / "beside.usda"))
    UsdGeom.SetStageUpAxis(stage, "Y")
    stage.DefinePrim("/Char", "Xform")
    define_mesh(stage, "/Char/Body", MeshPart("Body", body))
    for name, point in zip(markers.names, markers.positions):
        marker = UsdGeom.Xform.Define(stage, f"/Markers/{name}")
        marker.AddTranslateOp().Set(Gf.Vec3d(*map(float, point)))
        marker.GetPrim().CreateAttribute("kinskel:joint", Sdf.ValueTypeNames.String).Set(name)
    stage.Save()
    rigged = tmp_path / "rigged.usda"
    assert main(["--quiet", "rig", str(tmp_path / "beside.usda"), "--mesh",
                 "/Char/Body", "-o", str(rigged), "--propose", "never"]) == 0
    out = Usd.Stage.Open(str(rigged))
    from kinskel_usd.usd.read import read_markers

    assert sorted(read_markers(out).names) == sorted(markers.names)  # none made twice
    from kinskel_usd.usd.read import skeleton_or_markers

    before = Usd.Stage.Open(str(tmp_path / "beside.usda"))  # what `preview --mesh` draws
    assert sorted(skeleton_or_markers(before, "/Char")[0]) == sorted(markers.names)


def test_a_placeholder_mesh_under_the_root_is_left_unbound_or_bound_by_its_points(tmp_path):
    """An empty mesh (no points, no faces) under the character is left unbound with a
    warning naming it, and one of degenerate faces is bound by its points; the rig had
    stopped on the empty one ("mesh </Char/Empty> has no points")."""
    body, markers, _ = sample_humanoid()
    stage = Usd.Stage.CreateInMemory()
    build_asset(stage, "Char", [MeshPart("Body", body)], markers, up_axis="Y", meters_per_unit=1)
    empty = UsdGeom.Mesh.Define(stage, "/Char/Empty")
    empty.CreatePointsAttr([])
    empty.CreateFaceVertexCountsAttr([])
    empty.CreateFaceVertexIndicesAttr([])
    flat = UsdGeom.Mesh.Define(stage, "/Char/Flat")
    flat.CreatePointsAttr([(0.0, 1.0, 0.0)] * 3)
    flat.CreateFaceVertexCountsAttr([3])
    flat.CreateFaceVertexIndicesAttr([0, 1, 2])
    with pytest.warns(UserWarning) as caught:
        kinskel_usd.rig(stage)
    said = [str(w.message) for w in caught]
    assert any("no points or no faces left unbound: </Char/Empty>" in m for m in said), said
    assert not stage.GetPrimAtPath("/Char/Empty").HasAPI(UsdSkel.BindingAPI)
    assert stage.GetPrimAtPath("/Char/Flat").HasAPI(UsdSkel.BindingAPI)
    path = tmp_path / "placeholders.usda"
    stage.GetRootLayer().Export(str(path))
    assert_valid_usdskel(path)
