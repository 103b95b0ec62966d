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
])
def test_names_tell_side_and_role(name, side, role):
    assert naming.side(name) == side
    assert naming.role(name) == role


def test_identifiers_are_valid_and_unique():
    assert naming.unique_identifiers(["mixamorig:Hips", "hip.L", "hip_L", "1st"]) == [
        "mixamorig_Hips", "hip_L", "hip_L_1", "_1st"]
