"""The Python API on a stage in memory, authoring at a session layer or a sublayer."""
import numpy as np
import pytest
from pxr import Sdf, Usd, UsdSkel

import kinskel_usd
from kinskel_usd.mesh_files import MeshPart
from kinskel_usd.sample import sample_humanoid
from kinskel_usd.usd.asset import build_asset


_KEEP = []  # anonymous layers live as long as something holds them


def _asset_layer():
    mesh, markers, _ = sample_humanoid()
    layer = Sdf.Layer.CreateAnonymous("asset")
    stage = Usd.Stage.Open(layer)
    build_asset(stage, "Humanoid", [MeshPart("Body", mesh)], markers, up_axis="Y", meters_per_unit=1)
    _KEEP.append(layer)
    return layer


def test_rig_authors_only_at_the_session_layer():
    asset = _asset_layer()
    before = asset.ExportToString()
    stage = Usd.Stage.Open(asset)
    stage.SetEditTarget(Usd.EditTarget(stage.GetSessionLayer()))
    result = kinskel_usd.rig(stage)
    assert asset.ExportToString() == before  # the asset's own layer is untouched
    session = stage.GetSessionLayer()
    assert session.GetPrimAtPath(result.skeleton_path) is not None
    assert stage.GetPrimAtPath("/Humanoid").IsA(UsdSkel.Root)
    assert stage.GetPrimAtPath("/Humanoid/Body").HasAPI(UsdSkel.BindingAPI)
    assert len(result.joints) == 19 and result.report["contraction"]["contracted"]


def test_rig_into_a_sublayer_then_retarget(tmp_path):
    asset = _asset_layer()
    rig_layer = Sdf.Layer.CreateAnonymous("rig")
    root = Sdf.Layer.CreateAnonymous("shot")
    root.subLayerPaths.append(rig_layer.identifier)
    root.subLayerPaths.append(asset.identifier)
    stage = Usd.Stage.Open(root)
    stage.SetEditTarget(Usd.EditTarget(rig_layer))
    result = kinskel_usd.rig(stage, markers=None)
    assert rig_layer.GetPrimAtPath(result.skeleton_path) is not None
    from realdata import DATA, need_data

    need_data()
    moved = kinskel_usd.retarget(stage, DATA / "motion/makehuman/walk1.bvh")
    assert rig_layer.GetPrimAtPath(moved.animation) is not None
    assert moved.frames == 14 and moved.fps == 24 and moved.joint_map["LeftLeg"] == "LoLeg_L"
    assert moved.report["foot_contacts"] and moved.warnings == []
    assert rig_layer.timeCodesPerSecond == 24 and rig_layer.endTimeCode == 14


def test_bad_input_raises_the_documented_error_type():
    stage = Usd.Stage.CreateInMemory()
    # named as a stage in memory, not as usd-core's default tag for one ("tmp.usda")
    with pytest.raises(kinskel_usd.BadInputError, match="^the stage in memory: the stage has no Mesh prim"):
        kinskel_usd.rig(stage)
    with pytest.raises(kinskel_usd.BadInputError, match="^shot.usda: the stage has no Mesh prim"):
        kinskel_usd.rig(Usd.Stage.CreateInMemory("shot.usda"))
    asset = _asset_layer()
    with pytest.raises(kinskel_usd.BadInputError, match="needs at least 2"):
        kinskel_usd.rig(Usd.Stage.Open(asset), markers={"Hips": np.array([0.0, 1.0, 0.1])},
                        options=kinskel_usd.RigOptions(propose="never"))
