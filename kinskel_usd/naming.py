"""What a joint's name says: its side of the body and its role.

Names differ across rigs (CMU ``LeftUpLeg``, Mixamo ``mixamorig:LeftUpLeg``, Daz
``lThigh``, Unreal ``thigh_l``, Blender ``thigh.L``, glTF ``leg_joint_L_1``); these
functions read them all the same way.
"""
from __future__ import annotations

import re

from . import roles

LEFT, RIGHT, CENTRE = "left", "right", "centre"

_PREFIXES = re.compile(r"^(.*:|mixamorig\d*_?|bip0*1[ _]|j_bip_[clr]_|def[-_])", re.IGNORECASE)
_SIDE_WORD = {"left": LEFT, "right": RIGHT, "l": LEFT, "r": RIGHT, "lt": LEFT, "rt": RIGHT}

#: role -> name stems (normalised, side removed) that mean it
_ROLE_STEMS = {
    "pelvis": ("hips", "hip", "pelvis", "root", "cog"),
    "spine": ("spine", "spine1", "spine2", "spine3", "spine01", "spine02", "spine03",
              "chest", "chest2", "upperchest", "lowerback", "abdomen", "abdomen2", "torso",
              "waist", "back"),
    "neck": ("neck", "neck1", "neck01", "neck02", "lowerneck", "upperneck"),
    "head": ("head", "face", "skull"),
    "clavicle": ("shoulder", "clavicle", "collar", "collarbone"),
    "upper_arm": ("arm", "upperarm", "humerus", "shldr", "uparm"),
    "forearm": ("forearm", "lowerarm", "loarm", "elbow", "radius", "forarm"),
    "hand": ("hand", "wrist", "palm"),
    "thigh": ("upleg", "thigh", "upperleg", "femur", "hip"),
    "shin": ("leg", "knee", "calf", "lowerleg", "loleg", "shin", "shank"),
    "foot": ("foot", "ankle"),
    "toe": ("toebase", "toe", "toes", "ball", "toe0"),
}
ARM, LEG, THICK_ROLES = roles.ARM, roles.LEG, roles.THICK_ROLES
_SIDE_CODE = {LEFT: roles.LEFT, RIGHT: roles.RIGHT, CENTRE: roles.CENTRE}


def normalise(name):
    """Lower-case, namespaces (``Beta:``) and known rig prefixes stripped, separators
    folded to ``_``."""
    name = _PREFIXES.sub("", name.strip())
    name = re.sub(r"([a-z0-9])([A-Z])", r"\1_\2", name)
    return re.sub(r"[\s.\-:|/]+", "_", name).strip("_").lower()


def _split_side(name):
    """``(side, rest)`` where rest is the normalised name without its side token."""
    raw = _PREFIXES.sub("", name.strip())
    match = re.match(r"^([LR])(?=[A-Z])|^([lr])(?=[A-Z])", raw)  # LHipJoint, lShldr
    if match:
        side = LEFT if raw[0] in "lL" else RIGHT
        return side, normalise(raw[1:])
    tokens = normalise(raw).split("_")
    for k, token in enumerate(tokens):
        if token in _SIDE_WORD:
            rest = tokens[:k] + tokens[k + 1:]
            return _SIDE_WORD[token], "_".join(rest)
        for word in ("left", "right"):
            if token.startswith(word) and len(token) > len(word):
                rest = tokens[:k] + [token[len(word):]] + tokens[k + 1:]
                return _SIDE_WORD[word], "_".join(rest)
            if token.endswith(word) and len(token) > len(word):
                rest = tokens[:k] + [token[: -len(word)]] + tokens[k + 1:]
                return _SIDE_WORD[word], "_".join(rest)
    return CENTRE, "_".join(tokens)


def side(name):
    """``"left"``, ``"right"`` or ``"centre"``, from the name alone."""
    return _split_side(name)[0]


def role(name):
    """The body part a joint name stands for, or None when the name says nothing known.

    Side-less ``hip`` is the pelvis; ``LeftHip`` is the thigh (old Biovision naming). Names
    starting with ``__`` are MakeHuman's helper bones (``__UpLeg_L`` leads from the pelvis
    to the hip) and have no role.
    """
    if name.strip().startswith("__"):
        return None
    which, rest = _split_side(name)
    stem = rest.replace("_", "")
    if stem in ("hip", "hips") and which == CENTRE:
        return "pelvis"
    for candidate in (stem, stem.rstrip("0123456789")):  # Rigify's spine.001, neck.002
        for part, stems in _ROLE_STEMS.items():
            if part == "pelvis" and which != CENTRE:
                continue
            if candidate in stems:
                return part
    return None


#: Finger names -> which finger (index 0 = thumb).
FINGERS = ("thumb", "index", "middle", "ring", "pinky")
_FINGER_WORDS = {"thumb": 0, "index": 1, "middle": 2, "mid": 2, "ring": 3, "pinky": 4, "little": 4,
                 "pinkie": 4}


def finger(name):
    """``(finger, segment)`` of a finger joint (``LeftHandIndex2``, ``index_02_l``,
    ``f_index.02.L``, ``LThumb``): finger 0 (thumb) to 4 (little), segment 1 at the knuckle
    (0 when the name has no number); None for other joints."""
    _, rest = _split_side(name)
    match = re.search(r"(thumb|index|middle|mid|ring|pinky|pinkie|little)_?(\d*)", rest)
    if not match or not re.search(r"(hand|finger|thumb|^f_|^(thumb|index|middle|mid|ring|pinky|"
                                  r"pinkie|little))", rest):
        return None
    return _FINGER_WORDS[match.group(1)], int(match.group(2)) if match.group(2) else 0


def shared_prefix(names):
    """A prefix every name starts with, ending in ``_`` (``Character1_``), that is the
    character's and not part of the joints' names: without it more names say their role
    and none says another. ``""`` when there is none."""
    names = list(names)
    if len(names) < 2:
        return ""
    head = names[0]
    for other in names[1:]:
        while not other.startswith(head):
            head = head[:-1]
    cut = head.rfind("_")
    if cut <= 0:
        return ""
    prefix = head[:cut + 1]
    before = [role(n) for n in names]
    after = [role(n[len(prefix):]) for n in names]
    changed = any(b is not None and a != b for a, b in zip(after, before))
    gained = sum(a is not None for a in after) > sum(b is not None for b in before)
    return prefix if gained and not changed else ""


def joint_roles(names):
    """What a list of joint names says, read once: a :class:`~kinskel_usd.roles.JointRoles`."""
    names = list(names)
    return roles.JointRoles(tuple(role(n) for n in names),
                            [_SIDE_CODE[side(n)] for n in names])


def is_pelvis(name):
    """Whether the name is one a pelvis (skeleton root) goes by."""
    return role(name) == "pelvis"


def valid_identifier(name):
    """A USD-valid identifier for a joint name (``mixamorig:Hips`` -> ``mixamorig_Hips``)."""
    ident = re.sub(r"[^A-Za-z0-9_]", "_", name)
    if not ident or ident[0].isdigit():
        ident = "_" + ident
    return ident


def unique_identifiers(names):
    """Valid, unique identifiers for a list of names, in order."""
    out, taken = [], set()
    for name in names:
        ident = base = valid_identifier(name)
        k = 1
        while ident in taken:
            ident = f"{base}_{k}"
            k += 1
        taken.add(ident)
        out.append(ident)
    return out
