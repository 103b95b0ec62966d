"""Reading what the rig needs from a stage: the body mesh, its markers, the up axis."""
from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
from pxr import Sdf, Tf, Usd, UsdGeom

from ..errors import BadInputError
from ..model import AUTO, USER, Markers, PolygonMesh
from .convert import matrix_from_usd, transform_points
from .query import box_cache, grown_box, sampled_at, transform_sampled_at, world_matrix
from .schema import CONFIDENCE_ATTR, JOINT_ATTR, SOURCE_ATTR, is_marker


def open_stage(path):
    """Open a USD file for reading, or raise BadInputError naming it."""
    from ..mesh_files import MESH_SUFFIXES, export_hint

    path = Path(path)
    if not path.is_file():
        raise BadInputError(f"{path}: no such file")
    if path.suffix.lower() in MESH_SUFFIXES:
        raise BadInputError(f"{path}: a mesh file, not USD; make it a USD asset first: kinskel "
                            f"import {path.name} -o {path.stem}.usda (kinskel batch takes mesh "
                            "files as they are)")
    try:
        layer = Sdf.Layer.FindOrOpen(str(path))
    except Tf.ErrorException as error:
        if "Cannot determine file format" in str(error):  # no reader for its suffix
            raise BadInputError(f"{path}: not a USD file (kinskel reads .usda, .usdc, .usd and "
                                f".usdz{export_hint(path.suffix)})") from None
        raise BadInputError(f"{path}: not a USD file ({_first_line(error)})") from None
    if layer is None:
        raise BadInputError(f"{path}: not a USD file")
    return Usd.Stage.Open(layer, load=Usd.Stage.LoadAll)


#: The tag of a layer made by ``Usd.Stage.CreateInMemory()`` with none given.
IN_MEMORY_TAG = "tmp.usda"


def stage_name(stage):
    """What to call a stage in messages: its root layer's file, or for a layer in memory
    the file it was made from (its tag, see :func:`~.output.stage_to_write`), never an
    anonymous layer's identifier."""
    layer = stage.GetRootLayer()
    if not layer.anonymous:
        return layer.identifier
    tag = layer.GetDisplayName()
    # "tmp.usda" is the tag usd-core gives Usd.Stage.CreateInMemory() called without one
    return tag if Path(tag).stem and tag != IN_MEMORY_TAG else "the stage in memory"


def _first_line(error):
    text = str(error).strip().splitlines()
    return text[-1].strip() if text else type(error).__name__


def up_vector(stage):
    """The stage's up axis as a unit vector."""
    return np.array([0.0, 0.0, 1.0]) if UsdGeom.GetStageUpAxis(stage) == UsdGeom.Tokens.z \
        else np.array([0.0, 1.0, 0.0])


def meshes(stage):
    """Every Mesh prim on the stage, instance proxies included."""
    return [p for p in Usd.PrimRange.Stage(stage, Usd.TraverseInstanceProxies())
            if p.IsA(UsdGeom.Mesh)]


#: The reason :func:`choose_mesh` gives when there was no choice to make.
ONLY_MESH = "the only mesh"


def choose_mesh(stage, mesh_path=None, markers=None):
    """The body mesh: the prim at ``mesh_path``, else the stage's only mesh, else its
    largest closed mesh (by enclosed volume; by area when none is closed) among those that
    render and, given ``markers`` (world positions, ``(k, 3)``), among those whose bounding
    boxes hold the most of them (a character beside props, or beside other characters).

    Returns
    -------
    (Usd.Prim, str)
        The mesh and why it was chosen (for the report).

    Raises
    ------
    BadInputError
        No mesh, a path that is not a mesh, or a mesh inside an instance (a rigged character
        must not be instanced).
    """
    where = stage_name(stage)
    if mesh_path:
        prim = stage.GetPrimAtPath(Sdf.Path(str(mesh_path)))
        if not prim or not prim.IsA(UsdGeom.Mesh):
            raise BadInputError(f"{where}: <{mesh_path}> is not a Mesh prim")
        reason = "named with --mesh"
    else:
        found = meshes(stage)
        if not found:
            raise BadInputError(f"{where}: the stage has no Mesh prim")
        if len(found) == 1:
            prim, reason = found[0], ONLY_MESH
        else:
            # a proxy or guide mesh (a viewport stand-in, a collision hull) or a hidden one is
            # not the body while a mesh that renders is there
            drawn = [p for p in found if renders(p)] or found
            among = f"{len(drawn)} that render (of {len(found)})" if len(drawn) < len(found) else f"{len(found)}"
            drawn, held = _holding_markers(drawn, markers)
            if held:
                among = f"{len(drawn)} holding {held} of the {len(markers)} markers"
            sizes = [_body_size(p) for p in drawn]
            largest = max(range(len(drawn)), key=sizes.__getitem__)  # (closed, size) pairs
            prim, closed = drawn[largest], sizes[largest][0]
            reason = (f"the largest {'closed ' if closed else ''}mesh of {among} "
                      f"({'none is closed: by area' if not closed else 'by enclosed volume'}); "
                      "name another with --mesh")
    if prim.IsInstanceProxy() or prim.IsInPrototype():
        raise BadInputError(f"{where}: mesh <{prim.GetPath()}> is inside an instance; make it "
                            "uninstanced (rigged characters must not be instanced)")
    return prim, reason


#: A marker within this share of a mesh's size outside its bounding box is on it.
MARKER_REACH = 0.05


def _holding_markers(candidates, markers):
    """``(meshes, count)``: the candidates whose bounding boxes hold the most markers, and
    how many; all of them and 0 when no box holds one (or no markers are given)."""
    if markers is None or len(markers) == 0:
        return candidates, 0
    markers = np.asarray(markers, dtype=np.float64)
    cache = box_cache(UsdGeom.Tokens.default_, UsdGeom.Tokens.render)
    counts = []
    for prim in candidates:
        box = grown_box(cache, prim, MARKER_REACH)
        counts.append(0 if box is None else
                      int(((markers >= box[0]) & (markers <= box[1])).all(axis=1).sum()))
    best = max(counts)
    if best == 0:
        return candidates, 0
    return [p for p, c in zip(candidates, counts) if c == best], best


def renders(prim):
    """Whether a mesh is drawn in a render: visible, of the default or render purpose."""
    imageable = UsdGeom.Imageable(prim)
    return (imageable.ComputeVisibility() != UsdGeom.Tokens.invisible
            and imageable.ComputePurpose() in (UsdGeom.Tokens.default_, UsdGeom.Tokens.render))


def _body_size(prim):
    """``(closed, size)``: closed meshes first, then by volume (closed) or area (open)."""
    from ..geometry.surface import enclosed_volume, is_closed, prepare_surface, triangle_areas

    try:
        polygons, _ = read_mesh(prim)
        surface = prepare_surface(polygons.points, polygons.face_counts, polygons.face_indices)
    except BadInputError:
        return (False, -1.0)
    closed = is_closed(surface.triangles)
    scale3 = surface.scale ** 3
    if closed:
        return (True, abs(enclosed_volume(surface.vertices, surface.triangles)) * scale3)
    return (False, float(triangle_areas(surface.vertices, surface.triangles).sum()) * surface.scale ** 2)



def read_mesh(prim):
    """The mesh's polygons with points in world space (at :func:`sampled_at`), wound
    right-handed there: a ``leftHanded`` mesh's polygons, or those of a mesh mirrored by its
    transform (a negative determinant), are read in the opposite order, so that their
    normals point where usd-core draws them.

    Returns
    -------
    (PolygonMesh, (4, 4) ndarray)
        The mesh in world space and its local-to-world matrix.
    """
    mesh = UsdGeom.Mesh(prim)
    name = str(prim.GetPath())
    time = sampled_at(prim)
    points = mesh.GetPointsAttr().Get(time)
    counts = mesh.GetFaceVertexCountsAttr().Get(time)
    indices = mesh.GetFaceVertexIndicesAttr().Get(time)
    if points is None or len(points) == 0:
        raise BadInputError(f"mesh <{name}> has no points")
    if counts is None or len(counts) == 0 or indices is None:
        raise BadInputError(f"mesh <{name}> has no faces")
    local = np.array(points, dtype=np.float64)
    if not np.isfinite(local).all():
        bad = int(np.flatnonzero(~np.isfinite(local).all(axis=1))[0])
        raise BadInputError(f"mesh <{name}>: point {bad} is not finite")
    matrix = world_matrix(prim, time)
    scales = np.linalg.svd(matrix[:3, :3], compute_uv=False)
    if not np.isfinite(scales).all() or scales[-1] <= 1e-9 * scales[0]:
        raise BadInputError(f"mesh <{name}>: its world transform flattens it (a scale of 0 "
                            "on it or a prim above it); give it a transform with volume")
    counts, indices = np.array(counts), np.array(indices)
    left = mesh.GetOrientationAttr().Get() == UsdGeom.Tokens.leftHanded
    if left != (np.linalg.det(matrix[:3, :3]) < 0) and counts.sum() == len(indices):
        from ..geometry.surface import reversed_faces

        indices = reversed_faces(counts, indices)
    polygons = PolygonMesh(transform_points(matrix, local), counts, indices, name=name)
    return polygons, matrix


def read_markers(stage, *, said=True, under=None):
    """Joint markers on the stage (or only those under the prim path ``under``: one
    character's in a scene of several), at their prims' world-space translations (where
    their transforms have time samples only, at the first:
    :func:`.query.transform_sampled_at`; warned when they have several, unless not
    ``said``).

    A marker is a prim with ``KinskelJointMarkerAPI`` applied (or a ``kinskel:joint`` value
    authored, for files read without the plugin); its joint name is that value, or the
    prim's name when the value is empty.
    """
    names, positions, sources, confidences, where = [], [], [], [], {}
    under = None if under is None else Sdf.Path(str(under))
    for prim in Usd.PrimRange.Stage(stage, Usd.TraverseInstanceProxies()):
        if not is_marker(prim) or (under is not None and not prim.GetPath().HasPrefix(under)):
            continue
        attr = prim.GetAttribute(JOINT_ATTR)
        name = (attr.Get() if attr else None) or prim.GetName()
        source, confidence = _authored(prim, SOURCE_ATTR, USER), _authored(prim, CONFIDENCE_ATTR, 1.0)
        if source not in (USER, AUTO) or not 0.0 <= float(confidence) <= 1.0:
            raise BadInputError(f"marker <{prim.GetPath()}>: kinskel:source must be "
                                f"{USER!r} or {AUTO!r} and kinskel:confidence in [0, 1], got "
                                f"{source!r} and {confidence!r}")
        sources.append(source)
        confidences.append(float(confidence))
        if name in where:
            several = where[name].GetParentPath() != prim.GetPath().GetParentPath()
            raise BadInputError(f"markers <{where[name]}> and <{prim.GetPath()}> both mark joint "
                                f"{name!r}" + ("; the markers of several characters? name the "
                                               "body to rig with --mesh" if several else ""))
        where[name] = prim.GetPath()
        names.append(name)
        if prim.IsA(UsdGeom.Xformable):
            time, samples = transform_sampled_at(prim)
            if samples > 1 and said:
                warnings.warn(f"marker <{prim.GetPath()}>: its transform has {samples} time "
                              f"samples and no default; read at time {time.GetValue():g}")
            positions.append(world_matrix(prim, time)[:3, 3])
        else:
            raise BadInputError(f"marker <{prim.GetPath()}> is not an Xformable prim")
    return Markers(tuple(names), np.array(positions).reshape(-1, 3), tuple(sources),
                   np.array(confidences))


def _authored(prim, name, default):
    attr = prim.GetAttribute(name)
    return attr.Get() if attr and attr.HasAuthoredValue() else default


def find_skeleton(stage, path=None):
    """The Skeleton at ``path``, or the stage's only Skeleton."""
    from pxr import UsdSkel

    where = stage_name(stage)
    if path:
        prim = stage.GetPrimAtPath(Sdf.Path(str(path)))
        if not prim or not prim.IsA(UsdSkel.Skeleton):
            raise BadInputError(f"{where}: <{path}> is not a Skeleton prim")
        return prim
    found = [p for p in stage.Traverse() if p.IsA(UsdSkel.Skeleton)]
    if not found:
        raise BadInputError(f"{where}: the stage has no Skeleton (rig it first: kinskel rig)")
    if len(found) > 1:
        raise BadInputError(f"{where}: {len(found)} skeletons; name one with --skeleton")
    return found[0]


def read_skeleton(prim):
    """A Skeleton prim as :class:`~kinskel_usd.model.Skeleton` (bind transforms in the
    skeleton's space, leaf names)."""
    from pxr import UsdSkel

    from ..model import Skeleton

    skel = UsdSkel.Skeleton(prim)
    joints = list(skel.GetJointsAttr().Get() or [])
    binds = skel.GetBindTransformsAttr().Get()
    if not joints or binds is None or len(binds) != len(joints):
        raise BadInputError(f"skeleton <{prim.GetPath()}> has no joints or no bindTransforms for each")
    topology = UsdSkel.Topology(joints)
    ok, why = topology.Validate()
    if not ok:
        raise BadInputError(f"skeleton <{prim.GetPath()}>: {why}")
    parents = np.array([topology.GetParent(j) for j in range(len(joints))], dtype=np.int64)
    names = tuple(j.split("/")[-1] for j in joints)
    return Skeleton(names, parents, np.array([matrix_from_usd(m) for m in binds]))


def markers_of(stage, root, *, said=True):
    """The markers under ``root`` (one character's, in a scene of several), or every marker
    on the stage where none lies under it (markers kept beside the character)."""
    under = read_markers(stage, said=said, under=root)
    return under if len(under) else read_markers(stage, said=said)


def skeleton_or_markers(stage, under=None):
    """``(names, parents, world positions, skeleton prim or None)``: the first Skeleton's
    joints at bind time, or else the stage's markers (with no parents); with ``under`` (a
    prim path), only those under it (one character's of a scene: its markers as
    :func:`markers_of` takes them)."""
    from pxr import UsdSkel

    root = Sdf.Path("/") if under is None else Sdf.Path(str(under))
    skeletons = [p for p in stage.Traverse()
                 if p.IsA(UsdSkel.Skeleton) and p.GetPath().HasPrefix(root)]
    if skeletons:
        rig = read_skeleton(skeletons[0])  # its bind transforms are in its own space
        to_world = world_matrix(skeletons[0])
        positions = rig.positions @ to_world[:3, :3].T + to_world[:3, 3]
        return list(rig.names), rig.parents, positions, skeletons[0]
    found = read_markers(stage) if under is None else markers_of(stage, root)
    return list(found.names), -np.ones(len(found), dtype=np.int64), found.positions, None
