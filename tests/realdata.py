"""Real data from ../shared/data and markers clicked on it the way a user would."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"
MESHES = DATA / "meshes"

#: The 19 markers of the rig issue (MakeHuman / CMU names).
MARKED = ("Hips", "Spine", "Spine1", "Neck", "Head") + tuple(
    side + part for side in ("Left", "Right")
    for part in ("Arm", "ForeArm", "Hand", "UpLeg", "Leg", "Foot", "ToeBase"))
TRUNK = ("Hips", "Spine", "Spine1", "Neck", "Head")
LIMBS = tuple(n for n in MARKED if n not in TRUNK)

#: CMU parent of each marked joint, restricted to the marked joints.
CMU_PARENTS = {
    "Hips": None, "Spine": "Hips", "Spine1": "Spine", "Neck": "Spine1", "Head": "Neck",
    **{f"{s}Arm": "Spine1" for s in ("Left", "Right")},
    **{f"{s}ForeArm": f"{s}Arm" for s in ("Left", "Right")},
    **{f"{s}Hand": f"{s}ForeArm" for s in ("Left", "Right")},
    **{f"{s}UpLeg": "Hips" for s in ("Left", "Right")},
    **{f"{s}Leg": f"{s}UpLeg" for s in ("Left", "Right")},
    **{f"{s}Foot": f"{s}Leg" for s in ("Left", "Right")},
    **{f"{s}ToeBase": f"{s}Foot" for s in ("Left", "Right")},
}

#: glTF sample rigs (Cesium Man, Rigged Figure) -> MakeHuman names
GLTF_NAMES = {
    "torso_joint_1": "Hips", "torso_joint_2": "Spine", "torso_joint_3": "Spine1",
    "neck_joint_1": "Neck", "neck_joint_2": "Head",
    **{f"arm_joint_{s[0]}_{k}": f"{s}{p}" for s in ("Left", "Right")
       for k, p in ((1, "Arm"), (2, "ForeArm"), (3, "Hand"))},
    **{f"leg_joint_{s[0]}_{k}": f"{s}{p}" for s in ("Left", "Right")
       for k, p in ((1, "UpLeg"), (2, "Leg"), (3, "Foot"), (5, "ToeBase"))},
}


def need_data():
    if not MESHES.is_dir():
        pytest.skip(f"real data not found at {DATA} (clone ../shared beside the project)")


def _load_obj_or_ply(path):
    import trimesh

    mesh = trimesh.load(path, process=False, force="mesh")
    return np.asarray(mesh.vertices, float), np.asarray(mesh.faces, np.int64)


#: name -> (mesh file, joints file, facing direction, up)
BODIES = {
    "mh_base_neutral": ("makehuman/mh_base_neutral.obj", "makehuman/mh_base_neutral.joints.json", (0, 0, 1)),
    "mh_male_young_average": ("makehuman/mh_male_young_average.obj", "makehuman/mh_male_young_average.joints.json", (0, 0, 1)),
    "mh_female_young_average": ("makehuman/mh_female_young_average.obj", "makehuman/mh_female_young_average.joints.json", (0, 0, 1)),
    "mh_female_young_athletic": ("makehuman/mh_female_young_athletic.obj", "makehuman/mh_female_young_athletic.joints.json", (0, 0, 1)),
    "cesium_man": ("cesiumman/CesiumMan.rest_mesh.ply", "cesiumman/CesiumMan.joints_named.json", (1, 0, 0)),
    "rigged_figure": ("riggedfigure/RiggedFigure.rest_mesh.ply", "riggedfigure/RiggedFigure.joints_named.json", (0, 0, 1)),
}

#: Where each body's own rig puts its spine (:attr:`RigOptions.spine`): MakeHuman's in the
#: back of the trunk, every other source's in the middle.
SPINE = {name: "back" if name.startswith("mh_") else "middle" for name in BODIES}


def body(name):
    """``(points, triangles, truth, front)``: a real body, its ground-truth joints (MakeHuman
    names) and the direction it faces."""
    need_data()
    mesh_file, joints_file, front = BODIES[name]
    points, triangles = _load_obj_or_ply(MESHES / mesh_file)
    truth = json.loads((MESHES / joints_file).read_text())
    truth = {GLTF_NAMES.get(k, k): np.array(v, float) for k, v in truth.items()}
    return points, triangles, truth, np.array(front, float)


def clicked_markers(points, triangles, truth, front, names=MARKED):
    """Markers as a user clicks them: each true joint seen from the front, on the first
    surface the viewing ray hits."""
    from kinskel_usd.geometry.clicking import markers_seen_from

    return markers_seen_from(front, points, triangles, {n: truth[n] for n in names})


def makehuman_skeleton(name="mh_base_neutral"):
    """The skeleton ``rig_mesh`` makes inside a MakeHuman body from its clicked markers."""
    import warnings

    from kinskel_usd.model import Markers, PolygonMesh
    from kinskel_usd.options import RigOptions
    from kinskel_usd.pipeline.rig import rig_mesh

    points, triangles, truth, front = body(name)
    markers = clicked_markers(points, triangles, truth, front)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return rig_mesh(PolygonMesh(points, np.full(len(triangles), 3), triangles.ravel()),
                        Markers(tuple(markers), np.array(list(markers.values()))),
                        options=RigOptions(spine=SPINE[name])).skeleton


def import_makehuman_asset(folder, name="mh_base_neutral"):
    """``kinskel import`` of a MakeHuman body with its clicked markers into ``folder``.

    Returns ``(asset path, markers)``.
    """
    import kinskel_usd

    points, triangles, truth, front = body(name)
    markers = clicked_markers(points, triangles, truth, front)
    markers_file = Path(folder) / "markers.json"
    markers_file.write_text(json.dumps({k: v.tolist() for k, v in markers.items()}))
    asset = Path(folder) / "body.usda"
    kinskel_usd.import_mesh(MESHES / f"makehuman/{name}.obj", asset, markers=markers_file,
                            up_axis="Y", meters_per_unit=0.1)
    return asset, markers


#: Characters from other sources: (mesh file, joints file, their joint for each marked
#: MakeHuman name). RobotExpressive has no toe joint; its feet are the rig's foot pivots.
_UNREAL = {"Hips": "pelvis", "Spine": "spine_02", "Spine1": "spine_03", "Neck": "neck_01",
           "Head": "Head"}
_ROBOT = {"Hips": "Hips", "Spine": "Abdomen", "Spine1": "Torso", "Neck": "Neck", "Head": "Head"}
for _side, _u, _r in (("Left", "l", "L"), ("Right", "r", "R")):
    _UNREAL.update({f"{_side}Arm": f"upperarm_{_u}", f"{_side}ForeArm": f"lowerarm_{_u}",
                    f"{_side}Hand": f"hand_{_u}", f"{_side}UpLeg": f"thigh_{_u}",
                    f"{_side}Leg": f"calf_{_u}", f"{_side}Foot": f"foot_{_u}",
                    f"{_side}ToeBase": f"ball_{_u}"})
    _ROBOT.update({f"{_side}Arm": f"UpperArm.{_r}", f"{_side}ForeArm": f"LowerArm.{_r}",
                   f"{_side}Hand": f"Palm2.{_r}", f"{_side}UpLeg": f"UpperLeg.{_r}",
                   f"{_side}Leg": f"LowerLeg.{_r}", f"{_side}Foot": f"Foot.{_r}"})
CHARACTERS = {
    "quaternius_male": ("quaternius/Superhero_Male_FullBody.rest_mesh.ply",
                        "quaternius/Superhero_Male_FullBody.joints.json", _UNREAL),
    "robot_expressive": ("robotexpressive/RobotExpressive.rest_mesh.ply",
                         "robotexpressive/RobotExpressive.joints.json", _ROBOT),
}


def character(name):
    """``(points, triangles, truth)`` of a character from another source, its true joints
    under the MakeHuman names it has (both face +Z)."""
    need_data()
    mesh_file, joints_file, names = CHARACTERS[name]
    points, triangles = _load_obj_or_ply(MESHES / mesh_file)
    joints = json.loads((MESHES / joints_file).read_text())
    return points, triangles, {ours: np.array(joints[theirs], float) for ours, theirs in names.items()}
