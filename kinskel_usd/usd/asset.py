"""Building a USD asset from mesh-file data: meshes, stage metadata and marker prims."""
from __future__ import annotations

import numpy as np
from pxr import Gf, Sdf, UsdGeom, Vt

from ..naming import unique_identifiers, valid_identifier
from .schema import CONFIDENCE_ATTR, JOINT_ATTR, MARKER_API, SOURCE_ATTR

MARKERS_SCOPE = "Markers"


def define_mesh(stage, path, part):
    """Author a ``Mesh`` prim from a :class:`~kinskel_usd.mesh_files.MeshPart`."""
    mesh = UsdGeom.Mesh.Define(stage, path)
    polygons = part.mesh
    mesh.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(polygons.points.astype(np.float32)))
    mesh.CreateFaceVertexCountsAttr(Vt.IntArray.FromNumpy(polygons.face_counts.astype(np.int32)))
    mesh.CreateFaceVertexIndicesAttr(Vt.IntArray.FromNumpy(polygons.face_indices.astype(np.int32)))
    mesh.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.none)
    mesh.CreateOrientationAttr(UsdGeom.Tokens.rightHanded)
    lo, hi = polygons.points.min(axis=0), polygons.points.max(axis=0)
    mesh.CreateExtentAttr(Vt.Vec3fArray([Gf.Vec3f(*lo.tolist()), Gf.Vec3f(*hi.tolist())]))
    api = UsdGeom.PrimvarsAPI(mesh)
    if part.uvs is not None:
        interpolation = UsdGeom.Tokens.faceVarying if part.uvs.indices is not None else UsdGeom.Tokens.vertex
        st = api.CreatePrimvar("st", Sdf.ValueTypeNames.TexCoord2fArray, interpolation)
        st.Set(Vt.Vec2fArray.FromNumpy(part.uvs.values.astype(np.float32)))
        if part.uvs.indices is not None:
            st.SetIndices(Vt.IntArray.FromNumpy(part.uvs.indices.astype(np.int32)))
    if part.normals is not None:
        if part.normals.indices is not None:
            normals = api.CreatePrimvar("normals", Sdf.ValueTypeNames.Normal3fArray,
                                        UsdGeom.Tokens.faceVarying)
            normals.Set(Vt.Vec3fArray.FromNumpy(part.normals.values.astype(np.float32)))
            normals.SetIndices(Vt.IntArray.FromNumpy(part.normals.indices.astype(np.int32)))
        else:
            mesh.CreateNormalsAttr(Vt.Vec3fArray.FromNumpy(part.normals.values.astype(np.float32)))
            mesh.SetNormalsInterpolation(UsdGeom.Tokens.vertex)
    return mesh


def define_markers(stage, parent, markers):
    """Author one Xform locator prim per marker under ``parent``/Markers.

    Each prim gets ``KinskelJointMarkerAPI``, explicit ``kinskel:joint``, ``kinskel:source``
    and ``kinskel:confidence`` values (so a reader without the plugin still finds them) and a
    translate op at the marker. Prims already in the scope keep their names; new ones get
    names of their own.
    """
    scope = UsdGeom.Scope.Define(stage, Sdf.Path(parent).AppendChild(MARKERS_SCOPE))
    taken = [child.GetName() for child in scope.GetPrim().GetChildren()]
    names = unique_identifiers(taken + list(markers.names))[len(taken):]
    for prim_name, name, position, source, confidence in zip(
            names, markers.names, markers.positions, markers.sources, markers.confidence):
        xform = UsdGeom.Xform.Define(stage, scope.GetPath().AppendChild(prim_name))
        xform.AddTranslateOp(UsdGeom.XformOp.PrecisionDouble).Set(Gf.Vec3d(*position.tolist()))
        prim = xform.GetPrim()
        prim.AddAppliedSchema(MARKER_API)
        prim.CreateAttribute(JOINT_ATTR, Sdf.ValueTypeNames.String).Set(name)
        prim.CreateAttribute(SOURCE_ATTR, Sdf.ValueTypeNames.Token).Set(source)
        prim.CreateAttribute(CONFIDENCE_ATTR, Sdf.ValueTypeNames.Float).Set(float(confidence))
    return scope


def build_asset(stage, root_name, parts, markers, *, up_axis, meters_per_unit):
    """Fill an empty stage with a mesh asset: ``/<root>`` (defaultPrim) holding one Mesh per
    part and, if any, the markers.

    Returns
    -------
    list of Sdf.Path
        The mesh prims authored.
    """
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z if up_axis.upper() == "Z" else UsdGeom.Tokens.y)
    UsdGeom.SetStageMetersPerUnit(stage, float(meters_per_unit))
    root = UsdGeom.Xform.Define(stage, Sdf.Path("/" + valid_identifier(root_name)))
    stage.SetDefaultPrim(root.GetPrim())
    names = ["Body"] if len(parts) == 1 else unique_identifiers([p.name for p in parts])
    paths = []
    for name, part in zip(names, parts):
        paths.append(define_mesh(stage, root.GetPath().AppendChild(name), part).GetPath())
    if markers is not None and len(markers):
        define_markers(stage, root.GetPath(), markers)
    return paths


def move_markers(stage, markers, parent):
    """Put the stage's marker prims at these world positions (``{joint: [x, y, z]}``),
    authoring new ones under ``parent``/Markers for joints that have none."""
    from .query import world_matrix
    from .schema import is_marker

    wanted = {str(k): np.asarray(v, dtype=np.float64) for k, v in markers.items()}
    for prim in stage.Traverse():
        if not is_marker(prim):
            continue
        name = prim.GetAttribute(JOINT_ATTR).Get() or prim.GetName()
        if name not in wanted:
            continue
        parent_prim = prim.GetParent()
        to_parent = (np.eye(4) if parent_prim.IsPseudoRoot()
                     else np.linalg.inv(world_matrix(parent_prim)))
        local = (to_parent @ np.append(wanted.pop(name), 1.0))[:3]
        xform = UsdGeom.Xformable(prim)
        xform.ClearXformOpOrder()
        xform.AddTranslateOp(UsdGeom.XformOp.PrecisionDouble).Set(Gf.Vec3d(*local.tolist()))
    if wanted:
        from ..model import Markers

        define_markers(stage, parent, Markers(tuple(wanted), np.array(list(wanted.values()))))
