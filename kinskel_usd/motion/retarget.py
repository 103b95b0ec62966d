"""Retargeting motion capture onto a skeleton of other proportions, joint counts and rest pose.

Notation: world rotations G, joint-local L, ``G_j = G_parent(j) L_j``; s = source (the BVH),
t = target (our skeleton), "ref" = a pose in which both hold the same posture.

1. The source's reference posture is one of its frames (CMU files: frame 0, a T-pose added
   by the converter, then left out of the output).
2. The target's reference pose is built from its bind pose by walking root to leaves and
   turning each bone onto the direction of the mapped source segment in the source's
   reference frame, so that an A-pose target and a T-pose source are never paired directly.
3. Rotations transfer in world space: ``G_t[k](t) = C G_s[m](t) G_s_ref[m]^-1 C^-1 G_t_ref[k]``
   with C the change of up axis; unmapped target joints follow their parents.
4. Spine and neck chains of other joint counts: each target bone of the chain takes the
   direction of the source chain between the same fractions of its length.
5. The root moves by ``p_t(t) = C h (p_s(t) - p_s_ref) + p_t_ref``, h the ratio of hip
   heights above the floor (which also carries the change of units).
"""
from __future__ import annotations

import logging
import warnings
from dataclasses import dataclass, field

import numpy as np

from .. import naming
from ..errors import BadInputError, ImplausibleMotionError
from ..skeleton_tree import children_lists, local_from_world, topological_order
from .bvh import world_transforms
from .foot_contacts import legs_of, pin_feet
from .joint_map import JointMap, automatic_joint_map
from .pose import rotations_between
from .retarget_checks import retarget_faults
from .source_clip import HUMAN_HEIGHT, clip_roles, clip_up, source_facts

log = logging.getLogger(__name__)



@dataclass(frozen=True)
class Retargeted:
    """Motion on the target skeleton.

    Attributes
    ----------
    local : (f, k, 4, 4) float64 ndarray
        Joint-local matrices of the target per frame (target joint order).
    world : (f, k, 4, 4) float64 ndarray
        Joint-to-skeleton-space matrices per frame.
    fps : float
    source_frames : (f,) int64 ndarray
        The source frame each output frame comes from.
    joint_map : JointMap
    report : dict
    """

    local: np.ndarray
    world: np.ndarray
    fps: float
    source_frames: np.ndarray
    joint_map: JointMap
    report: dict = field(default_factory=dict)


def up_axis_of(positions, parents, names):
    """The unit axis (±X, ±Y or ±Z) pointing from the feet to the head in one pose (see
    :func:`~kinskel_usd.motion.source_clip.source_facts` for a whole clip's)."""
    positions = np.asarray(positions, dtype=np.float64)
    axis, _ = clip_up(positions[None], parents, clip_roles(names, np.asarray(parents), positions))
    return axis


def _rotation_between(a, b):
    """The smallest rotation taking unit vector a onto unit vector b, (3, 3)."""
    return rotations_between(a, b)[0]


def _legs_mapped(pairs, target_names):
    """Whether a thigh and a shin of the target have source joints."""
    roles = {naming.role(n) for n in target_names if n in pairs}
    return {"thigh", "shin"} <= roles


def _leg_ratio(skeleton, mapped, reference):
    """Target leg length over source leg length (thigh + shin, hip to ankle, both sides
    averaged; bones are rigid, so any frame tells), or None when no leg is mapped whole."""
    roles = [naming.role(n) for n in skeleton.names]
    ratios = []
    for hip in [k for k, r in enumerate(roles) if r == "thigh"]:
        knee = next((k for k, r in enumerate(roles) if r == "shin" and skeleton.parents[k] == hip), None)
        ankle = next((k for k, r in enumerate(roles) if r == "foot" and skeleton.parents[k] == knee), None)
        if knee is None or ankle is None or not all(j in mapped for j in (hip, knee, ankle)):
            continue
        ours = (np.linalg.norm(skeleton.positions[knee] - skeleton.positions[hip])
                + np.linalg.norm(skeleton.positions[ankle] - skeleton.positions[knee]))
        at = reference[:, :3, 3]
        theirs = (np.linalg.norm(at[mapped[knee]] - at[mapped[hip]])
                  + np.linalg.norm(at[mapped[ankle]] - at[mapped[knee]]))
        if theirs > 0:
            ratios.append(ours / theirs)
    return float(np.mean(ratios)) if ratios else None


def _height_above_floor(positions, joint, up):
    heights = positions @ up
    return float(heights[joint] - heights.min())


def retarget(motion, skeleton, *, up=(0.0, 1.0, 0.0), joint_map=None, reference_frame=None,
             keep_reference=None, in_place=False, fps=None, foot_fix=True, source_up=None,
             source_units=None, force=False):
    """Retarget a BVH clip onto a skeleton.

    Parameters
    ----------
    motion : kinskel_usd.motion.bvh.Motion
    skeleton : kinskel_usd.model.Skeleton
        The target in its bind pose (skeleton space).
    up : (3,) array_like
        The target's up direction.
    joint_map : dict of str to str, optional
        Target joint -> source joint; default :func:`automatic_joint_map`.
    reference_frame : int, optional
        The source frame that holds the reference posture; default found (see
        :func:`~kinskel_usd.motion.source_clip.source_facts`).
    keep_reference : bool, optional
        Keep that frame in the output; default: drop it when it is a pose added before the
        capture.
    in_place : bool
        Keep the root over the origin (its horizontal motion removed).
    fps : float, optional
        Frame rate instead of the clip's.
    foot_fix : bool
        Pin feet in contact with the floor (see :mod:`kinskel_usd.motion.foot_contacts`).
    source_up : (3,) array_like, optional
        The clip's up axis; default found from the clip (feet below the head).
    source_units : str, optional
        A key of :data:`~kinskel_usd.motion.source_clip.UNITS`; default found from the
        body's height. Only the report and a clip without legs (its root travel scaled by
        units, not hip heights) use it.
    force : bool
        Return a result that fails the checks of
        :mod:`~kinskel_usd.motion.retarget_checks` (upright, limbs, travel), with a
        warning, instead of raising.

    Returns
    -------
    Retargeted

    Raises
    ------
    BadInputError
        A map naming joints that do not exist, or no mapped joint at all.
    ImplausibleMotionError
        The result fails a check (and ``force`` is not set).
    """
    up = np.asarray(up, dtype=np.float64) / np.linalg.norm(up)
    if reference_frame is not None and not 0 <= reference_frame < motion.frames:
        raise BadInputError(f"reference frame {reference_frame} is outside 0..{motion.frames - 1}")
    facts, motion = source_facts(motion, up=source_up, units=source_units,
                                 reference_frame=reference_frame)
    for note in facts.notes:
        warnings.warn(note)
    reference_frame = facts.reference_frame
    source_world = world_transforms(motion)
    reference = source_world[reference_frame]
    source_up = facts.up
    change = _rotation_between(source_up, up)  # C: source world -> target world

    target_names = list(skeleton.names)
    if joint_map is None:
        mapping = automatic_joint_map(motion.names, motion.parents, reference[:, :3, 3],
                                      target_names, skeleton.parents, skeleton.positions)
    else:
        unknown = [k for k in joint_map if k not in target_names] + \
                  [m for m in joint_map.values() if m not in motion.names]
        if unknown:
            raise BadInputError(f"joint map names joints that do not exist: {unknown[:5]}")
        mapping = JointMap(dict(joint_map), tuple(n for n in target_names if n not in joint_map),
                           tuple(n for n in motion.names if n not in joint_map.values()))
    if not mapping.pairs:
        raise BadInputError(f"none of the skeleton's joints ({', '.join(target_names[:6])}"
                            f"{' …' if len(target_names) > 6 else ''}) could be mapped to a joint "
                            "of the clip by name; pass --map to say which joints are which")
    if joint_map is None and not _legs_mapped(mapping.pairs, target_names):
        raise BadInputError(f"the clip has no legs kinskel can map (its joints: "
                            f"{', '.join(motion.names[:8])}{' …' if len(motion.names) > 8 else ''}); "
                            "pass --map to say which joints are which")
    source_index = {n: i for i, n in enumerate(motion.names)}
    mapped = {target_names.index(k): source_index[m] for k, m in mapping.pairs.items()}

    target_ref = _reference_pose(skeleton, mapped, reference, change)
    root = int(np.flatnonzero(skeleton.parents < 0)[0])
    if root not in mapped:
        raise BadInputError(f"the target's root {target_names[root]!r} has no source joint")

    drop = facts.synthetic_reference if keep_reference is None else not keep_reference
    frames = np.arange(motion.frames)
    if drop and reference_frame == 0:
        frames = frames[1:]
    rotations = source_world[frames][:, :, :3, :3]
    reference_inverse = np.transpose(reference[:, :3, :3], (0, 2, 1))

    m_root = mapped[root]
    scale = _leg_ratio(skeleton, mapped, reference)
    if scale is None:  # legs not mapped: hip heights above the floor in the reference
        source_height = _height_above_floor(reference[:, :3, 3] @ change.T, m_root, up)
        target_height = _height_above_floor(target_ref[:, :3, 3], root, up)
        scale = target_height / source_height if source_height > 0.05 * facts.height else None
    if scale is None:  # no legs to measure: the clip's units onto the target's height
        scale = (float(np.ptp(target_ref[:, :3, 3] @ up)) / HUMAN_HEIGHT) * facts.metres_per_unit
    travel = (source_world[frames][:, m_root, :3, 3] - reference[m_root, :3, 3]) @ change.T
    root_path = scale * travel + target_ref[root, :3, 3]
    if in_place:  # keep the height, stay over the reference position
        root_path -= scale * (travel - np.outer(travel @ up, up))

    bind_local = skeleton.local_transforms()
    count = len(target_names)
    world = np.tile(np.eye(4), (len(frames), count, 1, 1))
    chains = _chain_directions(motion, skeleton, mapped, source_world[frames], reference, target_ref,
                               change)
    for k in topological_order(skeleton.parents):
        parent = skeleton.parents[k]
        if k in mapped:
            m = mapped[k]
            delta = change @ rotations[:, m] @ reference_inverse[m] @ change.T
            world[:, k, :3, :3] = delta @ target_ref[k, :3, :3]
        else:
            world[:, k, :3, :3] = world[:, parent, :3, :3] @ _ref_local(target_ref, skeleton.parents, k)
        if k in chains:  # a spine or neck bone: along the source chain at the same length
            child, wanted = chains[k]
            current = np.einsum("fij,j->fi", world[:, k, :3, :3], bind_local[child, :3, 3])
            swing = rotations_between(current / np.linalg.norm(current, axis=1)[:, None], wanted)
            world[:, k, :3, :3] = swing @ world[:, k, :3, :3]
        if parent >= 0:
            world[:, k, :3, 3] = world[:, parent, :3, :3] @ bind_local[k, :3, 3] + world[:, parent, :3, 3]
        else:
            world[:, k, :3, 3] = root_path
    feet = {}
    if foot_fix:
        legs = legs_of(target_names, skeleton.parents)
        body_height = float(np.ptp(skeleton.positions @ up)) or 1.0
        world, pinned = pin_feet(world, skeleton.parents, legs, up=up, fps=float(fps or motion.fps),
                                 height=body_height)
        feet = {target_names[ankle]: info for ankle, info in pinned.items()}
    faults = retarget_faults(world, target_names, skeleton.parents, mapping.pairs,
                             source_world[frames], motion.names, motion.parents, change, up, scale,
                             in_place=in_place)
    if faults and not force:
        raise ImplausibleMotionError(f"{faults[0]}; nothing was written (pass --force to write "
                                     "it anyway)")
    for fault in faults:
        warnings.warn(f"written anyway (--force): {fault}")
    local = local_from_world(world, skeleton.parents)
    report = {
        "source_frames": int(motion.frames), "frames": int(len(frames)),
        "reference_frame": int(reference_frame), "reference_dropped": bool(drop and reference_frame == 0),
        "source_frames_used": [int(frames[0]), int(frames[-1]) + 1],
        "source_up": source_up.tolist(), "source_up_sure": facts.up_sure,
        "source_root_positions": facts.root_positions, "source_units": facts.units,
        "source_height_m": round(facts.height * facts.metres_per_unit, 3),
        "hip_height_ratio": scale,
        "fps": float(fps or motion.fps), "foot_contacts": feet, "check_faults": faults,
        **mapping.as_dict(),
    }
    log.info("retargeted %d frames; map %s; unmapped target joints %s", len(frames),
             mapping.pairs, list(mapping.unmapped_target))
    return Retargeted(local, world, float(fps or motion.fps), frames, mapping, report)


def _chain_directions(motion, skeleton, mapped, source, reference, target_ref, change):
    """For the bones of the target's spine and neck chains: the direction, per frame, of the
    source chain between the same fractions of its length (chains of different joint
    counts). Returns ``{joint: (child, (f, 3) unit directions)}``."""
    from .joint_map import body_sides, limb_roles

    out = {}
    target_sides = [naming.side(n) for n in skeleton.names]
    target_roles = limb_roles(skeleton.names, skeleton.parents, target_sides, skeleton.positions)
    source_sides, _ = body_sides(motion.names, motion.parents, reference[:, :3, 3])
    source_roles = limb_roles(motion.names, motion.parents, source_sides, reference[:, :3, 3])
    for role in ("spine", "neck"):
        target_chain = _chain(target_roles, skeleton.parents, role)
        source_chain = _chain(source_roles, motion.parents, role)
        if not target_chain or not source_chain or any(k not in mapped for k in target_chain):
            continue
        target_points = _with_ends(target_chain, skeleton.parents, target_roles)
        source_points = _with_ends(source_chain, motion.parents, source_roles)
        if target_points is None or source_points is None:
            continue
        target_at = _arc_fractions(target_ref[target_points, :3, 3])
        source_at = _arc_fractions(reference[source_points, :3, 3])
        if target_at is None or source_at is None:
            continue
        track = source[:, source_points][:, :, :3, 3] @ change.T
        for i, k in enumerate(target_chain):
            child = target_points[i + 2]
            a = _along(track, source_at, target_at[i + 1])
            b = _along(track, source_at, target_at[i + 2])
            step = b - a
            length = np.linalg.norm(step, axis=1)
            if (length <= 0).any():
                continue
            out[k] = (child, step / length[:, None])
    return out


def _chain(roles, parents, role):
    """The joints of one chain of ``role``, root first (the longest run down the tree)."""
    joints = [j for j, r in enumerate(roles) if r == role]
    if not joints:
        return []
    first = [j for j in joints if parents[j] < 0 or roles[parents[j]] != role]
    if len(first) != 1:
        return []
    chain = [first[0]]
    while True:
        below = [c for c in range(len(parents)) if parents[c] == chain[-1] and roles[c] == role]
        if len(below) != 1:
            break
        chain.append(below[0])
    return chain


def _with_ends(chain, parents, roles):
    """The chain with its start (the first joint's parent) and its end (the child of the
    last joint that continues the body: neck after spine, head after neck)."""
    start = parents[chain[0]]
    following = {"spine": "neck", "neck": "head"}[roles[chain[0]]]
    ends = [c for c in range(len(parents)) if parents[c] == chain[-1] and roles[c] == following]
    if start < 0 or not ends:
        return None
    return [start] + chain + [ends[0]]


def _arc_fractions(points):
    steps = np.linalg.norm(np.diff(points, axis=0), axis=1)
    total = steps.sum()
    return None if total <= 0 else np.concatenate([[0.0], np.cumsum(steps) / total])


def _along(track, fractions, at):
    """Points ``(f, 3)`` at fraction ``at`` of the polyline ``track`` (f, n, 3)."""
    at = float(np.clip(at, 0.0, 1.0))
    i = int(np.clip(np.searchsorted(fractions, at, side="right") - 1, 0, len(fractions) - 2))
    span = fractions[i + 1] - fractions[i]
    t = 0.0 if span <= 0 else (at - fractions[i]) / span
    return track[:, i] + t * (track[:, i + 1] - track[:, i])


def _ref_local(target_ref, parents, k):
    parent = parents[k]
    return target_ref[parent, :3, :3].T @ target_ref[k, :3, :3]


def _reference_pose(skeleton, mapped, reference, change):
    """Target world matrices in the source's reference posture (see the module docstring)."""
    parents = skeleton.parents
    bind = skeleton.bind_transforms
    local = skeleton.local_transforms()
    children = children_lists(parents)
    pose = bind.copy()
    for k in topological_order(parents):
        parent = parents[k]
        if parent >= 0:
            pose[k] = pose[parent] @ local[k]
        targets = [c for c in children[k] if c in mapped and k in mapped
                   and np.linalg.norm(local[c, :3, 3]) > 0]
        if not targets:
            continue
        c = max(targets, key=lambda c: np.linalg.norm(local[c, :3, 3]))
        source_segment = change @ (reference[mapped[c], :3, 3] - reference[mapped[k], :3, 3])
        if np.linalg.norm(source_segment) <= 1e-9 * max(np.linalg.norm(reference[:, :3, 3]), 1e-300):
            continue
        current = pose[k, :3, :3] @ local[c, :3, 3]
        turn = _rotation_between(current / np.linalg.norm(current),
                                 source_segment / np.linalg.norm(source_segment))
        pose[k, :3, :3] = turn @ pose[k, :3, :3]
    return pose
