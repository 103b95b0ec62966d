"""A walk cycle the project makes itself, on a CMU-named skeleton fitted to given joints.

Used by ``kinskel demo``: the clip is written as BVH and read back, so the demo exercises
the real BVH path. Frame 0 is a T-pose, as in CMU's conversions.
"""
from __future__ import annotations

import numpy as np

from .bvh import Motion

#: (joint, parent) of the clip's skeleton: CMU names, parents first.
SKELETON = (
    ("Hips", None), ("Spine", "Hips"), ("Spine1", "Spine"), ("Neck", "Spine1"), ("Head", "Neck"),
    ("LeftArm", "Spine1"), ("LeftForeArm", "LeftArm"), ("LeftHand", "LeftForeArm"),
    ("RightArm", "Spine1"), ("RightForeArm", "RightArm"), ("RightHand", "RightForeArm"),
    ("LeftUpLeg", "Hips"), ("LeftLeg", "LeftUpLeg"), ("LeftFoot", "LeftLeg"),
    ("LeftToeBase", "LeftFoot"),
    ("RightUpLeg", "Hips"), ("RightLeg", "RightUpLeg"), ("RightFoot", "RightLeg"),
    ("RightToeBase", "RightFoot"),
)


def walk_cycle(joints, *, frames=121, fps=30.0, cycles=2.0, stride=0.7):
    """A walk in the T-pose-at-rest convention of CMU files.

    Parameters
    ----------
    joints : dict of str to (3,) ndarray
        Joint positions of a standing body (+Y up, facing +Z, metres), CMU names; the clip's
        bone offsets come from them, with the arms laid out horizontally (T-pose).
    frames : int
        Frames after the T-pose frame 0.
    fps : float
    cycles : float
        Gait cycles (two steps each) over the clip.
    stride : float
        Distance covered per cycle, in metres for a 1.75 m body.

    Returns
    -------
    Motion
        Channels: 6 on the root (Xposition Yposition Zposition Zrotation Yrotation Xrotation),
        3 rotations (ZYX) elsewhere, degrees.
    """
    names = [n for n, _ in SKELETON]
    parents = np.array([names.index(p) if p else -1 for _, p in SKELETON])
    rest = {n: np.asarray(joints[n], float) for n in names}
    for side, sign in (("Left", 1.0), ("Right", -1.0)):  # arms out sideways: a T-pose at rest
        shoulder = rest[f"{side}Arm"]
        upper = np.linalg.norm(rest[f"{side}ForeArm"] - shoulder)
        lower = np.linalg.norm(rest[f"{side}Hand"] - rest[f"{side}ForeArm"])
        rest[f"{side}ForeArm"] = shoulder + [sign * upper, 0, 0]
        rest[f"{side}Hand"] = rest[f"{side}ForeArm"] + [sign * lower, 0, 0]
    offsets = np.array([rest[n] - (rest[names[p]] if p >= 0 else 0.0) for n, p in zip(names, parents)])
    height = max(rest["Head"][1] - min(rest["LeftToeBase"][1], rest["RightToeBase"][1]), 1e-9) / 0.9
    t = np.arange(frames) / fps
    phase = 2 * np.pi * cycles * t / t[-1] if frames > 1 else np.zeros(1)
    columns = {n: np.zeros((frames, 3)) for n in names}  # (z, y, x) degrees per joint
    for side, shift in (("Left", 0.0), ("Right", np.pi)):
        swing = np.sin(phase + shift)
        columns[f"{side}UpLeg"][:, 2] = -25 * swing  # thigh forwards and back (about X)
        # the knee bends most as the thigh swings forwards past the vertical (early swing)
        columns[f"{side}Leg"][:, 2] = 55 * (1 + np.cos(phase + shift + 0.3)) / 2
        columns[f"{side}Foot"][:, 2] = -10 * np.sin(phase + shift + 1.2)
        arm_sign = 1.0 if side == "Left" else -1.0
        columns[f"{side}Arm"][:, 0] = -arm_sign * 70  # arms down from the T-pose (about Z)
        columns[f"{side}Arm"][:, 2] = 20 * swing  # swing opposite to the leg of its side
        columns[f"{side}ForeArm"][:, 1] = arm_sign * 15 * (1 + np.sin(phase + shift)) / 2
    columns["Spine"][:, 1] = 4 * np.sin(phase)  # the trunk turns with the steps
    columns["Hips"][:, 0] = 3 * np.sin(phase)
    distance = stride * height / 1.75 * cycles * t / max(t[-1], 1e-9)
    bob = 0.015 * height / 1.75 * np.cos(2 * phase)
    root = rest["Hips"] + np.stack([np.zeros(frames), bob, distance], axis=1)
    rows = [np.concatenate([root[:, None, :][:, 0], columns["Hips"]], axis=1)]
    rows += [columns[n] for n in names[1:]]
    values = np.concatenate(rows, axis=1)
    t_pose = np.zeros((1, values.shape[1]))
    t_pose[0, :3] = rest["Hips"]
    values = np.concatenate([t_pose, values])
    channels = [("Xposition", "Yposition", "Zposition", "Zrotation", "Yrotation", "Xrotation")]
    channels += [("Zrotation", "Yrotation", "Xrotation")] * (len(names) - 1)
    ends = {names.index(n): np.array([0.0, 0.1 * height, 0.0]) for n in ("Head",)}
    for side in ("Left", "Right"):
        ends[names.index(f"{side}Hand")] = np.array([(1 if side == "Left" else -1) * 0.08 * height, 0, 0])
        ends[names.index(f"{side}ToeBase")] = np.array([0.0, 0.0, 0.03 * height])
    return Motion(tuple(names), parents, offsets, tuple(channels), ends, values, 1.0 / fps)
