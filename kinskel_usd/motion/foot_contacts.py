"""Feet that touch the floor stay put (after Kovar, Schreiner & Gleicher 2002, "Footskate
Cleanup for Motion Capture Editing").

A foot is in contact while its ankle or toe is near the floor and slow; during each contact
span the ankle is pinned where the span began, the leg reaches it by analytic two-bone IK
(hip fixed, the knee staying in its bending plane), the foot keeps its world orientation,
and the IK is blended in and out over a few frames. Feet never go below the floor.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import naming
from .pose import rotations_between

#: Near the floor: within this fraction of the body's height.
CONTACT_HEIGHT = 0.03
#: Slow: below this fraction of the body's height per second (0.9 m/s for 1.75 m).
CONTACT_SPEED = 0.5
#: Frames over which the IK fades in and out at a span's ends.
BLEND_FRAMES = 6
#: Sliding counts as skating above 1 cm per frame at 30 fps (0.3 m/s), for a body of 1.75 m:
#: in body heights per second, so that any units work.
SKATE_SPEED = 0.3 / 1.75


@dataclass(frozen=True)
class Leg:
    """Joint indices of one leg: hip (thigh), knee (shin), ankle (foot) and toe (or -1)."""

    hip: int
    knee: int
    ankle: int
    toe: int


def legs_of(names, parents):
    """The legs of a skeleton, found by the joints' roles and sides."""
    roles = [naming.role(n) for n in names]
    sides = [naming.side(n) for n in names]
    legs = []
    for side in (naming.LEFT, naming.RIGHT):
        found = {}
        for role in naming.LEG:
            joints = [j for j, (r, s) in enumerate(zip(roles, sides)) if r == role and s == side]
            found[role] = joints[0] if joints else -1
        chain = (found["thigh"], found["shin"], found["foot"])
        if -1 not in chain and parents[chain[1]] == chain[0] and parents[chain[2]] == chain[1]:
            legs.append(Leg(*chain, found["toe"]))
    return legs


def contacts(points, up, fps, height):
    """Contact frames of a foot point track ``(f, 3)``: near the floor and slow.

    The floor is the 5th percentile of the track's height, so a clip whose floor is not at
    zero still finds it.
    """
    heights = points @ up
    floor = np.percentile(heights, 5)
    flat = points - np.outer(heights, up)
    speed = np.zeros(len(points))
    if len(points) > 1:
        step = np.linalg.norm(np.diff(flat, axis=0), axis=1) * fps
        speed[1:] = step
        speed[0] = step[0]
    return (heights < floor + CONTACT_HEIGHT * height) & (speed < CONTACT_SPEED * height), floor


def skate_ratio(points, up, fps, height):
    """Contact frames whose foot slides faster than 1 cm per frame at 30 fps (scaled to a
    1.75 m body), over all contact frames (0 when there is no contact)."""
    touching, _ = contacts(points, up, fps, height)
    flat = points - np.outer(points @ up, up)
    speed = np.zeros(len(points))
    speed[1:] = np.linalg.norm(np.diff(flat, axis=0), axis=1) * fps
    if not touching.any():
        return 0.0
    return float(np.mean(speed[touching] > SKATE_SPEED * height))


def _spans(mask):
    edges = np.diff(np.concatenate([[0], mask.astype(int), [0]]))
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)))


def _blend(count, spans):
    weight = np.zeros(count)
    for start, end in spans:
        weight[start:end] = 1.0
        for k in range(1, BLEND_FRAMES + 1):
            fade = 1.0 - k / (BLEND_FRAMES + 1)
            if start - k >= 0:
                weight[start - k] = max(weight[start - k], fade)
            if end - 1 + k < count:
                weight[end - 1 + k] = max(weight[end - 1 + k], fade)
    return weight


def _subtree(parents, joint):
    inside = np.zeros(len(parents), dtype=bool)
    inside[joint] = True
    for j in range(len(parents)):
        p = j
        while p >= 0:
            if p == joint:
                inside[j] = True
                break
            p = parents[p]
    return inside


def pin_feet(world, parents, legs, *, up, fps, height):
    """Keep feet in contact still and above the floor; returns new world matrices and a report.

    Parameters
    ----------
    world : (f, k, 4, 4) float64 ndarray
        Joint-to-skeleton-space matrices per frame (joints parents first).
    parents : (k,) int64 ndarray
    legs : list of Leg
    up : (3,) float64 ndarray
    fps : float
    height : float
        The body's height, in the skeleton's units.
    """
    world = world.copy()
    up = np.asarray(up, dtype=np.float64)
    report = {}
    for leg in legs:
        ankle = world[:, leg.ankle, :3, 3]
        touching, floor = contacts(ankle, up, fps, height)
        spans = _spans(touching)
        goal = ankle.copy()
        for start, end in spans:
            goal[start:end] = ankle[start] + np.outer((ankle[start:end] - ankle[start]) @ up, up)
        goal_height = goal @ up
        lift = np.maximum(floor - goal_height, 0.0)  # the ankle never below its floor
        if leg.toe >= 0:  # nor the toe below its own
            toe = world[:, leg.toe, :3, 3] @ up
            lift = np.maximum(lift, np.percentile(toe, 5) - toe)
        goal += np.outer(lift, up)
        weight = np.maximum(_blend(len(world), spans), (lift > 0).astype(float))
        target = ankle + weight[:, None] * (goal - ankle)
        world = _two_bone_ik(world, parents, leg, target)
        report[leg.ankle] = {"contact_frames": int(touching.sum()), "spans": len(spans)}
    return world, report


def _two_bone_ik(world, parents, leg, target):
    """Turn thigh and shin so that the ankle reaches ``target`` (f, 3), the knee staying in
    its plane; the foot keeps its world orientation."""
    hip = world[:, leg.hip, :3, 3]
    knee = world[:, leg.knee, :3, 3]
    ankle = world[:, leg.ankle, :3, 3]
    foot_rotation = world[:, leg.ankle, :3, :3].copy()
    thigh = np.linalg.norm(knee - hip, axis=1)
    shin = np.linalg.norm(ankle - knee, axis=1)
    reach = target - hip
    distance = np.clip(np.linalg.norm(reach, axis=1), np.abs(thigh - shin) + 1e-9, thigh + shin - 1e-9)
    towards = reach / np.maximum(np.linalg.norm(reach, axis=1), 1e-12)[:, None]
    bend = knee - hip
    side = bend - np.einsum("ij,ij->i", bend, towards)[:, None] * towards
    side /= np.maximum(np.linalg.norm(side, axis=1), 1e-12)[:, None]
    cos_hip = np.clip((thigh ** 2 + distance ** 2 - shin ** 2) / (2 * thigh * distance), -1, 1)
    new_knee = hip + thigh[:, None] * (cos_hip[:, None] * towards
                                       + np.sqrt(1 - cos_hip ** 2)[:, None] * side)
    new_ankle = hip + towards * distance[:, None]

    def turn(joint, pivot, before, after):
        rotation = rotations_between(before / np.linalg.norm(before, axis=1)[:, None],
                                      after / np.linalg.norm(after, axis=1)[:, None])
        moved = _subtree(parents, joint)
        for j in np.flatnonzero(moved):
            world[:, j, :3, :3] = rotation @ world[:, j, :3, :3]
            world[:, j, :3, 3] = np.einsum("fij,fj->fi", rotation, world[:, j, :3, 3] - pivot) + pivot

    turn(leg.hip, hip, knee - hip, new_knee - hip)
    turn(leg.knee, new_knee, world[:, leg.ankle, :3, 3] - new_knee, new_ankle - new_knee)
    # the foot (and toes) keep their world orientation
    restore = foot_rotation @ np.transpose(world[:, leg.ankle, :3, :3], (0, 2, 1))
    pivot = world[:, leg.ankle, :3, 3].copy()
    for j in np.flatnonzero(_subtree(parents, leg.ankle)):
        world[:, j, :3, :3] = restore @ world[:, j, :3, :3]
        world[:, j, :3, 3] = np.einsum("fij,fj->fi", restore, world[:, j, :3, 3] - pivot) + pivot
    return world
