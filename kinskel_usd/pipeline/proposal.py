"""The ``markers`` stage: a person's markers, completed by markers proposed from the mesh.

The proposal (:func:`~kinskel_usd.geometry.proposal.propose_joints`) places the 19 joints
of :data:`PROPOSED_NAMES` inside the body; each is then marked the way a person would
click it, on the first surface seen from in front of the body. A marker the person gave
is never replaced, and the joints proposed around it are taken from it (the knee between
a given hip and ankle, the elbow on the way to a given shoulder).
"""
from __future__ import annotations

import warnings

import numpy as np

from .. import naming
from ..errors import BadInputError, NotHumanoidError
from ..geometry.bone_heat import points_along
from ..geometry.clicking import markers_seen_from
from ..geometry.proposal import PROPOSED, propose_joints
from ..geometry.props import props_apart
from ..geometry.surface import capped, main_part, triangle_areas, used_vertices
from ..model import AUTO, MIN_MARKERS, Markers

#: The proposed joints' names (CMU / MakeHuman), in :data:`~kinskel_usd.geometry.proposal.PROPOSED` order.
PROPOSED_NAMES = ("Hips", "Spine", "Spine1", "Neck", "Head") + tuple(
    side + part for side in ("Left", "Right")
    for part in ("Arm", "ForeArm", "Hand", "UpLeg", "Leg", "Foot", "ToeBase"))
#: With ``propose="auto"``, proposals fill in when fewer markers than this are given (a
#: trunk and four limbs take at least this many).
FULL_SET = 9
#: Proposals less sure than this are named in a warning.
LOW_CONFIDENCE = 0.5
#: Proposals less sure than this were not found (no neck narrower than the head; an arm
#: whose path joins the trunk low, held against the body; left and right ones a twentieth of
#: the height or more from mirror images): no rig is made from them, the person is asked to
#: click them. (Measured: only the robot, its head, arms and legs at 0.00, has any among the
#: 11 bodies in five facings; every other proposal is 0.31 or more.)
NOT_FOUND = 0.05


def complete_markers(mesh, surface, given, up, *, options):
    """The given markers, and proposals for the standard joints they leave out.

    Parameters
    ----------
    mesh : PolygonMesh
        For its name in messages.
    surface : Surface
        The intake's clean surface (normalised units).
    given : Markers
        The person's markers, in the input's units (possibly none).
    up : (3,) float64 ndarray

    Returns
    -------
    Markers
        Given markers first, then proposals (``sources`` ``"auto"``), input units.

    Raises
    ------
    BadInputError
        Too few markers and no proposal asked for; given markers whose names say nothing
        kinskel knows, with proposals to make around them.
    NotHumanoidError
        (a BadInputError) The mesh is not a standing humanoid, saying what was not found;
        or joints were not found on it (confidence under ``NOT_FOUND``), naming them.
    """
    _check_on_the_body(mesh, surface, given)
    wanted = options.propose == "missing" or (options.propose == "auto" and len(given) < FULL_SET)
    if not wanted:
        if len(given) < MIN_MARKERS:
            raise BadInputError(f"{mesh.name}: {len(given)} joint marker(s); a skeleton needs at "
                                f"least {MIN_MARKERS} (add marker prims, pass --markers FILE.json, "
                                "or let kinskel propose them)")
        return given
    known = _known_slots(mesh, given, up)
    missing = [k for k in range(len(PROPOSED)) if k not in known]
    if not missing:
        return given
    known = {k: surface.to_normalised(given.positions[j]) for k, j in known.items()}
    proposal, clicked, lost, failed = _attempt(mesh, surface, surface.triangles, up, known,
                                               missing, options)
    main = main_part(surface.vertices, surface.triangles) if failed or lost else None
    if main is not None:  # a prop held in a hand, a shield: propose on the body alone
        again = _attempt(mesh, surface, main, up, known, missing, options)
        if again[0] is not None and not again[2]:
            proposal, clicked, lost, failed = again
            warnings.warn(
                f"{mesh.name}: markers proposed on the body's largest part alone: its other "
                f"parts ({1.0 - _share(surface, main):.1%} of the surface: a prop held in a "
                "hand, a shield?) made it no humanoid; they follow the bone nearest them")
    elif not failed and not lost:  # a shield held in front: propose without it
        apart = props_apart(surface.vertices, surface.triangles, _along_the_bones(proposal))
        if apart.any():
            again = _attempt(mesh, surface, surface.triangles[~apart], up, known, missing,
                             options)
            if again[0] is not None and not again[2]:
                proposal, clicked, lost, failed = again
                share = _share(surface, surface.triangles[apart])
                warnings.warn(f"{mesh.name}: markers proposed without the separate parts "
                              f"standing apart from the body ({share:.1%} of the surface: "
                              "props?); they follow the bone nearest them")
    if failed is not None:
        raise NotHumanoidError(_refusal(mesh, failed, given, up), failed.part) from None
    if lost:
        raise NotHumanoidError(
            f"{mesh.name}: cannot propose markers for {', '.join(lost)}: not found on the "
            "mesh (no neck narrower than the head, an arm held against the body, or left and "
            "right far from mirror images); "
            "click them and pass --markers FILE.json --propose missing: the rest is proposed "
            "around them")
    names = [PROPOSED_NAMES[k] for k in missing]
    confidence = proposal.confidence[missing]
    unsure = [f"{n} ({c:.2f})" for n, c in zip(names, confidence) if c < LOW_CONFIDENCE]
    if unsure:
        warnings.warn(f"{mesh.name}: proposed markers with low confidence: {', '.join(unsure)}; "
                      "check them (or click them and pass --markers)")
    positions = surface.to_input_units(np.array([clicked[n] for n in names]))
    return Markers(given.names + tuple(names), np.vstack([given.positions, positions]),
                   given.sources + (AUTO,) * len(names),
                   np.concatenate([given.confidence, confidence]))


def _attempt(mesh, surface, triangles, up, known, missing, options):
    """``(proposal, clicked, lost, failed)``: joints proposed inside the surface's
    ``triangles``, the missing ones marked on them as seen from the front, the names of
    those not found; or ``failed``, the NotHumanoidError saying what was not found."""
    # the vertices those triangles use only (a staff left out stands taller than the body),
    # the body's holes capped (an open crown lets the outside into its solid), the largest
    # part's only: other parts are a character's own pieces (a robot's plates)
    used = used_vertices(triangles, len(surface.vertices))
    number = np.zeros(len(surface.vertices), dtype=np.int64)
    number[used] = np.arange(len(used))
    body = capped(surface.vertices[used], number[triangles], largest_part_only=True)
    try:
        proposal = propose_joints(*body, up, front=options.front, known=known)
    except NotHumanoidError as error:
        return None, None, None, error
    except BadInputError as error:  # the given markers contradict the body
        raise BadInputError(f"{mesh.name}: {error}") from None
    joints = {PROPOSED_NAMES[k]: proposal.positions[k] for k in missing}
    try:
        clicked = markers_seen_from(proposal.front, surface.vertices, triangles, joints)
    except ValueError as error:
        raise NotHumanoidError(f"{mesh.name}: a proposed joint has no surface in front of it "
                               f"({error})") from None
    names = [PROPOSED_NAMES[k] for k in missing]
    lost = [n for n, c in zip(names, proposal.confidence[missing]) if c < NOT_FOUND]
    if "Neck" in lost:  # the spine is taken from the neck: clicking the neck is enough
        lost = [n for n in lost if n not in ("Spine", "Spine1")]
    return proposal, clicked, lost, None


#: The proposed skeleton's bones, as pairs of indices into :data:`PROPOSED`: the trunk, and
#: each side's arm from the upper spine joint and leg from the pelvis; and its leaves (head,
#: hands, toes), each reaching past its joint this share of its parent bone.
_LEFT_LIMBS = ((2, 5), (5, 6), (6, 7), (0, 8), (8, 9), (9, 10), (10, 11))
BONES = (((0, 1), (1, 2), (2, 3), (3, 4)) + _LEFT_LIMBS
         + tuple((a if a < 5 else a + 7, b + 7) for a, b in _LEFT_LIMBS))
LEAVES = ((3, 4, 1.0), (6, 7, 0.5), (13, 14, 0.5), (10, 11, 0.5), (17, 18, 0.5))


def _along_the_bones(proposal):
    """Points along the proposed skeleton's bones and past its leaf joints."""
    at = proposal.positions
    return points_along([at[a] for a, _ in BONES] + [at[b] for _, b, _ in LEAVES],
                        [at[b] for _, b in BONES]
                        + [at[b] + share * (at[b] - at[a]) for a, b, share in LEAVES])


def _share(surface, triangles):
    """The share of the surface's area in ``triangles``."""
    return float(triangle_areas(surface.vertices, triangles).sum()
                 / triangle_areas(surface.vertices, surface.triangles).sum())


def marker_roles(markers, *, options):
    """What the markers' names say: roles and sides, read once."""
    return naming.joint_roles(markers.names)


def _known_slots(mesh, given, up):
    """``{proposal index: given marker index}`` for the given markers; each must stand for
    one of the proposed joints (by name, or by role and side)."""
    roles = naming.joint_roles(given.names)
    slots = {}
    spines = []
    for j, name in enumerate(given.names):
        if name in PROPOSED_NAMES:
            slots[PROPOSED_NAMES.index(name)] = j
            continue
        entry = (roles.roles[j], int(roles.sides[j]))
        if entry[0] == "spine":
            spines.append(j)
        elif entry in PROPOSED and PROPOSED.index(entry) not in slots:
            slots[PROPOSED.index(entry)] = j
        else:
            raise BadInputError(
                f"{mesh.name}: marker {name!r} is not one of the joints kinskel proposes "
                f"({', '.join(PROPOSED_NAMES)}); name it as one of them, or give every marker "
                "and pass --propose never")
    free = [k for k in (1, 2) if k not in slots]
    for k, j in zip(free, sorted(spines, key=lambda j: given.positions[j] @ up)):
        slots[k] = j
    if len(spines) > len(free):
        raise BadInputError(f"{mesh.name}: more spine markers than the 2 kinskel proposes")
    return slots


#: What to click when a part of the body is not found.
_CLICK = {"arm": "LeftArm, LeftForeArm, LeftHand (or the Right ones)",
          "leg": "LeftUpLeg, LeftLeg, LeftFoot (or the Right ones)",
          "head": "Neck, Head"}


#: A marker farther than this share of the body's size outside its bounding box marks no
#: place on it (markers in other units than the stage's, or made for another mesh).
OFF_THE_BODY = 0.5


def _check_on_the_body(mesh, surface, given):
    """Refuse markers that lie far off the body, naming the farthest, and the units they
    seem to be in when all of them are off by a power of ten."""
    if not len(given):
        return
    body = surface.to_input_units(surface.vertices)
    low, high = body.min(axis=0), body.max(axis=0)
    size = float(np.linalg.norm(high - low))
    outside = np.linalg.norm(np.maximum(low - given.positions, 0.0)
                             + np.maximum(given.positions - high, 0.0), axis=1) / size
    if outside.max() <= OFF_THE_BODY:
        return
    far = int(np.argmax(outside))
    why = "markers for another mesh, or in other units than the stage's?"
    span = float(np.linalg.norm(np.ptp(given.positions, axis=0))) / size
    if len(given) > 2 and (outside > OFF_THE_BODY).all() and span > 0:
        power = round(float(np.log10(span)))
        if power and abs(np.log10(span) - power) < 0.1:
            why = f"they span {10.0 ** power:g} times the body: in other units than the stage's?"
    raise BadInputError(
        f"{mesh.name}: marker {given.names[far]!r} lies {outside[far]:.3g} times the body's "
        f"size outside it ({int((outside > OFF_THE_BODY).sum())} of {len(given)} markers are "
        f"that far off): {why}")


#: A body longer than this times its height along a horizontal axis lies on it.
LYING = 1.2


def _refusal(mesh, error, given, up):
    """The one-line reason a proposal failed, and how to go on: for a body that lies along
    a horizontal axis (Z-up data on a Y-up stage), the up axis to pass."""
    up = np.asarray(up, dtype=np.float64) / np.linalg.norm(up)
    extents = np.ptp(mesh.points, axis=0)
    k = int(np.argmax(extents))
    if abs(up[k]) < 0.5 and extents[k] > LYING * np.ptp(mesh.points @ up):
        return (f"{mesh.name}: cannot propose markers, not a standing humanoid: {error}; the "
                f"body lies along {'XYZ'[k]}: if that is its up axis, pass --up +{'XYZ'[k]} or "
                f"--up -{'XYZ'[k]} (or set the stage's upAxis)")
    what = _CLICK.get(error.part) or ", ".join(n for n in PROPOSED_NAMES[:6] if n not in given.names)
    return (f"{mesh.name}: cannot propose markers, not a standing humanoid: {error}; click "
            f"{what} … and pass --markers FILE.json")
