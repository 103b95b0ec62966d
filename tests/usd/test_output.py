"""What the writers leave in a file: no local paths, the same bytes in any folder."""
import shutil
import zipfile

import pytest

from kinskel_usd.cli.main import main


@pytest.fixture(scope="module")
def sample(tmp_path_factory):
    folder = tmp_path_factory.mktemp("sample")
    assert main(["--quiet", "sample", "-o", str(folder)]) == 0
    return folder / "humanoid.usda"


def test_outputs_hold_no_local_path_and_match_in_any_folder(sample, tmp_path):
    outputs = []
    for name in ("first place", "second"):
        folder = tmp_path / name
        folder.mkdir()
        asset = folder / "humanoid.usda"
        shutil.copy(sample, asset)
        for suffix in ("usda", "usdz"):
            assert main(["--quiet", "rig", str(asset), "-o", str(folder / f"rigged.{suffix}")]) == 0
        outputs.append(folder)
    text = (outputs[0] / "rigged.usda").read_text()
    assert str(tmp_path) not in text and "Generated from" not in text
    for suffix in ("usda", "usdz"):
        first = (outputs[0] / f"rigged.{suffix}").read_bytes()
        assert first == (outputs[1] / f"rigged.{suffix}").read_bytes(), suffix
    package = zipfile.ZipFile(outputs[0] / "rigged.usdz")
    assert [i.filename for i in package.infolist()] == ["rigged.usdc"]
    assert str(tmp_path).encode() not in package.read("rigged.usdc")


def test_errors_name_the_users_file_never_an_anonymous_layer(tmp_path, capsys):
    from pxr import Usd, UsdGeom

    stage = Usd.Stage.CreateNew(str(tmp_path / "no markers.usda"))
    UsdGeom.Xform.Define(stage, "/Body")
    cube = UsdGeom.Mesh.Define(stage, "/Body/Mesh")
    cube.CreatePointsAttr([(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)])
    cube.CreateFaceVertexCountsAttr([3, 3, 3, 3])
    cube.CreateFaceVertexIndicesAttr([0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3])
    stage.Save()
    for extra, message in ((["--propose", "never"], "0 joint marker(s) found"),
                           (["--propose", "never", "--layer"], "0 joint marker(s) found"),
                           ([], "cannot propose markers, not a standing humanoid"),
                           (["--layer"], "cannot propose markers, not a standing humanoid")):
        code = main(["rig", str(tmp_path / "no markers.usda"), "-o", str(tmp_path / "out.usda"), *extra])
        error = capsys.readouterr().err
        assert code == 2
        assert error.startswith(f"kinskel: error: {tmp_path / 'no markers.usda'}: "), error
        assert message in error, error
        assert "anon:" not in error


def test_version(capsys):
    assert main(["--version"]) == 0
    from kinskel_usd import __version__

    assert capsys.readouterr().out.strip() == f"kinskel {__version__}"


def test_retarget_takes_the_skeleton_the_message_asks_for(sample, tmp_path, capsys):
    from pxr import Usd, UsdSkel

    import json

    from kinskel_usd.motion.bvh import format_bvh
    from kinskel_usd.motion.walk_cycle import walk_cycle

    rigged = tmp_path / "rigged.usda"
    assert main(["--quiet", "rig", str(sample), "-o", str(rigged)]) == 0
    stage = Usd.Stage.Open(str(rigged))
    skeleton = next(p for p in stage.Traverse() if p.IsA(UsdSkel.Skeleton))
    stage.DefinePrim(skeleton.GetPath().GetParentPath().AppendChild("Skel2")).GetReferences() \
        .AddInternalReference(skeleton.GetPath())
    two = tmp_path / "two.usda"
    stage.GetRootLayer().Export(str(two))
    clip = tmp_path / "clip.bvh"
    joints = json.loads(sample.with_name("humanoid.joints.json").read_text())
    clip.write_text(format_bvh(walk_cycle(joints)))
    assert main(["retarget", str(two), str(clip), "-o", str(tmp_path / "a.usda")]) == 2
    assert "name one with --skeleton" in capsys.readouterr().err
    assert main(["--quiet", "retarget", str(two), str(clip), "-o", str(tmp_path / "a.usda"),
                 "--skeleton", str(skeleton.GetPath())]) == 0


def test_a_texture_the_input_names_relatively_is_named_relatively_from_the_output(sample, tmp_path):
    """A shot referencing ``assets/body.usda``, whose material names ``./tex/skin.png``, and
    one absolute path: the flattened output, written in another folder, names the texture
    relatively from there (flattening had made it absolute: a local path) and keeps the
    absolute one; a ``--layer`` output sublayers the shot, and usd-core says nothing; a usdz
    output, flattened or a layer, packages the texture."""
    import subprocess
    import sys

    from pxr import Sdf, Usd, UsdShade

    (tmp_path / "assets" / "tex").mkdir(parents=True)
    (tmp_path / "assets" / "tex" / "skin.png").write_bytes(b"\x89PNG\r\n\x1a\n")
    shutil.copy(sample, tmp_path / "assets" / "body.usda")
    body = Usd.Stage.Open(str(tmp_path / "assets" / "body.usda"))
    shader = UsdShade.Shader.Define(body, "/Humanoid/Looks/Skin/Tex")
    shader.CreateInput("file", Sdf.ValueTypeNames.Asset).Set(Sdf.AssetPath("./tex/skin.png"))
    grey = tmp_path / "library" / "grey.png"  # named by its absolute path
    grey.parent.mkdir()
    grey.write_bytes(b"\x89PNG\r\n\x1a\n")
    shader.CreateInput("fallback", Sdf.ValueTypeNames.Asset).Set(Sdf.AssetPath(str(grey)))
    body.Save()
    shot = Usd.Stage.CreateNew(str(tmp_path / "shot.usda"))
    prim = shot.DefinePrim("/Humanoid")
    prim.GetReferences().AddReference("./assets/body.usda")
    shot.SetDefaultPrim(prim)
    shot.SetMetadata("upAxis", "Y")
    shot.SetMetadata("metersPerUnit", 1.0)
    shot.Save()
    (tmp_path / "out").mkdir()
    for flags, name in (([], "rigged.usda"), (["--layer"], "layer.usda"), ([], "rigged.usdz"),
                        (["--layer"], "layer.usdz")):
        done = subprocess.run([sys.executable, "-m", "kinskel_usd", "--quiet", "rig",
                               str(tmp_path / "shot.usda"), "-o", str(tmp_path / "out" / name),
                               *flags], capture_output=True, text=True, timeout=300)
        assert done.returncode == 0 and done.stderr == "", done.stderr
        rigged = Usd.Stage.Open(str(tmp_path / "out" / name))
        inputs = UsdShade.Shader(rigged.GetPrimAtPath("/Humanoid/Looks/Skin/Tex"))
        skin = inputs.GetInput("file").Get()
        if name.endswith(".usdz"):  # the package holds the textures (and a layer its input)
            held = zipfile.ZipFile(tmp_path / "out" / name).namelist()
            assert any(n.endswith("skin.png") for n in held) and any(n.endswith("grey.png") for n in held)
            continue
        assert skin.resolvedPath == str((tmp_path / "assets" / "tex" / "skin.png").resolve())
        assert inputs.GetInput("fallback").Get().resolvedPath == str(grey)
        if not flags:
            assert skin.path == "../assets/tex/skin.png"
            assert inputs.GetInput("fallback").Get().path == str(grey)
            assert str(tmp_path / "assets") not in (tmp_path / "out" / name).read_text()
    # a file the package would hold is missing: said, and nothing written
    grey.unlink()
    done = subprocess.run([sys.executable, "-m", "kinskel_usd", "rig", str(tmp_path / "shot.usda"),
                           "-o", str(tmp_path / "out" / "missing.usdz")], capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 1 and done.stderr.strip() == (
        f"kinskel: error: {tmp_path / 'out' / 'missing.usdz'}: could not package usdz: 1 file(s) "
        f"it names are missing: {grey}")
    assert not (tmp_path / "out" / "missing.usdz").exists()


@pytest.mark.parametrize("layer", [False, True])
def test_an_input_that_leaves_its_units_to_usds_fallbacks_gets_them_written(sample, tmp_path, layer):
    """An asset with no metersPerUnit and no upAxis (USD reads 0.01 and Y): its rig says
    both, as they were read, so that validators and DCCs find them. The flattened output
    had neither and failed usdskel_check (MissingMetersPerUnitMetadata)."""
    from pxr import Sdf, Usd, UsdGeom

    from usdcheck import assert_valid_usdskel

    bare = Sdf.Layer.FindOrOpen(str(sample))
    copy = Sdf.Layer.CreateNew(str(tmp_path / "bare.usda"))
    copy.TransferContent(bare)
    for key in ("metersPerUnit", "upAxis"):
        copy.pseudoRoot.ClearInfo(key)
    copy.Save()
    before = copy.ExportToString()
    rigged = tmp_path / "rigged.usda"
    assert main(["--quiet", "rig", str(tmp_path / "bare.usda"), "-o", str(rigged)]
                + (["--layer"] if layer else [])) == 0
    assert_valid_usdskel(rigged)
    written = Sdf.Layer.FindOrOpen(str(rigged))
    info = written.pseudoRoot
    assert info.GetInfo("metersPerUnit") == 0.01 and info.GetInfo("upAxis") == "Y"
    assert UsdGeom.GetStageMetersPerUnit(Usd.Stage.Open(str(rigged))) == 0.01
    assert Sdf.Layer.FindOrOpen(str(tmp_path / "bare.usda")).ExportToString() == before
