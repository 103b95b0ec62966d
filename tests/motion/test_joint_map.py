"""The automatic joint map on the CMU skeleton renamed in other rigs' conventions."""
import numpy as np
import pytest

from kinskel_usd.motion.bvh import parse_bvh, world_transforms
from kinskel_usd.motion.joint_map import automatic_joint_map
from realdata import CMU_PARENTS, DATA, MARKED

WALK = DATA / "motion/cmu_cgspeed/02_01_walk.bvh"

#: CMU joint -> its name in each convention (joints a rig has no counterpart for get a
#: neutral name); the limb joints are what the map must find.
CONVENTIONS = {
    "mixamo": {"Hips": "mixamorig:Hips", "LowerBack": "mixamorig:Spine", "Spine": "mixamorig:Spine1",
               "Spine1": "mixamorig:Spine2", "Neck": "mixamorig:Neck", "Neck1": "extra_neck",
               "Head": "mixamorig:Head", "{S}Shoulder": "mixamorig:{S}Shoulder", "{S}Arm": "mixamorig:{S}Arm",
               "{S}ForeArm": "mixamorig:{S}ForeArm", "{S}Hand": "mixamorig:{S}Hand",
               "{S}UpLeg": "mixamorig:{S}UpLeg", "{S}Leg": "mixamorig:{S}Leg",
               "{S}Foot": "mixamorig:{S}Foot", "{S}ToeBase": "mixamorig:{S}ToeBase"},
    "unreal": {"Hips": "pelvis", "LowerBack": "spine_01", "Spine": "spine_02", "Spine1": "spine_03",
               "Neck": "neck_01", "Neck1": "neck_02", "Head": "head", "{S}Shoulder": "clavicle_{s}",
               "{S}Arm": "upperarm_{s}", "{S}ForeArm": "lowerarm_{s}", "{S}Hand": "hand_{s}",
               "{S}UpLeg": "thigh_{s}", "{S}Leg": "calf_{s}", "{S}Foot": "foot_{s}", "{S}ToeBase": "ball_{s}"},
    "unity": {"Hips": "Hips", "LowerBack": "Spine", "Spine": "Chest", "Spine1": "UpperChest",
              "Neck": "Neck", "Neck1": "extra_neck", "Head": "Head", "{S}Shoulder": "{S}Shoulder",
              "{S}Arm": "{S}UpperArm", "{S}ForeArm": "{S}LowerArm", "{S}Hand": "{S}Hand",
              "{S}UpLeg": "{S}UpperLeg", "{S}Leg": "{S}LowerLeg", "{S}Foot": "{S}Foot", "{S}ToeBase": "{S}Toes"},
    "smpl": {"Hips": "pelvis", "LowerBack": "spine1", "Spine": "spine2", "Spine1": "spine3",
             "Neck": "neck", "Neck1": "extra_neck", "Head": "head", "{S}Shoulder": "{side}_collar",
             "{S}Arm": "{side}_shoulder", "{S}ForeArm": "{side}_elbow", "{S}Hand": "{side}_wrist",
             "{S}UpLeg": "{side}_hip", "{S}Leg": "{side}_knee", "{S}Foot": "{side}_ankle",
             "{S}ToeBase": "{side}_foot"},
    "daz": {"Hips": "hip", "LowerBack": "abdomen", "Spine": "abdomen2", "Spine1": "chest",
            "Neck": "neck", "Neck1": "extra_neck", "Head": "head", "{S}Shoulder": "{l}Collar",
            "{S}Arm": "{l}Shldr", "{S}ForeArm": "{l}ForeArm", "{S}Hand": "{l}Hand",
            "{S}UpLeg": "{l}Thigh", "{S}Leg": "{l}Shin", "{S}Foot": "{l}Foot", "{S}ToeBase": "{l}Toe"},
}


def _names(convention):
    table = {}
    for cmu, theirs in CONVENTIONS[convention].items():
        for side in ("Left", "Right"):
            table[cmu.format(S=side)] = theirs.format(S=side, s=side[0].lower(), side=side.lower(),
                                                      l=side[0].lower())
    return table


@pytest.fixture(scope="module")
def walk_text():
    if not WALK.is_file():
        pytest.skip(f"real data not found at {WALK}")
    return WALK.read_text()


@pytest.mark.parametrize("convention", sorted(CONVENTIONS))
def test_limbs_map_in_every_convention(convention, walk_text):
    table = _names(convention)
    renamed, extra = [], 0
    for line in walk_text.split("MOTION")[0].splitlines():
        words = line.split()
        if words and words[0] in ("ROOT", "JOINT"):
            name = words[1]
            if name not in table:
                extra += 1
                table[name] = f"helper_{extra}"
            line = line.replace(name, table[name])
        renamed.append(line)
    motion = parse_bvh("\n".join(renamed) + "\nMOTION" + walk_text.split("MOTION")[1])
    positions = world_transforms(motion, slice(0, 1))[0, :, :3, 3]
    target = list(MARKED)
    parents = np.array([target.index(CMU_PARENTS[n]) if CMU_PARENTS[n] else -1 for n in target])
    mapping = automatic_joint_map(motion.names, motion.parents, positions, target, parents)
    limbs = [n for n in target if n.startswith(("Left", "Right"))]
    assert {n: mapping.pairs.get(n) for n in limbs} == {n: table[n] for n in limbs}
    assert mapping.pairs["Hips"] == table["Hips"] and mapping.pairs["Head"] == table["Head"]


def test_sides_come_from_the_rest_pose_when_names_lie(walk_text):
    swapped = walk_text.replace("Left", "TMP").replace("Right", "Left").replace("TMP", "Right")
    head, tail = swapped.split("MOTION")
    head = head.replace("LHipJoint", "TMPJ").replace("RHipJoint", "LHipJoint").replace("TMPJ", "RHipJoint")
    motion = parse_bvh(head + "MOTION" + tail)
    positions = world_transforms(motion, slice(0, 1))[0, :, :3, 3]
    target = list(MARKED)
    parents = np.array([target.index(CMU_PARENTS[n]) if CMU_PARENTS[n] else -1 for n in target])
    mapping = automatic_joint_map(motion.names, motion.parents, positions, target, parents)
    assert mapping.notes and "rest pose" in mapping.notes[0]
    assert mapping.pairs["LeftForeArm"] == "RightForeArm"  # the joint that sits on the left


def test_fingers_map_finger_by_finger_from_the_knuckle_out():
    from kinskel_usd.motion.joint_map import automatic_joint_map

    def hand(names_of):
        names, parents, positions = ["Hips", "Spine", "LeftArm", "LeftForeArm", "LeftHand"], \
            [-1, 0, 1, 2, 3], [[0, 1, 0], [0, 1.3, 0], [0.2, 1.5, 0], [0.5, 1.5, 0], [0.8, 1.5, 0]]
        for f, finger in enumerate(("Thumb", "Index", "Middle", "Ring", "Pinky")):
            parent = 4
            for segment in (1, 2, 3):
                names.append(names_of(finger, segment))
                parents.append(parent)
                parent = len(names) - 1
                positions.append([0.85 + 0.03 * segment, 1.5, 0.02 * (f - 2)])
        return names, np.array(parents), np.array(positions, float)

    mixamo = hand(lambda finger, k: f"Beta:LeftHand{finger}{k}")
    unreal = hand(lambda finger, k: f"{finger.lower()}_0{k}_l")
    mapping = automatic_joint_map(*mixamo, *unreal)
    for finger in ("Thumb", "Index", "Middle", "Ring", "Pinky"):
        for k in (1, 2, 3):
            assert mapping.pairs[f"{finger.lower()}_0{k}_l"] == f"Beta:LeftHand{finger}{k}"
