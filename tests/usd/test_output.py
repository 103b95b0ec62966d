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
