"""Reading mesh files (OBJ, PLY, OFF, STL, glTF/GLB) into plain polygon data.

OBJ and OFF are read here, keeping their polygons (and OBJ's UVs and normals) as
authored; glTF and GLB in :mod:`kinskel_usd.gltf_file`, which poses skinned meshes by their
joints. PLY and STL go through trimesh; PLY polygons are taken back from the file's own
face list, UVs and normals are kept where the file has them. Coordinates are never
rescaled.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import BadInputError
from .model import PolygonMesh

#: Suffixes trimesh reads (beside .obj and .off, read here, and glTF's).
TRIMESH_SUFFIXES = (".ply", ".stl")
GLTF_SUFFIXES = (".glb", ".gltf")
#: Every mesh file kinskel reads.
MESH_SUFFIXES = (".obj", ".off") + TRIMESH_SUFFIXES + GLTF_SUFFIXES


@dataclass(frozen=True)
class FacePrimvar:
    """A face-varying or vertex primvar: ``values`` ``(m, d)`` and, for face-varying,
    one index into them per face corner (``indices``, or None when ``values`` are per point)."""

    values: np.ndarray
    indices: np.ndarray | None = None


@dataclass(frozen=True)
class MeshPart:
    """One mesh of a file: its polygons and optional UVs and normals."""

    name: str
    mesh: PolygonMesh
    uvs: FacePrimvar | None = None
    normals: FacePrimvar | None = None


def read_mesh_file(path):
    """Read a mesh file.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    list of MeshPart
        One part per object of an OBJ file (its ``o`` lines; one part without them), one per
        primitive of each mesh node for glTF.

    Raises
    ------
    BadInputError
        If the file is missing, unreadable or holds no faces.
    """
    path = Path(path)
    if not path.is_file():
        raise BadInputError(f"{path}: no such file")
    suffix = path.suffix.lower()
    if suffix == ".obj":
        return _read_obj(path)
    if suffix == ".off":
        return [_read_off(path)]
    if suffix in GLTF_SUFFIXES:
        from .gltf_file import read_gltf

        return [MeshPart(name, mesh, None if uvs is None else FacePrimvar(uvs),
                         None if normals is None else FacePrimvar(normals))
                for name, mesh, uvs, normals in read_gltf(path)]
    if suffix in TRIMESH_SUFFIXES:
        return _read_with_trimesh(path)
    raise BadInputError(f"{path}: unknown mesh format {suffix!r} (expected .obj, .off, "
                        + ", ".join(MESH_SUFFIXES[2:]) + ")" + export_hint(suffix))


#: Formats kinskel does not read that their programs export as one it does.
FOREIGN = {".fbx": "FBX", ".dae": "Collada", ".abc": "Alembic", ".blend": "a .blend file",
           ".ma": "a Maya scene", ".mb": "a Maya scene", ".max": "a 3ds Max scene",
           ".c4d": "a Cinema 4D scene", ".ztl": "a ZBrush tool"}


def export_hint(suffix):
    """``"; export FBX as glTF, OBJ or USD from its program"`` for a format in
    :data:`FOREIGN`, else ``""``."""
    foreign = FOREIGN.get(str(suffix).lower())
    return f"; export {foreign} as glTF, OBJ or USD from its program" if foreign else ""


def _obj_index(token, count, path, line):
    index = int(token)
    index = index - 1 if index > 0 else count + index
    if not 0 <= index < count:
        raise BadInputError(f"{path}:{line}: index {token} is outside 1..{count}")
    return index


def _read_obj(path):
    points, uvs, normals = [], [], []
    counts, corners, uv_corners, normal_corners = [], [], [], []
    objects = []  # (name, first face) where each ``o`` line starts one
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except OSError as error:
        raise BadInputError(f"{path}: cannot read ({error.strerror})") from None
    for number, raw in _obj_statements(text):
        parts = raw.split("#", 1)[0].split()
        if not parts:
            continue
        key = parts[0]
        try:
            if key == "v":
                points.append([float(x) for x in parts[1:4]])
            elif key == "vt":
                uvs.append([float(x) for x in parts[1:3]])
            elif key == "vn":
                normals.append([float(x) for x in parts[1:4]])
            elif key == "o":
                objects.append((" ".join(parts[1:]) or f"object{len(objects)}", len(counts)))
            elif key == "f":
                face = [c.split("/") for c in parts[1:]]
                if len(face) < 3:
                    raise BadInputError(f"{path}:{number}: a face with fewer than 3 corners")
                counts.append(len(face))
                for corner in face:
                    corners.append(_obj_index(corner[0], len(points), path, number))
                    uv_corners.append(_obj_index(corner[1], len(uvs), path, number)
                                      if len(corner) > 1 and corner[1] else -1)
                    normal_corners.append(_obj_index(corner[2], len(normals), path, number)
                                          if len(corner) > 2 and corner[2] else -1)
        except BadInputError:
            raise
        except (ValueError, IndexError):
            raise BadInputError(f"{path}:{number}: cannot read {raw.strip()[:60]!r}") from None
    if not counts:
        raise BadInputError(f"{path}: no faces")
    arrays = (np.array(points, float), np.array(uvs, float), np.array(normals, float),
              np.array(counts), np.array(corners), np.array(uv_corners), np.array(normal_corners))
    spans = [(name, first) for name, first in objects if first < len(counts)]
    if len(spans) <= 1:  # no objects, or one: the whole file, named after it
        return [_obj_part(path, path.stem, arrays, 0, len(counts), whole=True)]
    spans = ([(path.stem, 0)] if spans[0][1] > 0 else []) + spans  # faces before the first o
    ends = [first for _, first in spans[1:]] + [len(counts)]
    return [_obj_part(path, name, arrays, first, end)
            for (name, first), end in zip(spans, ends) if end > first]


def _obj_statements(text):
    """``(line number, statement)``: a line ending in a backslash goes on on the next one."""
    pending, start = "", 0
    for number, line in enumerate(text.splitlines(), start=1):
        if not pending:
            start = number
        if line.endswith("\\"):
            pending += line[:-1] + " "
            continue
        yield start, pending + line
        pending = ""
    if pending:
        yield start, pending


def _obj_part(path, name, arrays, first, end, whole=False):
    """The faces ``first:end`` of an OBJ file as a part with the points, UVs and normals
    they use (all of them for the ``whole`` file, as it was authored)."""
    points, uvs, normals, counts, corners, uv_corners, normal_corners = arrays
    starts = np.concatenate([[0], np.cumsum(counts)])
    span = slice(starts[first], starts[end])
    counts, corners = counts[first:end], corners[span]
    uv_corners, normal_corners = uv_corners[span], normal_corners[span]
    if not whole:
        used, corners = np.unique(corners, return_inverse=True)
        points = points[used]
    mesh = PolygonMesh(points, counts, corners.ravel(), name=f"{path}:{name}" if not whole else str(path))
    return MeshPart(name, mesh, _obj_primvar(uvs, uv_corners, whole),
                    _obj_primvar(normals, normal_corners, whole))


def _obj_primvar(values, corners, whole):
    """A face-varying primvar from an OBJ's values and the part's corners into them; None
    when some corner has none."""
    if not len(values) or not (corners >= 0).all():
        return None
    if whole:
        return FacePrimvar(values, corners)
    used, local = np.unique(corners, return_inverse=True)
    return FacePrimvar(values[used], local.ravel())


def _read_off(path):
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except OSError as error:
        raise BadInputError(f"{path}: cannot read ({error.strerror})") from None
    lines = [line.split("#")[0].split() for line in text.splitlines()]
    lines = [line for line in lines if line]
    if not lines or not lines[0][0].endswith("OFF"):
        raise BadInputError(f"{path}: not an OFF file (no OFF header)")
    if lines[0][0] != "OFF":
        return _read_with_trimesh(path)[0]  # COFF, NOFF ...: trimesh knows the variants
    header = lines[0][1:] if len(lines[0]) > 1 else lines[1]
    body = lines[1:] if len(lines[0]) > 1 else lines[2:]
    try:
        n_points, n_faces = int(header[0]), int(header[1])
        points = np.array([line[:3] for line in body[:n_points]], dtype=float).reshape(n_points, 3)
        counts, corners = [], []
        for line in body[n_points:n_points + n_faces]:  # "k i1 .. ik [colour]", one per line
            k = int(line[0])
            corners.extend(int(i) for i in line[1:1 + k])
            counts.append(k)
    except (ValueError, IndexError):
        raise BadInputError(f"{path}: truncated or malformed OFF data") from None
    if len(counts) < n_faces or not counts:
        raise BadInputError(f"{path}: {len(counts)} of {n_faces} faces present")
    return MeshPart(path.stem, PolygonMesh(points, np.array(counts), np.array(corners),
                                           name=str(path)))


def _ply_polygons(geometry, point_count):
    """The PLY file's own faces (trimesh triangulates them), or None."""
    raw = geometry.metadata.get("_ply_raw", {}).get("face", {}).get("data", {})
    faces = raw.get("vertex_indices") if hasattr(raw, "get") else None
    if faces is None:
        return None
    if isinstance(faces, np.ndarray) and faces.dtype != object and faces.ndim == 2:
        counts, corners = np.full(len(faces), faces.shape[1]), faces.ravel()
    else:
        rows = [np.asarray(f).ravel() for f in faces]
        counts = np.array([len(r) for r in rows])
        corners = np.concatenate(rows) if rows else np.zeros(0)
    corners = np.asarray(corners, dtype=np.int64)
    if len(counts) == 0 or (counts < 3).any() or corners.min() < 0 or corners.max() >= point_count:
        return None
    return counts, corners


def _read_with_trimesh(path):
    import trimesh

    try:
        scene = trimesh.load(str(path), force="scene", process=False)
    except Exception as error:  # trimesh raises many kinds; all mean "cannot read"
        raise BadInputError(f"{path}: cannot read as a mesh ({type(error).__name__}: {error})") from None
    parts = []
    for node in scene.graph.nodes_geometry:
        matrix, geometry_name = scene.graph[node]
        geometry = scene.geometry[geometry_name]
        if not isinstance(geometry, trimesh.Trimesh) or len(geometry.faces) == 0:
            continue
        matrix = np.asarray(matrix, float)
        points = np.asarray(geometry.vertices, float) @ matrix[:3, :3].T + matrix[:3, 3]
        faces = np.asarray(geometry.faces, np.int64)
        polygons = _ply_polygons(geometry, len(points)) if path.suffix.lower() == ".ply" else None
        counts, corners = polygons if polygons else (np.full(len(faces), 3), faces.ravel())
        mesh = PolygonMesh(points, counts, corners, name=f"{path}:{node}")
        uv = getattr(geometry.visual, "uv", None)
        uvs = FacePrimvar(np.asarray(uv, float)) if uv is not None and len(uv) == len(points) else None
        normals = None
        if "vertex_normals" in geometry._cache.cache:  # only normals the file had
            n = np.asarray(geometry.vertex_normals, float) @ np.linalg.inv(matrix[:3, :3])
            n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)
            normals = FacePrimvar(n)
        parts.append(MeshPart(str(node), mesh, uvs, normals))
    if not parts:
        raise BadInputError(f"{path}: no mesh with faces in the file")
    return parts
