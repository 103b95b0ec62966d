"""A usdc output written as a patched copy of its usdc input holds what writing it anew
holds: the same composed stage, on plain, layered, varianted and already rigged inputs, and
for an animated character."""
import re
import shutil

import pytest

from kinskel_usd.cli.main import main


def _composed(path):
    """The stage's content as text, without the line naming the file it came from."""
    from pxr import Usd

    text = Usd.Stage.Open(str(path)).Flatten().ExportToString()
    return re.sub(r"Generated from Composed Stage of root layer [^\n]*", "", text)


@pytest.fixture(scope="module")
def sample_usdc(tmp_path_factory):
    from pxr import Sdf

    folder = tmp_path_factory.mktemp("patch")
    assert main(["--quiet", "sample", "-o", str(folder)]) == 0
    asset = folder / "humanoid.usdc"
    assert Sdf.Layer.FindOrOpen(str(folder / "humanoid.usda")).Export(str(asset))
    return asset


def _rig_both_ways(asset, folder, *extra):
    """Rig ``asset`` to a usdc (a patched copy) and to a usda (written anew)."""
    patched, anew = folder / "patched.usdc", folder / "anew.usda"
    for output in (patched, anew):
        assert main(["--quiet", "rig", str(asset), "-o", str(output), *extra]) == 0
    return patched, anew


def test_a_patched_copy_holds_what_writing_anew_holds(sample_usdc, tmp_path):
    before = sample_usdc.read_bytes()
    patched, anew = _rig_both_ways(sample_usdc, tmp_path)
    assert _composed(patched) == _composed(anew)
    assert sample_usdc.read_bytes() == before  # the input is never touched
    # it was a copy: the input's data opens the output (after the header, which points to
    # the new table of contents), the rig appended after it
    half = len(before) // 2
    assert patched.read_bytes()[24:half] == before[24:half]
    assert not list(tmp_path.glob(".*"))  # no temporary file left


def test_an_already_rigged_input_rigged_again(sample_usdc, tmp_path):
    first = tmp_path / "first.usdc"
    assert main(["--quiet", "rig", str(sample_usdc), "-o", str(first)]) == 0
    patched, anew = _rig_both_ways(first, tmp_path, "--weights", "rigid")
    assert _composed(patched) == _composed(anew)


def test_a_layered_input_is_patched_to_its_flattened_content(sample_usdc, tmp_path):
    from pxr import Sdf, Usd

    shutil.copy(sample_usdc, tmp_path / "body.usdc")
    stage = Usd.Stage.CreateNew(str(tmp_path / "shot.usdc"))
    stage.GetRootLayer().subLayerPaths.append("body.usdc")
    extra = stage.DefinePrim("/Extra", "Xform")
    extra.GetReferences().AddReference(Sdf.Reference("body.usdc", "/Humanoid/Body"))
    stage.SetDefaultPrim(stage.GetPrimAtPath("/Humanoid"))
    stage.GetRootLayer().Save()
    patched, anew = _rig_both_ways(tmp_path / "shot.usdc", tmp_path, "--mesh", "/Humanoid/Body")
    assert _composed(patched) == _composed(anew)


def test_variants_are_written_anew(sample_usdc, tmp_path):
    from pxr import Usd

    from kinskel_usd.usd.layer_patch import save_as_patched_copy

    asset = tmp_path / "varied.usdc"
    shutil.copy(sample_usdc, asset)
    stage = Usd.Stage.Open(str(asset))
    look = stage.GetPrimAtPath("/Humanoid").GetVariantSets().AddVariantSet("look")
    look.AddVariant("plain")
    look.SetVariantSelection("plain")
    stage.GetRootLayer().Save()
    varied = Usd.Stage.Open(str(asset))
    assert not save_as_patched_copy(varied.GetRootLayer(), asset, tmp_path / "out.usdc")
    patched, anew = _rig_both_ways(asset, tmp_path)
    assert _composed(patched) == _composed(anew)


def test_an_animated_usdc_holds_what_writing_anew_holds(sample_usdc, tmp_path):
    from realdata import DATA, need_data

    need_data()
    walk = DATA / "motion/cmu_cgspeed/02_01_walk.bvh"
    patched, anew = tmp_path / "walk.usdc", tmp_path / "walk.usda"
    for output in (patched, anew):
        assert main(["--quiet", "animate", str(sample_usdc), str(walk), "-o", str(output)]) == 0
    assert _composed(patched) == _composed(anew)
