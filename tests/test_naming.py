import pytest

from kinskel_usd import naming


@pytest.mark.parametrize("name, side, role", [
    ("LeftUpLeg", "left", "thigh"), ("mixamorig:RightArm", "right", "upper_arm"),
    ("thigh_l", "left", "thigh"), ("Bip01 L Thigh", "left", "thigh"), ("hip.R", "right", "thigh"),
    ("Hips", "centre", "pelvis"), ("pelvis", "centre", "pelvis"), ("LeftHip", "left", "thigh"),
    ("Spine1", "centre", "spine"), ("lShldr", "left", "upper_arm"),
    ("LeftShoulder", "left", "clavicle"), ("RightLeg", "right", "shin"),
    ("arm_joint_L_2", "left", None), ("Head", "centre", "head"),
    ("LeftElbow", "left", "forearm"), ("LoArm_L", "left", "forearm"), ("LeftWrist", "left", "hand"),
    ("RightKnee", "right", "shin"), ("calf_r", "right", "shin"), ("LeftAnkle", "left", "foot"),
    ("LeftToe", "left", "toe"), ("ball_l", "left", "toe"), ("__UpLeg_L", "left", None),
    ("LHipJoint", "left", None),
    ("Beta:LeftArm", "left", "upper_arm"), ("mixamorig1:LeftUpLeg", "left", "thigh"),
    ("spine.001", "centre", "spine"), ("face", "centre", "head"), ("shin.L", "left", "shin"),
    ("upper_arm.R", "right", "upper_arm"), ("UpperLeg_L", "left", "thigh"),
    ("LowerLeg_R", "right", "shin"), ("Toes_L", "left", "toe"), ("LowerArm_L", "left", "forearm"),
    ("Shoulder_L", "left", "clavicle"), ("L_Thigh", "left", "thigh"), ("joint_Root", "centre", None),
    ("Reference", "centre", None),
])


def test_names_tell_side_and_role(name, side, role):
    assert naming.side(name) == side
    assert naming.role(name) == role


def test_identifiers_are_valid_and_unique():
    assert naming.unique_identifiers(["mixamorig:Hips", "hip.L", "hip_L", "1st"]) == [
        "mixamorig_Hips", "hip_L", "hip_L_1", "_1st"]


@pytest.mark.parametrize("name, finger", [
    ("LeftHandIndex2", (1, 2)), ("mixamorig1:RightHandThumb1", (0, 1)), ("index_02_l", (1, 2)),
    ("f_index.02.L", (1, 2)), ("LThumb", (0, 0)), ("RightHandPinky3", (4, 3)),
    ("LeftHand", None), ("LeftArm", None), ("ring_01_r", (3, 1)),
])
def test_finger_joints(name, finger):
    assert naming.finger(name) == finger


def test_a_prefix_shared_by_every_joint():
    assert naming.shared_prefix(["Character1_Hips", "Character1_LeftUpLeg"]) == "Character1_"
    assert naming.shared_prefix(["Hips", "Spine"]) == ""
    assert naming.shared_prefix(["upper_arm.L", "upper_leg.L"]) == ""
