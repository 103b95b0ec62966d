"""Joints of a standing humanoid proposed from its shape alone: no clicks, no trained model.

From the extremities and medial limb paths (:mod:`~kinskel_usd.geometry.limbs`):

- **ankle**: where a leg's path, coming back from the toes, turns upright;
- **hip**: where it leaves the upright thigh and turns in towards the pelvis, taken on
  the thigh's own line (the path itself cuts the corner); under a skirt that hides the
  crotch, guessed from proportion on the leg's line from the ankle through the knee;
- **knee**: on the leg between ankle and hip, at the share of the leg that thigh and shin
  have in human proportions (straight legs show no bend to find);
- **shoulder**: just before an arm's path, coming from the hand, first passes over the
  trunk (the body below it runs down into the torso, not out of the arm); **elbow** and
  **wrist** at their human shares of the hand-to-shoulder length;
- **neck**: the head joint (the skull's base) just above the narrowest cross-section
  between the crown and the trunk, the neck joint (its root) just above the shoulders
  (:mod:`~kinskel_usd.geometry.neck`);
- **pelvis and spine**: between the hips and the neck, on the midline.

The shares are human proportions (Drillis and Contini's segment lengths, checked on the 8
humanoids with ground truth, from 5 sources) between landmarks of the body itself, so long
or short limbs keep their own lengths. Joints the caller knows (markers a person clicked)
replace the proposal and the shares are taken from them.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.spatial import cKDTree

from ..errors import NotHumanoidError
from ..roles import CENTRE, LEFT, RIGHT, JointRoles
from .body_volume import SAMPLE_SPACING, BodyVolume, grid_cell, grid_turn, surface_samples
from .consensus import agreed_points
from .feet import ankle_on_the_path
from .arms import arm_joints, arm_reach
from .limbs import find_extremities, limb_path
from .midplane import across_the_body, mirror_confidence, standing_line
from .neck import head_rays, neck_along
from .rays import RayCaster

#: Proposals are made on this many voxel grids, each started a further 1/GRIDS of a cell
#: out, and taken where they agree: to within AGREE of the height of their median (a grid
#: that puts a joint farther off is outvoted). On one grid, moving its start by a quarter
#: to three quarters of a cell had moved single proposed joints 1.22-1.30 % of the height
#: (an arm of the MakeHuman male and of Quaternius) and 1.24 % (the MakeHuman base's foot);
#: on three, 0.58-0.83 %.
GRIDS = 3
AGREE = 0.03
#: (role, side) of each proposed joint, in this order.
PROPOSED = ((("pelvis", CENTRE), ("spine", CENTRE), ("spine", CENTRE), ("neck", CENTRE),
             ("head", CENTRE))
            + tuple((role, side) for side in (LEFT, RIGHT)
                    for role in ("upper_arm", "forearm", "hand", "thigh", "shin", "foot", "toe")))
#: A leg's path has turned in at the hip where its direction falls below 0.75 of up (41
#: degrees off; it is upright within :data:`~kinskel_usd.geometry.feet.UPRIGHT`).
TURNED_IN = 0.75
#: The hips lie this share of the height below the point where the legs' paths meet
#: (the pelvis); legs shorter than this share of the height do not stand.
HIP_DROP = 0.03
#: The hips are also HIP_ABOVE_CROTCH of the height above the crotch (measured 0.041-0.054
#: on the MakeHuman, Quaternius and generated rigs; the glTF samples' rig puts them 0.013-
#: 0.019 below it). Where that agrees with the legs' paths to within CROTCH_AGREES (not a
#: skirt's hem, not legs that touch), the hips are the mean of the two: the paths meet where
#: the grid happens to put them, a voxel either way (the MakeHuman male's limbs 1.34-1.63 %
#: over five facings -> 1.30-1.43 %; Quaternius 1.36-1.97 % over four grid offsets ->
#: 1.35-1.64 %; Cesium Man, whose hips are below its crotch, 1.88-1.95 -> 2.08-2.16 %).
HIP_ABOVE_CROTCH, CROTCH_AGREES = 0.045, 0.04
#: Where the first surface up from the floor between the ankles is farther below the
#: paths' meeting point than that, it is a skirt's hem hiding the crotch (the paths meet in
#: the skirt's solid, below the hips too): the hips are guessed at HIDDEN_HIPS of the height
#: above the floor (0.512-0.539 on the MakeHuman, Quaternius and generated bodies), with
#: HIDDEN_QUALITY, so that a warning names them.
HIDDEN_HIPS, HIDDEN_QUALITY = 0.52, 0.4
#: Ankles farther than this share of the height in front of (or behind) the neck do not
#: stand under the body.
SITTING = 0.2
#: A leg's path that turns in this share of the height below that is a thigh entering a
#: small pelvis (a robot's); the hips are where it turns.
SEPARATE_THIGHS = 0.05
MIN_LEG = 0.25
#: The hip joint lies this share of the height outside the thigh's line: the path leans in
#: to the inner thigh near the top. Measured on the 9 bodies with ground truth, the line
#: passes 0.4-2.7 % inside (1.4 % on average); all 9 are inside.
HIP_OUTSIDE = 0.013
#: The knee's share of the way from the ankle up to the hip.
KNEE_SHARE = 0.49
#: The ball of the foot's share of the way from the toe tip back to the ankle.
TOE_SHARE = 0.35
#: Reaches of the two arms closer than this share are one reach, the longer (a rest pose
#: is near symmetric).
SYMMETRIC_REACH = 0.3
#: An arm whose path joins the trunk more than this share of the height below the neck
#: joint is held against the body.
AGAINST_THE_BODY = 0.15
#: The head joint sits at HEAD_SHARE of the neck's narrowest section's distance from the
#: crown (:func:`~kinskel_usd.geometry.neck.neck_along`), the neck joint at NECK_SHARE of
#: the shoulders' (measured on the 8 humanoids with ground truth: 0.79-1.06, where the
#: narrowest section's share varies 0.96-1.59 between a realistic head and a cartoon's).
#: Without shoulders found, the neck is at NARROW_NECK_SHARE of the narrowest.
HEAD_SHARE, NECK_SHARE, NARROW_NECK_SHARE = 0.82, 0.91, 1.15
#: The pelvis joint this share of the height above the hips.
PELVIS_RISE = 0.012
#: Spine joints at these shares of the way from the pelvis to the neck.
SPINE_SHARES = (0.37, 0.70)


@dataclass(frozen=True)
class ProposedJoints:
    """Joints proposed from the mesh.

    Attributes
    ----------
    roles : JointRoles
        One per :data:`PROPOSED` entry (two spine joints).
    positions : (19, 3) float64 ndarray
        Joint centres inside the body (the caller's known joints where given).
    confidence : (19,) float64 ndarray
        In [0, 1]: how well the joint agrees with its mirrored twin and how clear the
        feature it comes from is; 1 for given joints.
    up, front, left : (3,) float64 ndarray
    """

    roles: JointRoles
    positions: np.ndarray
    confidence: np.ndarray
    up: np.ndarray
    front: np.ndarray
    left: np.ndarray


def propose_joints(vertices, triangles, up, *, front=None, known=None, grid_offset=0.0):
    """Propose the 19 joints of :data:`PROPOSED` inside a standing humanoid.

    Parameters
    ----------
    vertices : (v, 3) float64 ndarray
    triangles : (t, 3) int64 ndarray
    up : (3,) float64 ndarray
    front : (3,) float64 ndarray, optional
        The direction the body faces; found from the toes when not given.
    known : dict of int to (3,) ndarray, optional
        Positions the caller knows, by index into :data:`PROPOSED`; they are kept and the
        other joints are proposed around them.
    grid_offset : float
        Where the first voxel grid starts, in cells (see
        :class:`~kinskel_usd.geometry.body_volume.BodyVolume`); the others start
        ``1 / GRIDS`` of a cell further out each.

    Returns
    -------
    ProposedJoints

    Raises
    ------
    NotHumanoidError
        When the mesh is not a standing humanoid with a head, two arms and two legs (on
        most of the grids).
    """
    up = np.asarray(up, dtype=np.float64)
    up = up / np.linalg.norm(up)
    # proposed in a frame turned about up so the voxels lie along the body: measured on
    # bodies facing 20-60 degrees off the axes, limbs mean 2.29-3.07 -> 1.27-2.36 % (the
    # MakeHuman female), 1.83-2.06 -> 1.23-1.68 % (the generated one)
    turn = grid_turn(vertices, up)
    known = {int(k): turn @ np.asarray(v, dtype=np.float64) for k, v in (known or {}).items()}
    vertices = np.asarray(vertices, dtype=np.float64) @ turn.T
    front = None if front is None else turn @ np.asarray(front, dtype=np.float64)
    rays = RayCaster(vertices, triangles)
    samples = surface_samples(vertices, triangles, SAMPLE_SPACING * grid_cell(vertices, up))
    found, refusals = [], []
    for k in range(GRIDS):
        volume = BodyVolume(vertices, triangles, up, offset=grid_offset + k / GRIDS,
                            samples=samples)
        try:
            found.append(_propose(vertices, triangles, up, front, known, volume, rays))
        except NotHumanoidError as error:
            refusals.append(error)
            if 2 * len(refusals) > GRIDS:
                raise refusals[0] from None
    found = _agreed(found, float(np.ptp(vertices @ up)))
    return replace(found, positions=found.positions @ turn, front=turn.T @ found.front,
                   left=turn.T @ found.left)


def _agreed(found, height):
    """One proposal from those on grids at several offsets: the ones facing the way most
    face, each joint where they agree (:func:`~kinskel_usd.geometry.consensus.agreed_points`),
    its confidence the median of the grids' (a grid that found no humanoid, or faced the
    other way, counts 0): a joint not found on most grids is not found (a shield held on
    the forearm had made two of three grids lose the arms, and their mean confidence had
    hidden it), and a skirt's hips, hidden and guessed at 0.4, stay unsure where one grid
    of three found them at full confidence, 5 % of the height low."""
    facing = [f for f in found if f.front @ found[0].front > 0]
    if 2 * len(facing) < len(found):
        facing = [f for f in found if f.front @ found[0].front <= 0]
    positions, _ = agreed_points(np.array([f.positions for f in facing]), AGREE * height)
    votes = np.zeros((GRIDS, len(positions)))
    votes[:len(facing)] = [f.confidence for f in facing]
    return replace(facing[0], positions=positions, confidence=np.median(votes, axis=0))


def _propose(vertices, triangles, up, front, known, volume, rays):
    """:func:`propose_joints` on a body laid along the voxel grid of ``volume``."""
    ends = find_extremities(volume, up, front=front, sides=_known_sides(known))
    _, medial = volume.distances(ends.centre, medial=True)
    height = volume.height
    slot = {entry: k for k, entry in enumerate(PROPOSED) if entry[0] != "spine"}
    positions = np.zeros((len(PROPOSED), 3))
    feature = np.ones(len(PROPOSED))

    def put(role, side, point, quality=1.0):
        k = slot[(role, side)]
        positions[k], feature[k] = known.get(k, point), (1.0 if k in known else quality)
        return positions[k]

    crown = limb_path(volume, medial, ends.head)
    narrowest, shoulders, quality = neck_along(volume, crown, height, ends,
                                               head_rays(vertices, triangles, crown, up, height))
    neck_s = NECK_SHARE * shoulders if shoulders else NARROW_NECK_SHARE * narrowest
    put("head", CENTRE, crown.at(min(HEAD_SHARE * narrowest, neck_s)), quality)
    neck = put("neck", CENTRE, crown.at(neck_s), quality)
    legs = {side: limb_path(volume, medial, ends.feet[side]) for side in (LEFT, RIGHT)}
    ankles = {side: ankle_on_the_path(legs[side], up, height) for side in (LEFT, RIGHT)}
    between = 0.5 * (ankles[LEFT][1] + ankles[RIGHT][1])
    standing = standing_line(between, neck, up)
    crotch = _crotch(vertices, rays, between, standing, up, height)
    hip_level = _hip_level(legs, ankles, up, height, volume.cell, crotch)
    hidden = crotch is not None and crotch + (HIP_ABOVE_CROTCH + CROTCH_AGREES) * height < hip_level
    if hidden:
        hip_level = float((vertices @ up).min()) + HIDDEN_HIPS * height
    elif crotch is not None:
        above = crotch + HIP_ABOVE_CROTCH * height
        if abs(above - hip_level) < CROTCH_AGREES * height:
            hip_level = 0.5 * (hip_level + above)
    thighs = [known[slot[("thigh", side)]] @ up for side in (LEFT, RIGHT) if slot[("thigh", side)] in known]
    hip_level = float(np.mean(thighs)) if thighs else hip_level
    for side in (LEFT, RIGHT):
        leg, (ankle_i, ankle, quality) = legs[side], ankles[side]
        _check_standing(leg.points[ankle_i], neck, hip_level, ends, height)
        ankle = put("foot", side, ankle, quality)
        hip, quality = _hip(leg, up, ankle_i, hip_level)
        hip = hip + side * HIP_OUTSIDE * height * ends.left
        if hidden and not thighs:  # on the leg's line from the ankle through the knee
            shin = _at_rise(leg, up, ankle_i, KNEE_SHARE * (hip_level - ankle @ up)) - ankle
            if shin @ up > 0:
                hip = ankle + shin * ((hip_level - ankle @ up) / (shin @ up))
                quality = HIDDEN_QUALITY
        hip = put("thigh", side, hip, quality)
        put("toe", side, leg.at(TOE_SHARE * leg.arc[ankle_i]))
        put("shin", side, leg.at(leg.arc[leg.nearest(ankle + KNEE_SHARE * (hip - ankle))]))
    arms = {side: limb_path(volume, medial, ends.hands[side]) for side in (LEFT, RIGHT)}
    low = neck @ up - AGAINST_THE_BODY * height
    reaches = {side: arm_reach(arms[side], height, rays, up, known.get(slot[("upper_arm", side)]),
                               lowest=low) for side in (LEFT, RIGHT)}
    for side in (LEFT, RIGHT):
        reach, quality = reaches[side]
        twin = reaches[-side][0]
        if abs(twin - reach) < SYMMETRIC_REACH * max(twin, reach) and slot[("upper_arm", side)] not in known:
            reach = max(reach, twin)  # an armpit closed on one side only shortens that arm
        shoulder, elbow, wrist = arm_joints(arms[side], reach, known.get(slot[("upper_arm", side)]))
        if arms[side].at(reach) @ up < low:
            quality = 0.0  # the arm joins the trunk low: held against the body, not found
        put("upper_arm", side, shoulder, quality)
        put("forearm", side, elbow, quality)
        put("hand", side, wrist)
    hips = 0.5 * (positions[slot[("thigh", LEFT)]] + positions[slot[("thigh", RIGHT)]])
    pelvis = put("pelvis", CENTRE, hips + PELVIS_RISE * height * up)
    for k, share in zip((1, 2), SPINE_SHARES):  # as sure as the neck they are taken from
        positions[k] = known.get(k, pelvis + share * (neck - pelvis))
        feature[k] = 1.0 if k in known else feature[slot[("neck", CENTRE)]]
    across = across_the_body(ends.left, standing)
    for k, (role, side) in enumerate(PROPOSED):
        if side == CENTRE and k not in known:  # on the midplane through the hips
            positions[k] -= ((positions[k] - hips) @ across) * across
    confidence = mirror_confidence(positions, feature, known, PROPOSED, hips, across, height)
    roles = JointRoles(tuple(r for r, _ in PROPOSED), [s for _, s in PROPOSED])
    return ProposedJoints(roles, positions, confidence, up, ends.front, ends.left)


def _known_sides(known):
    """A (left, right) pair of known points of one role, if the caller gave one."""
    for k, (role, side) in enumerate(PROPOSED):
        if side == LEFT and k in known:
            twin = PROPOSED.index((role, RIGHT))
            if twin in known:
                return known[k], known[twin]
    return None


def _hip_level(legs, ankles, up, height, cell, crotch=None):
    """How high the hips are: a little below where the two legs' paths meet (the pelvis),
    or lower where a leg's path turns in from upright before that.

    The paths meet no lower than the ``crotch``: below it the legs are apart, and a solid
    where they are a voxel apart or less had joined them there as the grid fell (the
    Rigged Figure's paths met 0.4-6 % of the height below its crotch on three grids of
    four, 0.7-1.5 % above it on the fourth, and its hips lay 3-7 % low on those three).
    """
    left, right = legs[LEFT], legs[RIGHT]
    gaps = cKDTree(right.points).query(left.points)[0]
    close = gaps < 1.5 * cell
    meet = left.points[int(np.argmax(close))] if close.any() else left.points[-1]
    meet_level = meet @ up if crotch is None else max(meet @ up, crotch)
    level = meet_level - HIP_DROP * height
    turns = []
    for side, leg in legs.items():
        start = ankles[side][0]
        rise = (leg.points - leg.points[start]) @ up
        turned = (np.arange(len(rise)) > start) & (rise > MIN_LEG * height) & (leg.tangents @ up < TURNED_IN)
        if turned.any():
            turns.append(float(leg.points[int(np.argmax(turned))] @ up))
    if turns and min(turns) < level - SEPARATE_THIGHS * height:
        return min(turns)  # thighs that rise apart well above where they turn in
    return level


def _crotch(vertices, rays, between, standing, up, height):
    """How high the crotch is: the first surface a ray meets going up from the floor
    ``between`` the two ankles along the body's ``standing`` line (straight up, a ray in a
    body leaning off the stage's up would meet the inside of a thigh); None when it meets
    none."""
    start = between - standing * ((between @ up - (vertices @ up).min() + 0.05 * height)
                                  / (standing @ up))
    hits, _ = rays.crossings(start, standing)
    return float((start + standing * hits[0]) @ up) if len(hits) else None


def _hip(leg, up, ankle_i, hip_level):
    """``(hip, quality)``: the thigh's line (through the knee region and three quarters of
    the way up) where it reaches the hips' level; the path itself cuts the corner to the
    pelvis. Quality is how upright the thigh is."""
    rise = hip_level - leg.points[ankle_i] @ up
    knee = _at_rise(leg, up, ankle_i, KNEE_SHARE * rise)
    upper = _at_rise(leg, up, ankle_i, (KNEE_SHARE + 0.75 * (1 - KNEE_SHARE)) * rise)
    axis = upper - knee
    climb = axis @ up
    if climb <= 0:
        return upper, 0.0
    upright = float(np.clip(climb / np.linalg.norm(axis), 0.0, 1.0))
    return knee + axis * ((hip_level - knee @ up) / climb), upright


def _at_rise(leg, up, start, rise):
    """The point of the path above index ``start`` that is ``rise`` higher."""
    heights = (leg.points[start:] - leg.points[start]) @ up
    k = int(np.argmax(heights >= rise)) if (heights >= rise).any() else len(heights) - 1
    return leg.points[start + k]


def _check_standing(ankle, neck, hip_level, ends, height):
    """Refuse legs that do not stand: too short under the hips, or feet far in front of or
    behind the neck (a sitting or kneeling pose)."""
    rise = hip_level - ankle @ ends.up
    if rise < MIN_LEG * height:
        raise NotHumanoidError(f"found legs only {rise / height:.0%} of the height tall: the "
                               "legs do not stand (a sitting pose?)", "leg")
    ahead = abs((ankle - neck) @ ends.front)
    if ahead > SITTING * height:
        raise NotHumanoidError(f"found the feet {ahead / height:.0%} of the height in front of "
                               "or behind the neck: the legs do not stand (a sitting pose?)", "leg")
