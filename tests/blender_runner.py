"""Blender (PyPI ``bpy``) in a virtual environment of its own, run in a separate process.

It carries its own USD and pins its own numpy, so it never shares the test's interpreter.
``$KINSKEL_BLENDER_VENV`` holds it (default: ``blender-venv`` in the user's cache folder,
``$XDG_CACHE_HOME/kinskel_usd`` or ``~/.cache/kinskel_usd``, outside the checkout).
"""
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

DUMP = Path(__file__).with_name("blender_dump.py")
_CACHE = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "kinskel_usd"
VENV = Path(os.environ.get("KINSKEL_BLENDER_VENV", _CACHE / "blender-venv"))
PYTHON = VENV / "bin" / "python"


def has_bpy(python=PYTHON):
    if not Path(python).exists():
        return False
    done = subprocess.run([str(python), "-c", "import bpy"], capture_output=True, timeout=300)
    return done.returncode == 0


def install_bpy():
    """Install bpy into ``VENV``; returns None, or why it could not be done."""
    if sys.version_info[:2] != (3, 11):
        return f"bpy on PyPI needs Python 3.11, this is {sys.version.split()[0]}"
    for step in ([sys.executable, "-m", "venv", str(VENV)],
                 [str(PYTHON), "-m", "pip", "install", "-q", "bpy"]):
        done = subprocess.run(step, capture_output=True, text=True, timeout=1800)
        if done.returncode != 0:
            return f"could not install bpy: {done.stderr.strip().splitlines()[-1:]}"
    return None if has_bpy() else "bpy installed but does not import"


def blender_objects(python, path, frame, folder, *, automatic_weights=False):
    """What Blender made of a USD file at a frame (see blender_dump.py)."""
    out = Path(folder) / "blender.json"
    command = [str(python), str(DUMP), str(path), str(out), str(frame)]
    if automatic_weights:
        command.append("--automatic-weights")
    done = subprocess.run(command, capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr[-2000:]
    return json.loads(out.read_text())["objects"]


def group_weights(entry, joint_names):
    """Dense ``(v, joints)`` weights from a dumped mesh's vertex groups (by leaf name),
    normalised per vertex as Blender's Armature modifier does."""
    leaf = [name.split("/")[-1] for name in joint_names]
    dense = np.zeros((len(entry["weights"]), len(leaf)))
    for vertex, groups in enumerate(entry["weights"]):
        for group, weight in groups:
            if group in leaf:
                dense[vertex, leaf.index(group)] += weight
    total = dense.sum(axis=1, keepdims=True)
    return dense / np.where(total > 0, total, 1.0)


def bound_mesh(path):
    """``(mesh name, points, joint names, dense weights)`` of the one skinned mesh of a file."""
    from pxr import Usd, UsdGeom, UsdSkel

    from deformation_figures import dense_weights

    stage = Usd.Stage.Open(str(path))
    prim = next(p for p in stage.Traverse()
                if p.IsA(UsdGeom.Mesh) and p.HasAPI(UsdSkel.BindingAPI))
    binding = UsdSkel.BindingAPI(prim)
    joints = list(binding.GetSkeleton().GetJointsAttr().Get())
    points = np.array(UsdGeom.Mesh(prim).GetPointsAttr().Get(), float)
    size = binding.GetJointIndicesPrimvar().GetElementSize()
    indices = np.array(binding.GetJointIndicesPrimvar().Get()).reshape(len(points), size)
    weights = np.array(binding.GetJointWeightsPrimvar().Get(), float).reshape(len(points), size)
    return prim.GetName(), points, joints, dense_weights(indices, weights, len(joints))
