"""A humanoid the project makes itself: watertight, one piece, straight limbs, A-pose.

The body is the zero level set of a smooth union of tapered capsules, one per bone, so its
joints are known exactly (the capsules' end points), and it is meshed by surface nets: one
vertex per grid cell the surface crosses, one quad per grid edge it crosses. Deterministic:
the same arguments give the same mesh, bit for bit.

Frame: metres, +Y up, facing +Z, the character's left is +X, feet on y = 0.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: (name, parent) in parents-before-children order; names follow the CMU/MakeHuman rig.
JOINTS = (
    ("Hips", None), ("Spine", "Hips"), ("Spine1", "Spine"), ("Neck", "Spine1"), ("Head", "Neck"),
    ("HeadTop", "Head"),
    ("LeftArm", "Spine1"), ("LeftForeArm", "LeftArm"), ("LeftHand", "LeftForeArm"),
    ("LeftHandEnd", "LeftHand"),
    ("RightArm", "Spine1"), ("RightForeArm", "RightArm"), ("RightHand", "RightForeArm"),
    ("RightHandEnd", "RightHand"),
    ("LeftUpLeg", "Hips"), ("LeftLeg", "LeftUpLeg"), ("LeftFoot", "LeftLeg"),
    ("LeftToeBase", "LeftFoot"), ("LeftToeEnd", "LeftToeBase"),
    ("RightUpLeg", "Hips"), ("RightLeg", "RightUpLeg"), ("RightFoot", "RightLeg"),
    ("RightToeBase", "RightFoot"), ("RightToeEnd", "RightToeBase"),
)
#: Joints that only end a capsule (the tips of the head, hands and toes), not real joints.
TIPS = ("HeadTop", "LeftHandEnd", "RightHandEnd", "LeftToeEnd", "RightToeEnd")


@dataclass(frozen=True)
class Humanoid:
    """A generated body.

    Attributes
    ----------
    points : (n, 3) float64 ndarray
    face_counts : (f,) int64 ndarray
        All 4: the mesh is made of quads.
    face_indices : (4 f,) int64 ndarray
    joints : dict of str to (3,) ndarray
        Ground-truth joint centres (tips excluded).
    parents : dict of str to str or None
    """

    points: np.ndarray
    face_counts: np.ndarray
    face_indices: np.ndarray
    joints: dict
    parents: dict


def joint_layout(height=1.75, arm_angle=45.0):
    """Joint centres of a standing body of ``height`` metres with arms ``arm_angle`` degrees
    below horizontal."""
    h = height / 1.75
    down = np.radians(arm_angle)
    arm = np.array([np.cos(down), -np.sin(down), 0.0])
    p = {
        "Hips": [0, 0.98, 0], "Spine": [0, 1.12, -0.01], "Spine1": [0, 1.30, -0.02],
        "Neck": [0, 1.47, -0.02], "Head": [0, 1.56, 0.0], "HeadTop": [0, 1.72, 0.01],
        "LeftUpLeg": [0.09, 0.92, 0], "LeftLeg": [0.10, 0.50, 0.01], "LeftFoot": [0.11, 0.08, -0.01],
        "LeftToeBase": [0.115, 0.03, 0.13], "LeftToeEnd": [0.12, 0.03, 0.19],
    }
    shoulder = np.array([0.19, 1.40, -0.02])
    p["LeftArm"] = shoulder
    p["LeftForeArm"] = shoulder + 0.29 * arm
    p["LeftHand"] = shoulder + 0.54 * arm
    p["LeftHandEnd"] = shoulder + 0.70 * arm
    joints = {k: np.asarray(v, float) * h for k, v in p.items()}
    for name in list(joints):
        if name.startswith("Left"):
            mirrored = joints[name].copy()
            mirrored[0] = -mirrored[0]
            joints[mirrored_name(name)] = mirrored
    return joints


def mirrored_name(name):
    """The right-side joint of a ``Left…`` one; other names stay as they are."""
    return "Right" + name[4:] if name.startswith("Left") else name


#: (from, to, radius at from, radius at to), metres for a 1.75 m body
_BONES = (
    ("Hips", "Spine", 0.135, 0.125), ("Spine", "Spine1", 0.125, 0.14), ("Spine1", "Neck", 0.13, 0.06),
    ("Neck", "Head", 0.055, 0.06), ("Head", "HeadTop", 0.095, 0.07),
    ("LeftArm", "LeftForeArm", 0.05, 0.042), ("LeftForeArm", "LeftHand", 0.04, 0.03),
    ("LeftHand", "LeftHandEnd", 0.035, 0.025),
    ("Hips", "LeftUpLeg", 0.1, 0.085), ("LeftUpLeg", "LeftLeg", 0.085, 0.055),
    ("LeftLeg", "LeftFoot", 0.052, 0.038), ("LeftFoot", "LeftToeBase", 0.04, 0.032),
    ("LeftToeBase", "LeftToeEnd", 0.03, 0.022), ("Spine1", "LeftArm", 0.07, 0.055),
)


def _bones(joints, scale):
    for a, b, ra, rb in _BONES:
        yield joints[a], joints[b], ra * scale, rb * scale
        if a.startswith("Left") or b.startswith("Left"):
            yield joints[mirrored_name(a)], joints[mirrored_name(b)], ra * scale, rb * scale


def round_cone_distance(points, a, b, ra, rb):
    """Exact signed distance to the convex hull of two spheres (a tapered capsule)."""
    ba = b - a
    l2 = ba @ ba
    rr = ra - rb
    a2 = l2 - rr * rr
    pa = points - a
    y = pa @ ba
    z = y - l2
    x2 = np.sum((pa * l2 - y[..., None] * ba) ** 2, axis=-1)
    y2, z2 = y * y * l2, z * z * l2
    k = np.sign(rr) * rr * rr * x2
    side = (np.sqrt(np.maximum(x2 * a2 / l2, 0.0)) + y * rr) / l2 - ra
    near_b = np.sqrt(x2 + z2) / l2 - rb
    near_a = np.sqrt(x2 + y2) / l2 - ra
    return np.where(np.sign(z) * a2 * z2 > k, near_b, np.where(np.sign(y) * a2 * y2 < k, near_a, side))


def body_distance(axes, joints, scale=1.0, smoothness=0.02):
    """Approximate signed distance to the body on a grid: a smooth union of tapered capsules.

    Parameters
    ----------
    axes : three 1-d float64 ndarrays
        Grid coordinates along x, y and z (uniformly spaced).
    joints : dict of str to (3,) ndarray
    scale : float
        Body height over 1.75 m.

    Returns
    -------
    (nx, ny, nz) float64 ndarray
        Exact near the surface; points far from every capsule keep a positive stand-in.
    """
    return capsule_union(axes, _bones(joints, scale), smoothness * scale, far=10.0 * scale)


def capsule_union(axes, capsules, k, *, far=10.0):
    """Smooth union (blend width ``k``) of tapered capsules ``(a, b, ra, rb)`` on a grid;
    ``far`` where no capsule reaches."""
    spacing = axes[0][1] - axes[0][0]
    result = np.full([len(a) for a in axes], far)
    for a, b, ra, rb in capsules:
        margin = max(ra, rb) + k + 2 * spacing
        box = [np.flatnonzero((axis >= min(a[i], b[i]) - margin) & (axis <= max(a[i], b[i]) + margin))
               for i, axis in enumerate(axes)]
        if any(len(x) == 0 for x in box):
            continue
        window = tuple(slice(x[0], x[-1] + 1) for x in box)
        points = np.stack(np.meshgrid(*[axes[i][box[i]] for i in range(3)], indexing="ij"), axis=-1)
        d = round_cone_distance(points, a, b, ra, rb)
        result[window] = smooth_union(result[window], d, k)
    return result


def smooth_union(a, b, k):
    """Polynomial smooth minimum of two distance fields, blending over ``k``."""
    blend = np.clip(0.5 + 0.5 * (b - a) / k, 0.0, 1.0)
    return b * (1 - blend) + a * blend - k * blend * (1 - blend)


def _without_checkerboards(values, rounds=8):
    """Remove ambiguous grid faces (inside corners only diagonal to each other).

    Such faces appear where a thin stretch of surface grazes a grid plane at an angle; they
    make surface nets share an edge among four quads. Each one is settled by the value at
    the face's centre: the corners of the losing diagonal take a tiny value of the winning
    sign, moving the surface by less than a cell.
    """
    values = values.copy()
    tiny = 1e-6 * float(np.abs(values).max())
    for _ in range(rounds):
        changed = False
        for axis in range(3):
            u, v = [x for x in range(3) if x != axis]
            def corner(du, dv):
                index = [slice(None)] * 3
                index[u] = slice(du, values.shape[u] - 1 + du)
                index[v] = slice(dv, values.shape[v] - 1 + dv)
                return tuple(index)
            c00, c10, c11, c01 = (corner(0, 0), corner(1, 0), corner(1, 1), corner(0, 1))
            a, b, c, d = (values[c00] < 0, values[c10] < 0, values[c11] < 0, values[c01] < 0)
            ambiguous = (a == c) & (b == d) & (a != b)
            if not ambiguous.any():
                continue
            changed = True
            centre = (values[c00] + values[c10] + values[c11] + values[c01]) / 4
            for view, is_inside in ((c00, a), (c10, b), (c11, c), (c01, d)):
                block = values[view]
                # corners on the diagonal whose sign disagrees with the centre change sign
                wrong = ambiguous & (is_inside != (centre < 0))
                block[wrong] = np.where(centre[wrong] < 0, -tiny, tiny)
        if not changed:
            break
    return values


def surface_nets(values, origin, spacing):
    """Quads of the zero level set of a sampled function (negative inside).

    Parameters
    ----------
    values : (nx, ny, nz) float64 ndarray
        Positive on the whole border of the grid.
    origin : (3,) float64 ndarray
    spacing : float

    Returns
    -------
    points : (v, 3) float64 ndarray
    quads : (f, 4) int64 ndarray
        Counter-clockwise seen from outside.
    """
    values = _without_checkerboards(values)
    inside = values < 0
    shape = np.array(values.shape)
    corners = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)])
    cell = np.stack([inside[i:shape[0] - 1 + i, j:shape[1] - 1 + j, k:shape[2] - 1 + k]
                     for i, j, k in corners])
    active = cell.any(axis=0) & ~cell.all(axis=0)
    cells = np.argwhere(active)
    index = -np.ones(active.shape, dtype=np.int64)
    index[tuple(cells.T)] = np.arange(len(cells))
    # vertex = mean of the edge crossings in the cell
    total = np.zeros((len(cells), 3))
    count = np.zeros(len(cells))
    for axis in range(3):
        for a in (0, 1):
            for b in (0, 1):
                offset = np.zeros(3, dtype=np.int64)
                others = [x for x in range(3) if x != axis]
                offset[others[0]], offset[others[1]] = a, b
                p0 = cells + offset
                p1 = p0.copy()
                p1[:, axis] += 1
                v0, v1 = values[tuple(p0.T)], values[tuple(p1.T)]
                cross = (v0 < 0) != (v1 < 0)
                t = v0[cross] / (v0[cross] - v1[cross])
                total[cross] += p0[cross] + t[:, None] * (p1[cross] - p0[cross])
                count[cross] += 1
    points = origin + spacing * (total / count[:, None])
    quads = []
    for axis in range(3):
        u, v = [x for x in range(3) if x != axis]
        lo = [slice(None)] * 3
        hi = [slice(None)] * 3
        lo[axis], hi[axis] = slice(0, -1), slice(1, None)
        crossing = inside[tuple(lo)] != inside[tuple(hi)]
        edges = np.argwhere(crossing)
        # the four cells around an edge along `axis` at grid point e
        keep = (edges[:, u] > 0) & (edges[:, v] > 0)
        edges = edges[keep]
        outward = ~inside[tuple(edges.T)]  # leaving the body along +axis: normal points -axis
        ring = []
        for du, dv in ((-1, -1), (0, -1), (0, 0), (-1, 0)):
            c = edges.copy()
            c[:, u] += du
            c[:, v] += dv
            ring.append(index[tuple(c.T)])
        ring = np.stack(ring, axis=1)
        flip = ~outward if (axis == 1) else outward
        ring[flip] = ring[flip][:, ::-1]
        quads.append(ring)
    return points, np.concatenate(quads)


def make_humanoid(*, height=1.75, arm_angle=45.0, cell=0.0125):
    """Generate the humanoid.

    Parameters
    ----------
    height : float
        Metres, crown to sole.
    arm_angle : float
        Degrees the arms point below horizontal (45 = A-pose, 0 = T-pose).
    cell : float
        Grid spacing in metres for a 1.75 m body; it sets the vertex count (0.0125 gives
        about 15k vertices).

    Returns
    -------
    Humanoid
    """
    scale = height / 1.75
    joints = joint_layout(height, arm_angle)
    axes, lo = body_grid(joints, cell * scale, 0.16 * scale)
    points, quads = surface_nets(body_distance(axes, joints, scale), lo, cell * scale)
    return standing_on_floor(points, quads, joints)


def body_grid(joints, spacing, margin, *, symmetric=True):
    """Grid axes around the joints (``margin`` beyond them), symmetric left/right about
    x = 0 unless told otherwise, and the grid's origin."""
    everything = np.array(list(joints.values()))
    lo = everything.min(axis=0) - margin
    hi = everything.max(axis=0) + margin
    counts = np.ceil((hi - lo) / spacing).astype(int) + 1
    axes = [lo[i] + spacing * np.arange(counts[i]) for i in range(3)]
    if symmetric:
        axes[0] = spacing * (np.arange(counts[0]) - (counts[0] - 1) / 2)
        lo[0] = axes[0][0]
    return axes, lo


def standing_on_floor(points, quads, joints):
    """The :class:`Humanoid` of a meshed body, moved so that its soles are on y = 0."""
    floor = points[:, 1].min()
    points = points - np.array([0, floor, 0])
    truth = {k: v - np.array([0, floor, 0]) for k, v in joints.items() if k not in TIPS}
    parents = {name: parent for name, parent in JOINTS if name not in TIPS}
    return Humanoid(points, np.full(len(quads), 4, dtype=np.int64), quads.ravel(), truth, parents)
