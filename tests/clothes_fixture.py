"""A shared MakeHuman body dressed the way characters from a DCC or a store come: clothes
as surfaces of their own over the whole body."""
import numpy as np

from realdata import body

#: The bones a shirt with sleeves to the elbows and shorts to the knees cover.
_COVERED = [("Hips", "Spine"), ("Spine", "Spine1"), ("Spine1", "Neck")] + [
    bone for side in ("Left", "Right")
    for bone in (("Spine1", f"{side}Arm"), (f"{side}Arm", f"{side}ForeArm"),
                 ("Hips", f"{side}UpLeg"), (f"{side}UpLeg", f"{side}Leg"))]
_BARE = [("Neck", "Head")] + [
    bone for side in ("Left", "Right")
    for bone in ((f"{side}ForeArm", f"{side}Hand"), (f"{side}Leg", f"{side}Foot"),
                 (f"{side}Foot", f"{side}ToeBase"))]


def _to_bone(points, a, b):
    along = b - a
    t = np.clip((points - a) @ along / (along @ along), 0.0, 1.0)
    return np.linalg.norm(points - (a + t[:, None] * along), axis=1)


def dressed(name="mh_base_neutral", offsets=(0.012,)):
    """``(body points, body triangles, layers, truth, front)``: the body, and one garment
    (a shirt and shorts in one, open at the neck, elbows and knees) per offset, each the skin it
    covers lifted along the normals by that share of the height; ``layers`` is a list of
    ``(points, triangles)``, innermost first."""
    import trimesh

    points, triangles, truth, front = body(name)
    height = np.ptp(points[:, 1])
    normals = trimesh.Trimesh(points, triangles, process=False).vertex_normals
    centres = points[triangles].mean(axis=1)
    bones = _COVERED + _BARE
    nearest = np.argmin(np.stack([_to_bone(centres, truth[a], truth[b]) for a, b in bones],
                                 axis=1), axis=1)
    cloth = triangles[nearest < len(_COVERED)]
    used = np.unique(cloth)
    index = np.full(len(points), -1)
    index[used] = np.arange(len(used))
    layers = [(points[used] + normals[used] * offset * height, index[cloth])
              for offset in offsets]
    return points, triangles, layers, truth, front


def merged(points, triangles, layers):
    """The body and its layers as one mesh of several shells."""
    all_points, all_triangles, start = [points], [triangles], len(points)
    for p, t in layers:
        all_points.append(p)
        all_triangles.append(t + start)
        start += len(p)
    return np.vstack(all_points), np.vstack(all_triangles)


def thickened(inner, outer):
    """One closed garment from two sheets of the same triangles: ``outer`` as it is,
    ``inner`` turned to face the body, their rims joined (a garment given a thickness, as
    a game character's often is)."""
    count, triangles = len(outer[0]), outer[1]
    directed = np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]])
    key = np.minimum(directed[:, 0], directed[:, 1]) * count + np.maximum(directed[:, 0],
                                                                           directed[:, 1])
    keys, uses = np.unique(key, return_counts=True)
    u, v = directed[np.isin(key, keys[uses == 1])].T
    rims = [np.column_stack([v, u, u + count]), np.column_stack([v, u + count, v + count])]
    return (np.vstack([outer[0], inner[0]]),
            np.vstack([triangles, inner[1][:, ::-1] + count] + rims))
