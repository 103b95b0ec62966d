"""Which source (motion capture) joint drives which joint of the target skeleton.

The automatic map reads names in every common convention (see :mod:`kinskel_usd.naming`)
and confirms them by topology and geometry:

- an exact match of normalised names wins (CMU onto a CMU-named skeleton) where both
  joints play the same role, except along spine and neck chains, whose numbered names mean
  different things in different rigs;
- otherwise joints are matched by role along each limb chain (clavicle, upper arm, forearm,
  hand; thigh, shin, foot, toe), where the chain order settles what a name alone cannot: in
  3ds Max-style files ``LeftShoulder`` follows ``LeftCollar`` and is the upper arm, in CMU
  and Mixamo files it is followed by ``LeftArm`` and is the clavicle;
- left and right come from the rest pose (which side of the body a joint sits on, with the
  body facing along its feet), names only confirming them;
- spine and neck chains of different lengths are matched along their normalised length.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import naming


@dataclass(frozen=True)
class JointMap:
    """Target joint name -> source joint name, and what stayed unmapped on each side."""

    pairs: dict
    unmapped_target: tuple
    unmapped_source: tuple
    notes: tuple = ()

    def as_dict(self):
        return {"map": dict(self.pairs), "unmapped_target": list(self.unmapped_target),
                "unmapped_source": list(self.unmapped_source), "notes": list(self.notes)}


def _depths(parents):
    depth = np.zeros(len(parents), dtype=int)
    for j, p in enumerate(parents):
        depth[j] = depth[p] + 1 if p >= 0 else 0
    return depth


def _ancestors(j, parents):
    out = []
    while parents[j] >= 0:
        j = parents[j]
        out.append(j)
    return out


def body_sides(names, parents, positions):
    """Side of every joint from the rest pose: its offset from the root along the body's left
    axis (up from the lowest to the highest joint, front along the feet), confirmed by names.

    Returns ``(sides, swapped)``: ``swapped`` is True when the names say the opposite of
    the geometry for most sided joints (then the geometry wins).
    """
    positions = np.asarray(positions, dtype=np.float64)
    named = [naming.side(n) for n in names]
    roles = [naming.role(n) for n in names]
    root = int(np.flatnonzero(np.asarray(parents) < 0)[0])
    extent = np.ptp(positions, axis=0)
    up = np.zeros(3)
    up[int(np.argmax(extent))] = 1.0
    heads = [positions[j] for j, r in enumerate(roles) if r == "head"]
    if heads and (heads[0] - positions[root]) @ up < 0:
        up = -up
    feet = [j for j, r in enumerate(roles) if r == "foot"]
    toes = [j for j, r in enumerate(roles) if r == "toe"]
    front = None
    if feet and toes:
        front = positions[toes].mean(axis=0) - positions[feet].mean(axis=0)
        front -= (front @ up) * up
    if front is None or np.linalg.norm(front) < 1e-9 * max(extent.max(), 1e-300):
        return named, False
    left = np.cross(up, front / np.linalg.norm(front))
    lateral = (positions - positions[root]) @ left
    tolerance = 0.01 * extent.max()
    geometric = [naming.LEFT if x > tolerance else naming.RIGHT if x < -tolerance else naming.CENTRE
                 for x in lateral]
    sided = [j for j, s in enumerate(named) if s != naming.CENTRE and geometric[j] != naming.CENTRE]
    disagree = sum(named[j] != geometric[j] for j in sided)
    swapped = bool(sided) and disagree > len(sided) / 2
    if swapped:
        return [geometric[j] if named[j] != naming.CENTRE else naming.CENTRE
                for j in range(len(names))], True
    return named, False


def limb_roles(names, parents, sides, positions=None):
    """Roles of every joint, with limb chains put in order (see the module's docstring).

    A joint at the same place as its parent of the same role (MakeHuman's ``__UpLeg_L`` ->
    ``UpLeg_L``) is one joint: the parent, a helper, gets no role.
    """
    roles = [naming.role(n) for n in names]
    size = float(np.ptp(positions, axis=0).max()) if positions is not None else 0.0
    for j in range(len(names)):
        p = parents[j]
        if (positions is not None and p >= 0 and roles[j] is not None and roles[p] == roles[j]
                and np.linalg.norm(positions[j] - positions[p]) <= 1e-6 * size):
            roles[p] = None
    for j, role in enumerate(roles):
        for chain in (naming.ARM, naming.LEG):
            if role not in chain:
                continue
            above = [a for a in _ancestors(j, parents) if roles[a] in chain and sides[a] == sides[j]]
            if above:
                nearest = roles[above[0]]
                if chain.index(nearest) >= chain.index(role):  # Collar -> Shoulder: the upper arm
                    step = chain.index(nearest) + 1
                    roles[j] = chain[step] if step < len(chain) else None
    # a clavicle followed directly by a forearm (old Biovision: Shoulder -> Elbow) is the upper arm
    for j, role in enumerate(roles):
        if role == "clavicle":
            children = [c for c in range(len(names)) if parents[c] == j]
            if any(roles[c] == "forearm" for c in children):
                roles[j] = "upper_arm"
    return roles


def _chain_fractions(chain, parents, positions, roles):
    """Where each joint of a spine or neck chain sits between the chain's start (its first
    joint's parent) and end (the first joint below it of another role), from 0 to 1."""
    if positions is None:
        return np.linspace(0.0, 1.0, len(chain) + 2)[1:-1]
    start = positions[parents[chain[0]]] if parents[chain[0]] >= 0 else positions[chain[0]]
    below = [c for c in range(len(parents)) if parents[c] == chain[-1]]
    ends = [c for c in below if roles[c] != roles[chain[-1]]]
    end = positions[ends[0]] if ends else positions[chain[-1]]
    axis = end - start
    length2 = float(axis @ axis)
    if length2 <= 0:
        return np.linspace(0.0, 1.0, len(chain) + 2)[1:-1]
    return np.array([(positions[j] - start) @ axis / length2 for j in chain])


def _in_order(target_at, source_at):
    """Pairs ``(target, source)`` of chain joints, in order along both chains (the first
    target joint never takes a source joint above the one the second takes), as many as
    the shorter chain has, nearest in normalised length overall."""
    n, m = len(target_at), len(source_at)
    pairs = min(n, m)
    # cost[a][b]: best total for the first a target joints, the a-th paired with source b
    best = {}
    for a in range(n + 1):
        for b in range(m + 1):
            if a == 0:
                best[a, b] = (0.0, [])
                continue
            options = []
            if b > 0 and (a, b - 1) in best:
                options.append(best[a, b - 1])  # skip source b-1
            if b > 0 and (a - 1, b - 1) in best:
                cost, chosen = best[a - 1, b - 1]
                options.append((cost + abs(target_at[a - 1] - source_at[b - 1]),
                                chosen + [(a - 1, b - 1)]))
            if n > m and (a - 1, b) in best:
                options.append(best[a - 1, b])  # a longer target chain: skip target a-1
            if options:
                best[a, b] = min(options, key=lambda o: (-len(o[1]), o[0]))
    cost, chosen = best[n, m]
    return chosen[:pairs]


def _finger_pairs(source_names, source_sides, target_names, target_sides, source_depth,
                  target_depth):
    """``(target, source)`` pairs of finger joints: the same finger of the same side, joint
    after joint from the knuckle out (Mixamo's three per finger onto Unreal's three; CMU's
    one onto the first)."""
    def chains(names, sides, depth):
        out = {}
        for j, name in enumerate(names):
            which = naming.finger(name)
            if which is not None and sides[j] != naming.CENTRE:
                out.setdefault((sides[j], which[0]), []).append(j)
        return {key: sorted(js, key=lambda j: depth[j]) for key, js in out.items()}

    theirs = chains(source_names, source_sides, source_depth)
    for key, ours in chains(target_names, target_sides, target_depth).items():
        yield from zip(ours, theirs.get(key, []))


def automatic_joint_map(source_names, source_parents, source_positions, target_names,
                        target_parents, target_positions=None):
    """Map every target joint that has a counterpart to a source joint.

    Parameters
    ----------
    source_names, target_names : sequence of str
    source_parents, target_parents : (k,) int ndarray
    source_positions : (k, 3) ndarray
        Source joints in its rest or reference pose (for sides and chain lengths).
    target_positions : (k, 3) ndarray, optional

    Returns
    -------
    JointMap
    """
    source_parents = np.asarray(source_parents)
    target_parents = np.asarray(target_parents)
    notes = []
    originals = list(source_names), list(target_names)
    # a character's own prefix (Character1_LeftUpLeg) is not part of the joints' names
    source_names, target_names = ([n[len(naming.shared_prefix(names)):] for n in names]
                                  for names in originals)
    source_sides, swapped = body_sides(source_names, source_parents, source_positions)
    if swapped:
        notes.append("source joint names say left where the rest pose says right: sides taken "
                     "from the rest pose")
    target_sides = ([naming.side(n) for n in target_names] if target_positions is None
                    else body_sides(target_names, target_parents, target_positions)[0])
    source_positions = np.asarray(source_positions, dtype=np.float64)
    target_positions = None if target_positions is None else np.asarray(target_positions, float)
    source_roles = limb_roles(source_names, source_parents, source_sides, source_positions)
    target_roles = limb_roles(target_names, target_parents, target_sides, target_positions)
    pairs, used = {}, set()

    normalised = {naming.normalise(n): i for i, n in enumerate(source_names)}
    for k, name in enumerate(target_names):
        i = normalised.get(naming.normalise(name))
        chain = target_roles[k] in ("spine", "neck")  # "Spine1" is the chest in CMU, the loin in MakeHuman
        agree = i is not None and source_roles[i] == target_roles[k]  # SMPL's left_foot is a toe
        if agree and not chain and source_sides[i] == target_sides[k]:
            pairs[name] = source_names[i]
            used.add(i)

    source_depth = _depths(source_parents)
    for k, name in enumerate(target_names):
        if name in pairs or target_roles[k] is None:
            continue
        role, side = target_roles[k], target_sides[k]
        candidates = [i for i in range(len(source_names)) if i not in used
                      and source_roles[i] == role and source_sides[i] == side]
        if not candidates:
            continue
        if role in ("spine", "neck"):
            continue  # chains: below
        best = min(candidates, key=lambda i: source_depth[i])  # the first along the chain
        pairs[name] = source_names[best]
        used.add(best)

    for role in ("spine", "neck"):
        target_chain = [k for k in np.argsort(_depths(target_parents), kind="stable")
                        if target_roles[k] == role and target_names[k] not in pairs]
        source_chain = [i for i in np.argsort(source_depth, kind="stable")
                        if source_roles[i] == role and i not in used]
        if not target_chain or not source_chain:
            continue
        target_at = _chain_fractions(target_chain, target_parents, target_positions, target_roles)
        source_at = _chain_fractions(source_chain, source_parents, source_positions, source_roles)
        for a, b in _in_order(target_at, source_at):
            pairs[target_names[target_chain[a]]] = source_names[source_chain[b]]
            used.add(source_chain[b])

    for k, i in _finger_pairs(source_names, source_sides, target_names, target_sides,
                              source_depth, _depths(target_parents)):
        if target_names[k] not in pairs and i not in used:
            pairs[target_names[k]] = source_names[i]
            used.add(i)

    source_of = dict(zip(source_names, originals[0]))
    target_of = dict(zip(target_names, originals[1]))
    return JointMap({target_of[n]: source_of[pairs[n]] for n in target_names if n in pairs},
                    tuple(target_of[n] for n in target_names if n not in pairs),
                    tuple(originals[0][i] for i in range(len(source_names)) if i not in used),
                    tuple(notes))
