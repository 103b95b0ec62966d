"""The rigged, posed file opens in Blender as it does in UsdSkel.

Blender (PyPI ``bpy``, Python 3.11) imports the file in a separate process (it carries its
own USD and pins its own numpy). The test installs ``bpy`` into a virtual environment of its
own, ``$KINSKEL_BLENDER_VENV`` (default ``~/.cache/kinskel_usd/blender-venv``, outside the
checkout), kept for the next run; where that cannot be done it skips, unless ``KINSKEL_REQUIRE_BLENDER=1`` (set by CI)
makes it fail.
"""
import os

import numpy as np
import pytest
from pxr import Usd, UsdGeom, UsdSkel, Vt

from kinskel_usd.cli.main import main
from blender_runner import (PYTHON, blender_objects, bound_mesh, group_weights, has_bpy,
                            install_bpy)
from deformation_figures import BENDS, agreement

pytestmark = pytest.mark.slow

Y_UP_TO_Z_UP = np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]], float)


@pytest.fixture(scope="module")
def blender():
    if has_bpy():
        return PYTHON
    reason = install_bpy()
    if reason is None:
        return PYTHON
    if os.environ.get("KINSKEL_REQUIRE_BLENDER") == "1":
        pytest.fail(reason)
    pytest.skip(reason)


@pytest.fixture(scope="module")
def posed(tmp_path_factory):
    folder = tmp_path_factory.mktemp("blender")
    assert main(["--quiet", "sample", "-o", str(folder)]) == 0
    assert main(["--quiet", "rig", str(folder / "humanoid.usda"), "-o", str(folder / "rigged.usda")]) == 0
    assert main(["--quiet", "pose", str(folder / "rigged.usda"), "--joint", "LeftForeArm",
                 "--rotate", "X", "90", "--joint", "RightLeg", "--rotate", "X", "-60",
                 "-o", str(folder / "posed.usda")]) == 0
    return folder / "posed.usda"


@pytest.fixture(scope="module")
def walking(posed):
    folder = posed.parent
    from realdata import DATA

    clip = DATA / "motion/makehuman/walk1.bvh"
    if not clip.is_file():
        pytest.skip(f"real data not found at {clip}")
    assert main(["--quiet", "retarget", str(folder / "rigged.usda"), str(clip), "-o",
                 str(folder / "walking.usda")]) == 0
    return folder / "walking.usda"


def _usdskel_points(path, time):
    stage = Usd.Stage.Open(str(path))
    cache = UsdSkel.Cache()
    root = UsdSkel.Root(stage.GetDefaultPrim())
    cache.Populate(root, Usd.TraverseInstanceProxies())
    skeleton = next(p for p in stage.Traverse() if p.IsA(UsdSkel.Skeleton))
    query = cache.GetSkelQuery(UsdSkel.Skeleton(skeleton))
    mesh = stage.GetPrimAtPath("/Humanoid/Body")
    skinning = cache.GetSkinningQuery(mesh)
    points = Vt.Vec3fArray(UsdGeom.Mesh(mesh).GetPointsAttr().Get())
    assert skinning.ComputeSkinnedPoints(query.ComputeSkinningTransforms(time), points, time)
    joints = [j.split("/")[-1] for j in UsdSkel.Skeleton(skeleton).GetJointsAttr().Get()]
    n = len(points)
    indices = np.array(skinning.GetJointIndicesPrimvar().Get()).reshape(n, -1)
    weights = np.array(skinning.GetJointWeightsPrimvar().Get()).reshape(n, -1)
    influencing = {joints[i] for i in np.unique(indices[weights > 1e-5])}
    meters = UsdGeom.GetStageMetersPerUnit(stage)
    return np.array(points, dtype=np.float64), joints, influencing, meters


def test_blender_sees_the_same_armature_weights_and_pose(blender, posed, tmp_path):
    objects = blender_objects(blender, posed, 1, tmp_path)
    theirs, joints, influencing, meters = _usdskel_points(posed, 1)
    armature = next(o for o in objects.values() if o["type"] == "ARMATURE")
    assert sorted(armature["bones"]) == sorted(joints)
    body = objects["Body"]
    assert ["ARMATURE", "Skel"] in body["modifiers"]
    assert influencing <= set(body["groups"])
    blender_points = np.array(body["points"]) / meters  # Blender works in metres
    height = np.ptp(theirs[:, 1])
    assert np.abs(blender_points - theirs @ Y_UP_TO_Z_UP.T).max() <= 1e-4 * height


def test_blender_plays_the_retargeted_motion_as_usdskel_does(blender, walking, tmp_path):
    objects = blender_objects(blender, walking, 7, tmp_path)
    armature = next(o for o in objects.values() if o["type"] == "ARMATURE")
    assert armature["action"]  # the SkelAnimation became an action
    theirs, _, _, meters = _usdskel_points(walking, 7)
    height = np.ptp(theirs[:, 1])
    blender_points = np.array(objects["Body"]["points"]) / meters
    assert np.abs(blender_points - theirs @ Y_UP_TO_Z_UP.T).max() <= 1e-4 * height


@pytest.fixture(scope="module")
def makehuman_rigged(tmp_path_factory):
    from realdata import import_makehuman_asset

    folder = tmp_path_factory.mktemp("blender_makehuman")
    asset, _ = import_makehuman_asset(folder)
    assert main(["--quiet", "rig", str(asset), "-o", str(folder / "rigged.usda")]) == 0
    return folder / "rigged.usda"


def test_heat_weights_are_blenders_automatic_weights_at_knees_and_elbows(
        blender, makehuman_rigged, tmp_path):
    # Blender weights the same mesh on the same (imported) armature with its own bone heat
    name, points, joints, ours = bound_mesh(makehuman_rigged)
    objects = blender_objects(blender, makehuman_rigged, 1, tmp_path, automatic_weights=True)
    theirs = group_weights(objects[name], joints)
    assert (theirs.sum(axis=1) > 0).all()
    height = np.ptp(points[:, 1])
    leaf = [j.split("/")[-1] for j in joints]
    stage = Usd.Stage.Open(str(makehuman_rigged))
    skeleton = next(UsdSkel.Skeleton(p) for p in stage.Traverse() if p.IsA(UsdSkel.Skeleton))
    rest = np.array(skeleton.GetBindTransformsAttr().Get())
    for joint in BENDS:
        centre = rest[leaf.index(joint)][3, :3]  # USD matrices are row-major, translation last
        near = np.linalg.norm(points - centre, axis=1) < 0.08 * height
        same, apart = agreement(ours, theirs, near)
        assert same >= 0.95, (joint, same)  # the same dominant bone (measured 96.7-99.5 %)
        assert apart <= 0.05, (joint, apart)  # nearly the same blend (measured 0.007-0.031)
