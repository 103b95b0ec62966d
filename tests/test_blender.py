"""The rigged, posed file opens in Blender as it does in UsdSkel.

Blender (PyPI ``bpy``, Python 3.11) imports the file in a separate process (it carries its
own USD and pins its own numpy). The test installs ``bpy`` into a virtual environment of its
own, ``$KINSKEL_BLENDER_VENV`` (default ``.venv-blender`` in the checkout), kept for the next
run; where that cannot be done it skips, unless ``KINSKEL_REQUIRE_BLENDER=1`` (set by CI)
makes it fail.
"""
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from pxr import Usd, UsdGeom, UsdSkel, Vt

from kinskel_usd.cli.main import main

DUMP = Path(__file__).with_name("blender_dump.py")
Y_UP_TO_Z_UP = np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]], float)


VENV = Path(os.environ.get("KINSKEL_BLENDER_VENV",
                           Path(__file__).resolve().parents[1] / ".venv-blender"))


def _has_bpy(python):
    if not Path(python).exists():
        return False
    done = subprocess.run([str(python), "-c", "import bpy"], capture_output=True, timeout=300)
    return done.returncode == 0


@pytest.fixture(scope="module")
def blender():
    python = VENV / "bin" / "python"
    if _has_bpy(python):
        return python
    if sys.version_info[:2] != (3, 11):
        reason = f"bpy on PyPI needs Python 3.11, this is {sys.version.split()[0]}"
    else:
        steps = [[sys.executable, "-m", "venv", str(VENV)],
                 [str(python), "-m", "pip", "install", "-q", "bpy"]]
        reason = None
        for step in steps:
            done = subprocess.run(step, capture_output=True, text=True, timeout=1800)
            if done.returncode != 0:
                reason = f"could not install bpy: {done.stderr.strip().splitlines()[-1:]}"
                break
        if reason is None and _has_bpy(python):
            return python
        reason = reason or "bpy installed but does not import"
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


def _blender_objects(blender, path, frame, folder):
    """What Blender made of a USD file, at a frame (see blender_dump.py)."""
    out = folder / "blender.json"
    done = subprocess.run([str(blender), str(DUMP), str(path), str(out), str(frame)],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    return json.loads(out.read_text())["objects"]


def test_blender_sees_the_same_armature_weights_and_pose(blender, posed, tmp_path):
    objects = _blender_objects(blender, posed, 1, tmp_path)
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
    objects = _blender_objects(blender, walking, 7, tmp_path)
    armature = next(o for o in objects.values() if o["type"] == "ARMATURE")
    assert armature["action"]  # the SkelAnimation became an action
    theirs, _, _, meters = _usdskel_points(walking, 7)
    height = np.ptp(theirs[:, 1])
    blender_points = np.array(objects["Body"]["points"]) / meters
    assert np.abs(blender_points - theirs @ Y_UP_TO_Z_UP.T).max() <= 1e-4 * height
