"""A whole character: which meshes are bound with the body, and authoring its rig.

Every other mesh under the body's SkelRoot (clothes, eyes, teeth, hair cards) is bound to
the skeleton too, with the weights of the body's closest point; meshes outside it, or
inside an instance, are left unbound with a warning.
"""
from __future__ import annotations

import warnings

import numpy as np
from pxr import UsdGeom

from .query import sampled_at
from .read import ONLY_MESH, choose_mesh, markers_of, meshes, read_markers, read_mesh, renders
from .write import skel_root_path, write_rig


#: A body mesh holding less than this share of the surface of the meshes bound with it is
#: one part of a body made of several meshes (a robot or a mannequin exported part by part:
#: RobotExpressive's largest part holds 20 % of its 19 meshes' surface, the Quaternius
#: body 99.6 % beside its eyes and brows): the rig is made on all of them together.
BODY_SHARE = 0.5
#: A piece whose open rim lies within this share of the body's size of the body's own
#: open rim continues it (a head cut off at the neck): the rig is made on both.
SEAM_TOLERANCE = 0.005


def _character(stage, body):
    """``(root, others, skipped)``: the body's SkelRoot path, the meshes under it and those
    outside it."""
    root = skel_root_path(body)
    others, skipped = [], []
    for prim in meshes(stage):
        if prim.GetPath() == body.GetPath():
            continue
        if prim.GetPath().HasPrefix(root) and not prim.IsInstanceProxy() and not _empty(prim):
            others.append(prim)
        else:
            skipped.append(prim)
    return root, others, skipped


def _empty(prim):
    """Whether a mesh has no points or no faces (a placeholder): nothing to bind."""
    mesh, time = UsdGeom.Mesh(prim), sampled_at(prim)
    points, counts = mesh.GetPointsAttr().Get(time), mesh.GetFaceVertexCountsAttr().Get(time)
    return not points or not counts


def character_meshes(stage, body):
    """``(others, skipped)``: the meshes bound with ``body`` and those left unbound (warned:
    outside the SkelRoot, inside an instance under it, whose meshes are read-only, or with
    nothing to bind, no points or no faces)."""
    root, others, skipped = _character(stage, body)
    empty = [p for p in skipped if p.GetPath().HasPrefix(root) and _empty(p)]
    inside = [p for p in skipped if p.GetPath().HasPrefix(root) and p not in empty]
    outside = [p for p in skipped if not p.GetPath().HasPrefix(root)]
    if empty:
        warnings.warn(f"{len(empty)} mesh(es) under the SkelRoot <{root}> with no points or "
                      f"no faces left unbound: {_some(empty)}")
    if outside:
        warnings.warn(f"{len(outside)} mesh(es) not under the SkelRoot <{root}> "
                      f"of the body left unbound: {_some(outside)}")
    if inside:
        instances = sorted({str(_instance_of(p).GetPath()) for p in inside})
        warnings.warn(f"{len(inside)} mesh(es) inside instances under the SkelRoot <{root}> "
                      f"left unbound (an instance's meshes cannot be bound; make "
                      f"{', '.join(f'<{i}>' for i in instances[:3])}"
                      f"{' …' if len(instances) > 3 else ''} not instanceable to have them "
                      f"follow the skeleton): {_some(inside)}")
    return others, skipped


def _instance_of(prim):
    """The instance prim an instance proxy lies under."""
    while prim and not prim.IsInstance():
        prim = prim.GetParent()
    return prim


def _some(prims, shown=3):
    """The first ``shown`` prims' paths, for a message."""
    return ", ".join(f"<{p.GetPath()}>" for p in prims[:shown]) + (" …" if len(prims) > shown else "")


def body_parts(stage, body):
    """The meshes the rig is made on, as ``(prim, PolygonMesh in world space)`` pairs, the
    body first: every mesh bound with it that renders (not a proxy, guide or hidden one)
    when the body holds less than ``BODY_SHARE`` of their surface (see there); else the
    body and the meshes that continue it across an open seam (a head, hands or feet
    exported as meshes of their own: :mod:`~kinskel_usd.geometry.seams`)."""
    others = [p for p in _character(stage, body)[1] if renders(p)]  # not a proxy hull
    parts = [(prim, read_mesh(prim)[0]) for prim in [body] + others]
    if not others:
        return parts
    # here, not above: scipy.spatial takes 0.15-0.3 s to import, which a one-mesh rig does
    # in the stage it runs beside the contraction
    from ..geometry.seams import continues, rim_points
    from ..geometry.surface import triangle_areas, triangulate

    triangles = [triangulate(p.face_counts, p.face_indices)[0] for _, p in parts]
    areas = [float(triangle_areas(p.points, t).sum()) for (_, p), t in zip(parts, triangles)]
    if areas[0] < BODY_SHARE * sum(areas):
        return parts
    points = parts[0][1].points
    rim = rim_points(points, triangles[0])
    tolerance = SEAM_TOLERANCE * float(np.linalg.norm(np.ptp(points, axis=0)))
    return parts[:1] + [part for part, t in zip(parts[1:], triangles[1:])
                        if continues(rim, part[1].points, t, tolerance)]


def character_markers(stage, mesh=None, *, said=True):
    """The markers of the character to rig: every marker on the stage, or with its body
    named (``mesh``), those under the root it is rigged under (its SkelRoot), so that a
    scene's other characters' markers are not taken for its own; every marker still where
    none lies under the root (markers kept beside the character)."""
    if not mesh:
        return read_markers(stage, said=said)
    return markers_of(stage, skel_root_path(choose_mesh(stage, mesh)[0]), said=said)


def body_mesh(stage, mesh=None, markers=None):
    """What a rig or a proposal is made on: ``(prim, choice, parts, polygons)``, the body
    mesh (:func:`~kinskel_usd.usd.read.choose_mesh`, near ``markers``, world positions,
    when given) and why it was chosen, its
    :func:`body_parts`, and their polygons as one mesh. Warns when the body was chosen
    among several meshes or is made of several.

    Raises
    ------
    BadInputError
        As ``choose_mesh`` does, and for a mesh no SkelRoot can hold.
    """
    prim, choice = choose_mesh(stage, mesh, markers)
    if mesh is None and choice != ONLY_MESH:
        warnings.warn(f"body mesh: <{prim.GetPath()}>, {choice}")
    root = skel_root_path(prim)  # a mesh no SkelRoot can hold fails before any work
    parts = body_parts(stage, prim)
    for part, _ in parts:
        time = sampled_at(part)
        if not time.IsDefault():
            count = UsdGeom.Mesh(part).GetPointsAttr().GetNumTimeSamples()
            warnings.warn(f"mesh <{part.GetPath()}>: its points have {count} time sample(s) and "
                          f"no default; rigged as they are at time {time.GetValue():g} (written "
                          "as their default value too)"
                          + (" (UsdSkel skins each frame's points as they are: is it a cache?)"
                             if count > 1 else ""))
    if len(parts) == 1:
        return prim, choice, parts, parts[0][1]
    warnings.warn(f"the body is made of {len(parts)} meshes (<{prim.GetPath()}> and "
                  f"{_some([part for part, _ in parts[1:]])}): rigged as one")
    # messages about the joined body name all of it, not the part chosen among them
    name = f"<{root}> ({len(parts)} meshes)"
    return prim, choice, parts, joined([part for _, part in parts], name)


def joined(polygons, name):
    """One :class:`~kinskel_usd.model.PolygonMesh` of several, points one after the other."""
    from ..model import PolygonMesh

    offsets = np.cumsum([0] + [len(p.points) for p in polygons])[:-1]
    return PolygonMesh(np.concatenate([p.points for p in polygons]),
                       np.concatenate([p.face_counts for p in polygons]),
                       np.concatenate([p.face_indices + o for p, o in zip(polygons, offsets)]),
                       name=name)


def write_character_rig(stage, body, rig, parts=None):
    """Author ``rig`` (a :class:`~kinskel_usd.model.MeshRig`) for the body and every
    other mesh of its character. ``parts``: the meshes the rig was made on, the body first
    (:func:`body_parts`), which take their own rows of its weights; the others take the
    weights of the body's closest point. Returns ``(RigPaths, bound prims, skipped prims)``."""
    from ..model import SkinWeights

    parts = parts or [(body, read_mesh(body)[0])]
    others, skipped = character_meshes(stage, body)
    rows = np.cumsum([0] + [len(polygons.points) for _, polygons in parts])
    parts = [prim for prim, _ in parts]
    own = [SkinWeights(rig.weights.indices[a:b], rig.weights.weights[a:b])
           for a, b in zip(rows[:-1], rows[1:])]
    slots = rig.weights.indices.shape[1]
    in_parts = {str(prim.GetPath()) for prim in parts}
    bound = list(zip(parts[1:], own[1:])) + [
        (prim, _carried(rig, read_mesh(prim)[0], slots))
        for prim in others if str(prim.GetPath()) not in in_parts]
    paths = write_rig(stage, body, rig.skeleton, own[0], others=bound)
    _settle_sampled_points(stage, [body] + [prim for prim, _ in bound])
    return paths, [prim for prim, _ in bound], skipped



def _carried(rig, polygons, slots):
    """Another mesh's weights: its closest body points', each of its parts that holds no
    joint and nearly follows one bone already following it alone (a sword, an eye; clothes
    over a joint and long hair cards keep their blend)."""
    return rig.carried_weights(polygons.points, slots,
                               faces=(polygons.face_counts, polygons.face_indices))

def _settle_sampled_points(stage, prims):
    """Bound meshes whose points have time samples only get the sample the rig was made
    on as their default value too (what UsdSkel and DCCs read as the bind pose), and the
    stage the time range and rates its samples play at, where it has none."""
    from .write import set_playback

    times = []
    for prim in prims:
        time = sampled_at(prim)
        if time.IsDefault():
            continue
        points = UsdGeom.Mesh(prim).GetPointsAttr()
        points.Set(points.Get(time))
        times += points.GetTimeSamples()
    if times:  # the stage's own range kept; the rates made explicit where missing
        set_playback(stage, *((stage.GetStartTimeCode(), stage.GetEndTimeCode())
                              if stage.HasAuthoredTimeCodeRange() else (min(times), max(times))))


def record_markers(stage, body, markers):
    """The markers a rig was made from, as marker prims on the stage, so the output shows
    what made it (and can be rigged again): prims of the same joints moved where the rig
    took them (a markers file's positions), the others (a file's, proposed ones, with their
    source and confidence) made under the character's SkelRoot (or where it will be)."""
    from ..model import Markers
    from .asset import define_markers, move_markers

    root = skel_root_path(body)  # with the character, not at a scene's default prim
    present = markers_of(stage, root, said=False)  # said when the rig read them
    at = dict(zip(present.names, present.positions))
    moved = {n: p for n, p in zip(markers.names, markers.positions)
             if n in at and not np.allclose(at[n], p, rtol=0, atol=1e-9 * max(1.0, np.abs(p).max()))}
    if moved:
        move_markers(stage, moved, root)
    new = [j for j, name in enumerate(markers.names) if name not in at]
    if new:
        define_markers(stage, root, Markers(tuple(markers.names[j] for j in new), markers.positions[new],
                                            tuple(markers.sources[j] for j in new),
                                            markers.confidence[new]))
