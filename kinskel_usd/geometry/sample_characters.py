"""Harder characters made from the sample humanoid, with their exact joints.

- :func:`make_segmented_mannequin`: the humanoid cut into rigid segments (torso, head,
  upper arms, forearms, hands, thighs, shins, feet, toes), each a closed mesh of its own,
  with a small gap around the joint between two segments, like an artist's mannequin or
  a robot made of parts.
- :func:`make_skirted_humanoid`: the humanoid in a T-pose wearing a skirt that joins both
  thighs into one solid down to above the knees.

Same frame and joints as :mod:`kinskel_usd.geometry.sample_body`.
"""
from __future__ import annotations

import numpy as np

from .sample_body import (_BONES, body_distance, body_grid, capsule_union, joint_layout,
                          mirrored_name, round_cone_distance, smooth_union, standing_on_floor,
                          surface_nets)

#: Segments of the mannequin: (bones, joints where the segment ends in a gap). Left side
#: only; the right one mirrors it.
_SEGMENTS = (
    ((("Hips", "Spine"), ("Spine", "Spine1"), ("Spine1", "Neck"), ("Spine1", "LeftArm"),
      ("Hips", "LeftUpLeg")), ("Neck", "LeftArm", "LeftUpLeg")),
    ((("Neck", "Head"), ("Head", "HeadTop")), ("Neck",)),
    ((("LeftArm", "LeftForeArm"),), ("LeftArm", "LeftForeArm")),
    ((("LeftForeArm", "LeftHand"),), ("LeftForeArm", "LeftHand")),
    ((("LeftHand", "LeftHandEnd"),), ("LeftHand",)),
    ((("LeftUpLeg", "LeftLeg"),), ("LeftUpLeg", "LeftLeg")),
    ((("LeftLeg", "LeftFoot"),), ("LeftLeg", "LeftFoot")),
    ((("LeftFoot", "LeftToeBase"),), ("LeftFoot", "LeftToeBase")),
    ((("LeftToeBase", "LeftToeEnd"),), ("LeftToeBase",)),
)
_RADII = {(a, b): (ra, rb) for a, b, ra, rb in _BONES}


def _unmirror(name):
    return "Left" + name[5:] if name.startswith("Right") else name


def _segments():
    """Every segment of both sides: ``(bones, gap joints)``. The torso holds both
    shoulders and both hips."""
    torso, torso_gaps = _SEGMENTS[0]
    yield (list(torso) + [tuple(map(mirrored_name, bone)) for bone in torso if mirrored_name(bone[1]) != bone[1]],
           set(torso_gaps) | {mirrored_name(g) for g in torso_gaps})
    for bones, gaps in _SEGMENTS[1:]:
        yield list(bones), set(gaps)
        if any(mirrored_name(n) != n for bone in bones for n in bone):
            yield [tuple(map(mirrored_name, bone)) for bone in bones], {mirrored_name(g) for g in gaps}


def _capsule(joints, a, b, gaps, gap, scale):
    """The capsule of bone a-b, shortened so its rounded end stops ``gap / 2`` short of a
    joint that ends in a gap."""
    ra, rb = (r * scale for r in _RADII[(_unmirror(a), _unmirror(b))])
    pa, pb = joints[a].copy(), joints[b].copy()
    u = (pb - pa) / np.linalg.norm(pb - pa)
    if a in gaps:
        pa = pa + u * (ra + gap / 2)
    if b in gaps:
        pb = pb - u * (rb + gap / 2)
    return pa, pb, ra, rb


def make_segmented_mannequin(*, height=1.75, arm_angle=45.0, gap=0.02, cell=0.0125):
    """The humanoid as separate closed segments with ``gap`` metres between them at the
    joints (see the module docstring). Returns a
    :class:`~kinskel_usd.geometry.sample_body.Humanoid`."""
    scale = height / 1.75
    joints = joint_layout(height, arm_angle)
    spacing = cell * scale
    points, quads = [], []
    for bones, gaps in _segments():
        capsules = [_capsule(joints, a, b, gaps, gap * scale, scale) for a, b in bones]
        ends = {f"{i}{e}": p for i, c in enumerate(capsules) for e, p in (("a", c[0]), ("b", c[1]))}
        axes, lo = body_grid(ends, spacing, 0.16 * scale, symmetric=False)
        values = capsule_union(axes, capsules, 0.02 * scale, far=10.0 * scale)
        p, q = surface_nets(values, lo, spacing)
        quads.append(q + sum(len(x) for x in points))
        points.append(p)
    return standing_on_floor(np.concatenate(points), np.concatenate(quads), joints)


def make_skirted_humanoid(*, height=1.75, arm_angle=0.0, hem=0.62, cell=0.0125):
    """The humanoid (T-posed by default) in a skirt from the waist to ``hem`` metres above
    the soles (for a 1.75 m body): one solid round both thighs. Returns a
    :class:`~kinskel_usd.geometry.sample_body.Humanoid`."""
    scale = height / 1.75
    joints = joint_layout(height, arm_angle)
    spacing = cell * scale
    axes, lo = body_grid(joints, spacing, 0.3 * scale)
    values = body_distance(axes, joints, scale)
    sole = min(p[1] for p in joints.values()) - 0.022 * scale  # toe-end radius
    waist = np.array([0.0, joints["Hips"][1] + 0.04 * scale, -0.01 * scale])
    bottom = np.array([0.0, sole + hem * scale, 0.0])
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)
    skirt = np.maximum(round_cone_distance(grid, waist, bottom, 0.17 * scale, 0.26 * scale),
                       bottom[1] - grid[..., 1])
    values = smooth_union(values, skirt, 0.02 * scale)
    points, quads = surface_nets(values, lo, spacing)
    return standing_on_floor(points, quads, joints)
