"""The same CMU motion written the ways other tools write BVH (for retargeting tests).

Each function takes a :class:`~kinskel_usd.motion.bvh.Motion` and returns another that
holds the same movement: joints renamed into another naming (with a namespace), a rest
pose with every bone along +X, a ``Root`` joint above the hips carrying the travel, root
positions measured from the root's OFFSET, six channels on every joint, or the first
frames cut so that the clip starts mid-stride.
"""
from dataclasses import replace

import numpy as np
from scipy.spatial.transform import Rotation

from kinskel_usd.motion.bvh import local_transforms, world_transforms
from kinskel_usd.skeleton_tree import children_lists

_SIDED = {"Shoulder": ("shoulder.{s}", "Shoulder_{S}", "clavicle_{s}"),
          "Arm": ("upper_arm.{s}", "UpperArm_{S}", "upperarm_{s}"),
          "ForeArm": ("forearm.{s}", "LowerArm_{S}", "lowerarm_{s}"),
          "Hand": ("hand.{s}", "Hand_{S}", "hand_{s}"),
          "UpLeg": ("thigh.{s}", "UpperLeg_{S}", "thigh_{s}"),
          "Leg": ("shin.{s}", "LowerLeg_{S}", "calf_{s}"),
          "Foot": ("foot.{s}", "Foot_{S}", "foot_{s}"),
          "ToeBase": ("toe.{s}", "Toes_{S}", "ball_{s}")}
_CENTRE = {"Hips": ("pelvis", "Hips", "pelvis"), "LowerBack": ("spine", "Spine", "spine_01"),
           "Spine": ("spine.001", "Chest", "spine_02"), "Spine1": ("spine.002", "UpperChest", "spine_03"),
           "Neck": ("neck", "Neck", "neck_01"), "Neck1": ("neck.001", "Neck1", "neck_02"),
           "Head": ("face", "Head", "head")}
NAMINGS = ("rigify", "unity", "unreal")


def renamed(motion, naming=None, namespace=""):
    """CMU joint names in another naming (``"rigify"``, ``"unity"``, ``"unreal"``, or None
    for Mixamo's, which CMU's are), behind a namespace such as ``"Beta:"``."""
    column = NAMINGS.index(naming) if naming else None
    names = []
    for name in motion.names:
        new = name
        if column is not None:
            if name in _CENTRE:
                new = _CENTRE[name][column]
            for side, s in (("Left", "L"), ("Right", "R")):
                part = name[len(side):] if name.startswith(side) else None
                if part in _SIDED:
                    pattern = _SIDED[part][column]
                    new = pattern.format(s=s.lower() if naming == "unreal" else s, S=s)
        names.append(namespace + new)
    return replace(motion, names=tuple(names))


def _euler(matrices, channels):
    order = "".join(c[0] for c in channels if c.endswith("rotation"))
    return Rotation.from_matrix(matrices).as_euler(order, degrees=True)


def _write(motion, local, channels, offsets, root_positions="absolute"):
    """A Motion whose channels hold ``local`` (f, k, 4, 4) with these channels and offsets."""
    columns = []
    for j, joint_channels in enumerate(channels):
        rotations = _euler(local[:, j, :3, :3], joint_channels)
        r = 0
        for channel in joint_channels:
            if channel.endswith("position"):
                value = local[:, j, "XYZ".index(channel[0]), 3]
                if motion.parents[j] < 0 and root_positions == "offset":
                    value = value - offsets[j]["XYZ".index(channel[0])]
                columns.append(value)
            else:
                columns.append(rotations[:, r])
                r += 1
    return replace(motion, channels=tuple(tuple(c) for c in channels), offsets=np.asarray(offsets),
                   values=np.column_stack(columns), root_positions="absolute")


def along_x(motion):
    """The same motion from a rest pose with every bone along +X at zero rotation (a game
    engine's), six channels on every joint (Bandai-Namco's, Unity's)."""
    local = local_transforms(motion)
    world = world_transforms(motion)
    children = children_lists(motion.parents)
    turn = np.tile(np.eye(3), (len(motion.names), 1, 1))  # Q_j: +X onto the main child's offset
    for j in range(len(motion.names)):
        kids = [c for c in children[j] if np.linalg.norm(motion.offsets[c]) > 1e-9]
        if kids:
            direction = motion.offsets[kids[0]] / np.linalg.norm(motion.offsets[kids[0]])
            turn[j] = Rotation.align_vectors([direction], [[1.0, 0, 0]])[0].as_matrix()
    offsets = motion.offsets.copy()
    new_world = world.copy()
    for j in range(len(motion.names)):
        new_world[:, j, :3, :3] = world[:, j, :3, :3] @ turn[j]
        p = motion.parents[j]
        if p >= 0:
            offsets[j] = turn[p].T @ motion.offsets[j]
    new_local = new_world.copy()
    for j, p in enumerate(motion.parents):
        if p >= 0:
            new_local[:, j] = np.linalg.inv(new_world[:, p]) @ new_world[:, j]
    new_local[:, motion.parents < 0, :3, 3] = local[:, motion.parents < 0, :3, 3]
    six = [("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation")
           for _ in motion.names]
    for j, p in enumerate(motion.parents):
        if p >= 0:
            new_local[:, j, :3, 3] = offsets[j]
    ends = {j: turn[j].T @ v for j, v in motion.end_sites.items()}
    return replace(_write(motion, new_local, six, offsets), end_sites=ends)


def with_root_above(motion, name="Root"):
    """A new root joint above the old one that carries the horizontal travel (and its
    heading stays on the old root)."""
    local = local_transforms(motion)
    root = int(np.flatnonzero(motion.parents < 0)[0])
    travel = local[:, root, :3, 3].copy()
    travel[:, 1] = 0.0
    new_root = np.tile(np.eye(4), (motion.frames, 1, 1))
    new_root[:, :3, 3] = travel
    local[:, root, :3, 3] -= travel
    parents = np.concatenate([[-1], np.where(motion.parents < 0, 0, motion.parents + 1)])
    joined = np.concatenate([new_root[:, None], local], axis=1)
    moved = replace(motion, names=(name,) + motion.names, parents=parents,
                    offsets=np.vstack([np.zeros(3), motion.offsets]),
                    channels=(("Xposition", "Yposition", "Zposition", "Zrotation", "Yrotation",
                               "Xrotation"),) + motion.channels,
                    end_sites={j + 1: v for j, v in motion.end_sites.items()})
    return _write(moved, joined, moved.channels, moved.offsets)


def root_from_offset(motion):
    """Root positions written as offsets from an OFFSET at the root's mean position (as
    Blender's Rigify export writes them)."""
    local = local_transforms(motion)
    root = int(np.flatnonzero(motion.parents < 0)[0])
    offsets = motion.offsets.copy()
    offsets[root] = local[:, root, :3, 3].mean(axis=0)
    return _write(motion, local, motion.channels, offsets, root_positions="offset")


def cut(motion, frames):
    """The clip without its first ``frames`` frames (it starts mid-motion)."""
    return replace(motion, values=motion.values[frames:])
