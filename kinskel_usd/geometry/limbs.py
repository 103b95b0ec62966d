"""The five extremities of a standing humanoid and the medial path of each limb.

The body's centre is the middle of its longest path through the solid; the extremities
are found one after another as the voxels farthest (through the body) from everything
found so far, the way a branch is added to a growing tree. A standing humanoid's two
lowest extremities on the ground are its feet, its highest is the crown of its head, and
the two others farthest apart across the body are its hands; smaller branches (fingers,
ears, a nose, a skirt's hem) are passed over. Whatever does not fit that picture is a
:class:`~kinskel_usd.errors.NotHumanoidError` saying what was found.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import BadInputError, NotHumanoidError
from ..roles import LEFT, RIGHT
from .body_volume import path_to

#: Extremities looked for, and the shortest branch (fraction of the height) that counts.
MAX_EXTREMITIES = 9
MIN_BRANCH = 0.1
#: A foot's tip lies this close to the lowest point of the body (fraction of the height).
FOOT_LEVEL = 0.05
#: Hands lie at least this far below the crown, and at least this far apart.
HANDS_BELOW_CROWN = 0.1
MIN_HAND_SPAN = 0.3
#: Of the pairs that far apart, the hands are the widest apart at about one height: each
#: unit of height between them counts against this many units of span.
HAND_LEVEL_PENALTY = 2.0
#: A branch this long (fraction of the height) ending on the ground is a leg; an arm's
#: branch is at least ARM_BRANCH long.
LEG_BRANCH = 0.25
ARM_BRANCH = 0.2
#: Two long branches at the head's height this far apart across (share of the height) are
#: arms raised (the generated body's hand joints at 15-45 degrees above horizontal are
#: 0.65-0.81 apart, its fingertips farther), not a box's top corners (0.3).
RAISED_SPAN = 0.6
#: Toes reaching less than this share of the height in front of the shins (both feet
#: added) do not say which way the body faces against markers the user gave.
TOES_TELL = 0.02
#: Smoothing of medial paths: a moving average over this many voxels either side.
SMOOTHING = 2


@dataclass(frozen=True)
class LimbPath:
    """A medial path from an extremity into the body, smoothed.

    Attributes
    ----------
    points : (m, 3) float64 ndarray
        From the extremity's tip inwards.
    arc : (m,) float64 ndarray
        Length along the path from the tip.
    tangents : (m, 3) float64 ndarray
        Unit directions, pointing inwards.
    clearance : (m,) float64 ndarray
        Distance to the skin.
    """

    points: np.ndarray
    arc: np.ndarray
    tangents: np.ndarray
    clearance: np.ndarray

    def at(self, s):
        """The point ``s`` along the path from the tip (clamped to its ends)."""
        return np.array([np.interp(s, self.arc, self.points[:, k]) for k in range(3)])

    def nearest(self, point):
        """Index of the path point nearest ``point``."""
        return int(np.argmin(np.linalg.norm(self.points - point, axis=1)))


@dataclass(frozen=True)
class Extremities:
    """The tips found on a humanoid and the body's axes.

    Attributes
    ----------
    centre : int
        The voxel in the middle of the body (the source of every path).
    head : int
    hands, feet : dict of int to int
        Side (:data:`~kinskel_usd.roles.LEFT`, :data:`~kinskel_usd.roles.RIGHT`) to voxel.
    up, front, left : (3,) float64 ndarray
        Unit axes of the body; ``front`` is the direction it faces.
    """

    centre: int
    head: int
    hands: dict
    feet: dict
    up: np.ndarray
    front: np.ndarray
    left: np.ndarray


def body_centre(volume):
    """The voxel nearest the body's centre of volume (a standing humanoid's belly).

    It was the middle of the longest path through the body, which is the crotch when that
    path runs from foot to foot and the belly when it runs from a hand to a foot; the two
    are close in length, so turning the body by 20 degrees could move it from one to the
    other, and the proposed hips by 6 % of the height (the MakeHuman base, 1.21 % limbs mean
    facing +Z, 2.35 % turned 20 degrees; with the centre of volume 1.24 % at every angle).
    """
    return volume.nearest(volume.points.mean(axis=0))


def branch_tips(volume, centre):
    """Extremities in the order a growing tree reaches them: ``[(voxel, branch length)]``."""
    d, pred = volume.distances(centre)
    reached = np.isfinite(d)
    to_tree = d.copy()
    tips = []
    for _ in range(MAX_EXTREMITIES):
        candidate = np.where(reached, to_tree, -1.0)
        tip = int(np.argmax(candidate))
        if candidate[tip] < MIN_BRANCH * volume.height:
            break
        tips.append((tip, float(candidate[tip])))
        # only voxels nearer the new branch than the tree's farthest one can come nearer
        # the tree: the search from the branch stops there
        to_branch, _ = volume.distances(path_to(pred, tip), limit=candidate[tip])
        to_tree = np.minimum(to_tree, to_branch)
    return tips


def find_extremities(volume, up, *, front=None, sides=None):
    """Head, hands and feet of a standing humanoid, and which way it faces.

    Parameters
    ----------
    volume : BodyVolume
    up : (3,) float64 ndarray
    front : (3,) float64 ndarray, optional
        The facing direction, if known; else the toes say (they point forwards).
    sides : (left point, right point), optional
        Two points known to lie on the character's left and right (markers the user
        gave); they settle the facing direction when ``front`` is not given.

    Raises
    ------
    NotHumanoidError
        Naming what was found and what is missing.
    """
    up = np.asarray(up, dtype=np.float64)
    height = volume.height
    centre = body_centre(volume)
    tips = branch_tips(volume, centre)
    points = volume.points
    level = (points @ up) - (points @ up).min()
    ground = [t for t, length in tips if level[t] < FOOT_LEVEL * height]
    legs = [t for t, length in tips if level[t] < FOOT_LEVEL * height and length > LEG_BRANCH * height]
    if len(ground) < 2:
        raise NotHumanoidError(f"found {len(ground)} {'foot' if len(ground) == 1 else 'feet'} "
                               "on the ground; a standing humanoid has 2", "leg")
    if len(legs) > 2:
        raise NotHumanoidError(f"found {len(legs)} legs reaching the ground; a standing "
                               "humanoid has 2", "leg")
    feet = sorted(ground, key=lambda t: level[t])[:2]
    others = [t for t, _ in tips if t not in feet]
    if not others:
        raise NotHumanoidError("found no head or arms above the legs", "head")
    head = max(others, key=lambda t: level[t])
    branch = dict(tips)
    candidates = [t for t in others if t != head and branch[t] >= ARM_BRANCH * height
                  and level[t] < level[head] - HANDS_BELOW_CROWN * height]
    flat = points - np.outer(points @ up, up)
    pair, best = None, -np.inf
    for i, a in enumerate(candidates):
        for b in candidates[i + 1:]:
            gap = float(np.linalg.norm(flat[a] - flat[b]))
            score = gap - HAND_LEVEL_PENALTY * abs(level[a] - level[b])
            if gap >= MIN_HAND_SPAN * height and score > best:
                pair, best = (a, b), score
    if pair is None:
        found = 1 if candidates else 0
        raised = [flat[t] for t in others if branch[t] >= ARM_BRANCH * height
                  and level[t] >= level[head] - HANDS_BELOW_CROWN * height]
        span = max((float(np.linalg.norm(a - b)) for a in raised for b in raised), default=0.0)
        raise NotHumanoidError(f"found {found} arm{'s' * (found != 1)} beside the trunk; a "
                               "humanoid has 2" + (" (arms raised to the head's height? "
                                                   "proposing takes A- to T-poses, arms 0-50 "
                                                   "degrees below horizontal)"
                                                   if span >= RAISED_SPAN * height else ""),
                               "arm")
    across = flat[pair[0]] - flat[pair[1]]
    feet_across = flat[feet[0]] - flat[feet[1]]
    if across @ feet_across < 0:
        feet_across = -feet_across
    lateral = across / np.linalg.norm(across) + feet_across / max(np.linalg.norm(feet_across), 1e-12)
    lateral /= np.linalg.norm(lateral)
    forward_axis = np.cross(lateral, up)
    forward_axis /= np.linalg.norm(forward_axis)
    facing = _facing(volume, centre, feet, forward_axis, up, front, sides)
    left = np.cross(up, facing)
    hands, feet_by_side = _by_side(points, pair, left), _by_side(points, feet, left)
    return Extremities(centre, head, hands, feet_by_side, up, facing, left)


def _by_side(points, pair, left):
    """``{LEFT: voxel, RIGHT: voxel}`` for two voxels, by which lies farther to the left."""
    a, b = pair
    return {LEFT: a, RIGHT: b} if (points[a] - points[b]) @ left > 0 else {LEFT: b, RIGHT: a}


def _facing(volume, centre, feet, axis, up, front, sides):
    """The facing direction along the front-back ``axis``: given, from the user's sided
    markers, or the way the toes point from the ankles above them."""
    if front is not None:
        front = np.asarray(front, dtype=np.float64)
        return axis if front @ axis >= 0 else -axis
    _, pred = volume.distances(centre, medial=True)
    toes = 0.0
    for tip in feet:
        path = limb_path(volume, pred, tip)
        rise = (path.points - path.points[0]) @ up
        above = rise > 0.1 * volume.height
        shin = path.points[int(np.argmax(above)) if above.any() else -1]
        toes += (path.points[0] - shin) @ axis
    if sides is not None:
        left = np.asarray(sides[0], dtype=np.float64) - np.asarray(sides[1], dtype=np.float64)
        facing = np.cross(left, up) @ axis
        if abs(toes) > TOES_TELL * volume.height and facing * toes < 0:
            raise BadInputError(
                "the Left markers given lie on the body's right (it faces the way its toes "
                "point): Left and Right are the character's own sides, not the viewer's; swap "
                "those markers' names")
        if abs(facing) > 1e-9:
            return axis if facing > 0 else -axis
    return axis if toes >= 0 else -axis


def limb_path(volume, predecessors, tip):
    """The smoothed medial path from ``tip`` inwards (``predecessors`` of a medial search)."""
    path = path_to(predecessors, tip)
    raw = volume.points[path]
    kernel = np.ones(2 * SMOOTHING + 1) / (2 * SMOOTHING + 1)
    padded = np.pad(raw, ((SMOOTHING, SMOOTHING), (0, 0)), mode="edge")
    points = np.column_stack([np.convolve(padded[:, k], kernel, mode="valid") for k in range(3)])
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
    tangents = np.gradient(points, axis=0) if len(points) > 1 else np.zeros_like(points)
    tangents /= np.maximum(np.linalg.norm(tangents, axis=1), 1e-12)[:, None]
    return LimbPath(points, arc, tangents, volume.clearance[path])
