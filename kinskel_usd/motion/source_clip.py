"""What a clip does not say about itself, found from its data.

- **Up**: the direction from the feet to the head (or the top of the trunk), averaged over
  the whole clip, not one frame; snapped to the nearest axis, and unsure (a warning) when
  the clip's own direction strays from it or flips in some frames.
- **Root positions**: absolute, or offsets from the root's OFFSET (Blender's Rigify
  exports): the reading that stands the feet near the ground plane wins; read the wrong
  way the pelvis sits on the floor with the feet below it.
- **Units**: the one that makes the body's height a human height (metres, centimetres,
  inches, decimetres, millimetres, or CMU's 0.056444 m).
- **Reference posture**: the frame to line source and target up in. CMU's converters put a
  T-pose in frame 0 (a jump to frame 1 gives it away); most other clips start from a
  standing posture too, but some start mid-motion: then the frame with the straightest
  legs and arms is taken.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .. import naming
from ..options import axis_name
from .bvh import world_transforms
from .joint_map import body_sides, limb_roles

#: Metres per unit of the BVH units kinskel tells apart, by name.
UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001, "dm": 0.1, "in": 0.0254, "cmu": 0.056444}
#: A human's height in metres, for telling units apart (log-nearest wins).
HUMAN_HEIGHT = 1.7
#: The clip's up is unsure when its mean direction is farther than acos(0.9) = 26 degrees
#: from the axis, or points the other way in more than this share of frames.
UP_ALIGNMENT, UP_FLIPS = 0.9, 0.1
#: A frame 0 this many times farther from frame 1 than frame 1 is from frame 2 is a pose
#: added before the capture (the CMU converters' T-pose).
SYNTHETIC_REFERENCE_JUMP = 8.0
#: Frame 0 is the reference when its legs and arms are within this share of the most
#: stretched frame's.
NEUTRAL_ENOUGH = 0.97
#: Frames looked at to decide things about a long clip.
SAMPLE_FRAMES = 200


@dataclass(frozen=True)
class SourceFacts:
    """What :func:`source_facts` found.

    Attributes
    ----------
    up : (3,) float64 ndarray
        Unit axis (±X, ±Y or ±Z) of the source's up.
    up_sure : bool
    root_positions : str
        ``"absolute"`` or ``"offset"`` (the root's position channels add to its OFFSET).
    units : str
        A key of :data:`UNITS`.
    height : float
        The body's height in the file's units (feet to head in the reference frame).
    reference_frame : int
    synthetic_reference : bool
        The reference frame is a pose added before the capture (left out of the output).
    notes : tuple of str
        Warnings: what is unsure.
    """

    up: np.ndarray
    up_sure: bool
    root_positions: str
    units: str
    height: float
    reference_frame: int
    synthetic_reference: bool
    notes: tuple = ()

    @property
    def metres_per_unit(self):
        return UNITS[self.units]


def source_facts(motion, *, up=None, units=None, reference_frame=None):
    """Up, root positions, units and reference frame of a clip; any of them given is kept.

    Returns ``(facts, motion)``: the motion with ``root_positions`` decided.
    """
    notes = []
    sample = np.unique(np.linspace(0, motion.frames - 1, min(motion.frames, SAMPLE_FRAMES)).astype(int))
    world = world_transforms(motion, sample)
    roles = clip_roles(motion.names, motion.parents, world[0, :, :3, 3])
    found_up, sure = clip_up(world[:, :, :3, 3], motion.parents, roles)
    if up is None:
        up = found_up
        if not sure:
            notes.append(f"the clip's up axis is unsure (taken as {axis_name(up)}); pass "
                         "--source-up to say it")
    up = np.asarray(up, dtype=np.float64)
    motion = _decide_root_positions(motion, world, up, roles)
    full = world_transforms(motion)
    synthetic = _synthetic_reference(full)
    if reference_frame is None:
        reference_frame = 0 if synthetic else _straightest(full, motion.parents, roles, up)
    synthetic = synthetic and reference_frame == 0
    points = full[reference_frame, :, :3, 3]
    height = float(np.ptp(points @ up))
    if units is None:
        units = min(UNITS, key=lambda u: abs(np.log(max(height, 1e-12) * UNITS[u] / HUMAN_HEIGHT)))
    facts = SourceFacts(up, bool(sure), motion.root_positions, units, height, int(reference_frame),
                        bool(synthetic), tuple(notes))
    return facts, motion


def clip_roles(names, parents, positions):
    """Roles of a clip's joints, limb chains put in order (see
    :func:`~kinskel_usd.motion.joint_map.limb_roles`), sides from the pose."""
    return clip_sides_and_roles(names, parents, positions)[1]


def clip_sides_and_roles(names, parents, positions):
    """``(sides, roles)`` of a clip's joints: :data:`~kinskel_usd.naming.LEFT` … from the
    pose (names confirming), roles with limb chains put in order."""
    prefix = len(naming.shared_prefix(names))
    names = [n[prefix:] for n in names]
    sides, _ = body_sides(names, parents, positions)
    return sides, limb_roles(names, parents, sides, positions)


def clip_up(points, parents, roles):
    """``(axis, sure)``: the unit axis nearest the mean feet-to-head direction over the
    frames ``(f, k, 3)``."""
    top = [j for j, r in enumerate(roles) if r == "head"] or [j for j, r in enumerate(roles) if r == "neck"]
    low = [j for j, r in enumerate(roles) if r in ("foot", "toe")]
    if top and low:
        direction = points[:, top].mean(axis=1) - points[:, low].mean(axis=1)
    else:  # no head or feet known: from the root to the joint farthest from it
        root = int(np.flatnonzero(np.asarray(parents) < 0)[0])
        offsets = points - points[:, root:root + 1]
        far = int(np.argmax(np.linalg.norm(offsets, axis=2).mean(axis=0)))
        direction = offsets[:, far]
    direction = direction / np.maximum(np.linalg.norm(direction, axis=1), 1e-12)[:, None]
    mean = direction.mean(axis=0)
    k = int(np.argmax(np.abs(mean)))
    axis = np.zeros(3)
    axis[k] = np.sign(mean[k]) or 1.0
    aligned = abs(mean[k]) / max(np.linalg.norm(mean), 1e-12) >= UP_ALIGNMENT
    flips = float(np.mean(direction @ axis < 0))
    return axis, bool(aligned and flips <= UP_FLIPS and top and low)


def _decide_root_positions(motion, world, up, roles):
    """The motion with ``root_positions`` set: ``"offset"`` when the roots' position
    channels read as absolute put the feet well below the ground plane (the pelvis on the
    floor) and read as offsets put them on it."""
    roots = [j for j in np.flatnonzero(motion.parents < 0)
             if any(c.endswith("position") for c in motion.channels[j])
             and np.linalg.norm(motion.offsets[j]) > 0]
    if not roots or motion.root_positions != "absolute":
        return motion
    low = [j for j, r in enumerate(roles) if r in ("foot", "toe")] or list(range(len(motion.names)))
    feet = np.median((world[:, low, :3, 3] @ up).min(axis=1))
    shift = float(motion.offsets[roots[0]] @ up)
    leg = abs(float(np.median((world[:, roots[0], :3, 3] @ up))) - feet) or 1.0
    if abs(feet + shift) < 0.25 * leg < abs(feet):
        return replace(motion, root_positions="offset")
    return motion


def _synthetic_reference(world):
    if len(world) < 3:
        return False
    first = np.linalg.norm(world[1, :, :3, 3] - world[0, :, :3, 3], axis=1).max()
    second = np.linalg.norm(world[2, :, :3, 3] - world[1, :, :3, 3], axis=1).max()
    return bool(first > SYNTHETIC_REFERENCE_JUMP * max(second, 1e-12))


def _straightest(world, parents, roles, up):
    """The frame whose legs are longest from hip to ankle (straight) and whose arms reach
    farthest from shoulder to wrist (not folded): the most neutral standing posture; frame
    0 when it is nearly as neutral."""
    points = world[:, :, :3, 3]
    score = np.zeros(len(points))
    for hip_role, end_role in (("thigh", "foot"), ("upper_arm", "hand")):
        for start in [j for j, r in enumerate(roles) if r == hip_role]:
            ends = [j for j, r in enumerate(roles) if r == end_role and _below(j, start, parents)]
            if ends:
                score += np.linalg.norm(points[:, ends[0]] - points[:, start], axis=1)
    if not score.any() or score[0] >= NEUTRAL_ENOUGH * score.max():
        return 0  # a clip that starts from a neutral posture (most do) keeps it
    return int(np.argmax(score))


def _below(joint, ancestor, parents):
    while joint >= 0:
        if joint == ancestor:
            return True
        joint = parents[joint]
    return False
