"""Reading glTF 2.0 files (.gltf with its buffers, .glb) as the file shows its meshes.

Every mesh node of the file's scene becomes one part per primitive, at its world
transform, with its default morph-target weights applied; a skinned mesh is posed by its
joints instead (the glTF 2.0 specification, section 3.7.3: the skinned mesh node's own
transform is ignored), each point at ``sum_k w_k G_k B_k p`` with ``G_k`` joint k's world
matrix in the file's node pose and ``B_k`` its inverse bind matrix. That is how viewers
show the file; reading a skinned part at its node's transform instead (as trimesh does)
put RobotExpressive's hands 1.8 units to either side of its wrists.

UVs are flipped to USD's convention (``v -> 1 - v``), normals are kept where the file has
them, coordinates are never rescaled. Compressed geometry (Draco, meshopt) is refused.
"""
from __future__ import annotations

import base64
import json
import struct
from pathlib import Path
from urllib.parse import unquote

import numpy as np

from .errors import BadInputError
from .model import PolygonMesh

COMPONENT_TYPES = {5120: np.int8, 5121: np.uint8, 5122: np.int16, 5123: np.uint16,
                   5125: np.uint32, 5126: np.float32}
WIDTHS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}
#: Extensions whose geometry cannot be read without their decoder.
COMPRESSION = {"KHR_draco_mesh_compression": "Draco", "EXT_meshopt_compression": "meshopt",
               "KHR_meshopt_compression": "meshopt"}
_GLB_MAGIC, _JSON_CHUNK, _BIN_CHUNK = 0x46546C67, 0x4E4F534A, 0x004E4942


class _Document:
    """A glTF file's JSON and its buffers, and its accessors read as arrays."""

    def __init__(self, path):
        self.path = path
        data = path.read_bytes()
        binary = None
        if len(data) >= 12 and struct.unpack_from("<I", data)[0] == _GLB_MAGIC:
            text, binary = self._glb_chunks(data)
        else:
            text = data
        try:
            self.json = json.loads(text)
        except (UnicodeDecodeError, json.JSONDecodeError) as error:
            raise self.error(f"not glTF JSON ({error})") from None
        self.buffers = [self._buffer(b, binary) for b in self.json.get("buffers", [])]

    def error(self, message):
        return BadInputError(f"{self.path}: {message}")

    def _glb_chunks(self, data):
        text = binary = None
        offset = 12
        while offset + 8 <= len(data):
            length, kind = struct.unpack_from("<II", data, offset)
            chunk = data[offset + 8:offset + 8 + length]
            if len(chunk) < length:
                raise self.error("GLB chunk runs past the end of the file")
            if kind == _JSON_CHUNK and text is None:
                text = chunk
            elif kind == _BIN_CHUNK and binary is None:
                binary = chunk
            offset += 8 + length
        if text is None:
            raise self.error("GLB file has no JSON chunk")
        return text, binary

    def _buffer(self, buffer, binary):
        uri = buffer.get("uri")
        if uri is None:
            if binary is None:
                raise self.error("a buffer without a URI, and no GLB binary chunk")
            return binary
        if uri.startswith("data:"):
            try:
                return base64.b64decode(uri.split(",", 1)[1])
            except (IndexError, ValueError):
                raise self.error("a data URI buffer that is not base64") from None
        where = self.path.parent / unquote(uri)
        try:
            return where.read_bytes()
        except OSError as error:
            raise self.error(f"cannot read its buffer {where} ({error.strerror})") from None

    def accessor(self, index):
        """Accessor ``index`` as a ``(count, width)`` array: floats for float or normalised
        components, integers otherwise (sparse substitutions applied)."""
        try:
            accessor = self.json["accessors"][index]
            dtype = np.dtype(COMPONENT_TYPES[accessor["componentType"]])
            width, count = WIDTHS[accessor["type"]], int(accessor["count"])
        except (KeyError, IndexError, TypeError):
            raise self.error(f"accessor {index} is missing or of a kind kinskel does not read") from None
        if "bufferView" in accessor:
            values = self._view(accessor["bufferView"], accessor.get("byteOffset", 0), dtype,
                                count, width)
        else:
            values = np.zeros((count, width), dtype)
        sparse = accessor.get("sparse")
        if sparse:
            values = values.copy()
            at = self._view(sparse["indices"]["bufferView"], sparse["indices"].get("byteOffset", 0),
                            np.dtype(COMPONENT_TYPES[sparse["indices"]["componentType"]]),
                            sparse["count"], 1)[:, 0]
            values[at] = self._view(sparse["values"]["bufferView"],
                                    sparse["values"].get("byteOffset", 0), dtype, sparse["count"], width)
        if accessor.get("normalized") and dtype.kind in "iu":
            limit = float(np.iinfo(dtype).max)
            return np.maximum(values / limit, -1.0)
        return values.astype(np.float64) if dtype.kind == "f" else values.astype(np.int64)

    def _view(self, index, offset, dtype, count, width):
        try:
            view = self.json["bufferViews"][index]
            buffer = self.buffers[view["buffer"]]
        except (KeyError, IndexError, TypeError):
            raise self.error(f"buffer view {index} is missing") from None
        element = dtype.itemsize * width
        stride = view.get("byteStride") or element
        start = view.get("byteOffset", 0) + offset
        if count and start + (count - 1) * stride + element > min(len(buffer), view.get(
                "byteOffset", 0) + view["byteLength"]):
            raise self.error(f"buffer view {index} is shorter than its accessor")
        return np.ndarray((count, width), dtype, buffer=buffer, offset=start,
                          strides=(stride, dtype.itemsize))


def read_gltf(path):
    """The mesh parts of a glTF or GLB file: one per primitive of every mesh node of its
    scene, as ``(name, PolygonMesh in world space, per-point UVs or None, per-point normals
    or None)``.

    Raises
    ------
    BadInputError
        Naming the file: not glTF 2.0, compressed, malformed, or no mesh with faces.
    """
    path = Path(path)
    try:
        return _parts(_Document(path), path)
    except BadInputError:
        raise
    except OSError as error:
        raise BadInputError(f"{path}: cannot read ({error.strerror})") from None
    except (KeyError, IndexError, TypeError, ValueError, AttributeError, np.linalg.LinAlgError) as error:
        raise BadInputError(f"{path}: malformed glTF ({type(error).__name__}: {error})") from None


def _parts(document, path):
    gltf = document.json
    version = str(gltf.get("asset", {}).get("version", "")) if isinstance(gltf, dict) else ""
    if not version.startswith("2"):
        raise document.error(f"glTF version {version or '(none)'}: kinskel reads glTF 2.0; "
                             "convert the file to 2.0")
    for name, kind in COMPRESSION.items():
        if name in gltf.get("extensionsRequired", []) + gltf.get("extensionsUsed", []):
            raise document.error(f"its meshes are compressed with {kind} ({name}), which kinskel "
                                 "does not read; export the file without compression")
    world = _world_matrices(document)
    parts = []
    for node_index, matrix in world.items():
        node = gltf["nodes"][node_index]
        if "mesh" not in node:
            continue
        mesh = gltf["meshes"][node["mesh"]]
        joints = _joint_matrices(document, node["skin"], world) if "skin" in node else None
        name = node.get("name") or mesh.get("name") or f"mesh{node['mesh']}"
        primitives = mesh.get("primitives", [])
        for k, primitive in enumerate(primitives):
            attributes = primitive.get("attributes", {})
            if "POSITION" not in attributes or primitive.get("mode", 4) not in (4, 5, 6):
                continue
            points = document.accessor(attributes["POSITION"])
            normals = (document.accessor(attributes["NORMAL"]) if "NORMAL" in attributes else None)
            points, normals = _morphed(document, primitive, node.get("weights", mesh.get("weights")),
                                       points, normals)
            triangles = _triangles(document, primitive, len(points))
            if len(triangles) == 0:
                continue
            if joints is None:
                points, normals = _moved(matrix, points, normals)
                if np.linalg.det(matrix[:3, :3]) < 0:
                    triangles = triangles[:, ::-1]
            else:
                points, normals = _skinned(document, attributes, joints, matrix, points, normals)
            part_name = name if len(primitives) == 1 else f"{name}_{k + 1}"
            uvs = None
            if "TEXCOORD_0" in attributes:
                uv = document.accessor(attributes["TEXCOORD_0"])[:, :2].copy()
                uv[:, 1] = 1.0 - uv[:, 1]
                uvs = uv
            parts.append((part_name, PolygonMesh(points, np.full(len(triangles), 3),
                                                 triangles.ravel(), name=f"{path}:{part_name}"),
                          uvs, normals))
    if not parts:
        raise document.error("no mesh with faces in the file")
    return parts


def _local_matrix(node):
    if "matrix" in node:
        return np.array(node["matrix"], float).reshape(4, 4).T  # stored column by column
    x, y, z, w = node.get("rotation", (0.0, 0.0, 0.0, 1.0))
    rotation = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                         [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                         [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    matrix = np.eye(4)
    matrix[:3, :3] = rotation * np.asarray(node.get("scale", (1.0, 1.0, 1.0)), float)
    matrix[:3, 3] = node.get("translation", (0.0, 0.0, 0.0))
    return matrix


def _world_matrices(document):
    """``{node index: world matrix}`` for every node of the file's scene (or, with no
    scenes, of every node no other holds)."""
    gltf = document.json
    nodes = gltf.get("nodes", [])
    scenes = gltf.get("scenes")
    if scenes:
        roots = scenes[gltf.get("scene", 0)].get("nodes", [])
    else:
        held = {c for node in nodes for c in node.get("children", [])}
        roots = [i for i in range(len(nodes)) if i not in held]
    world, stack = {}, [(i, np.eye(4)) for i in reversed(roots)]  # in the file's order
    while stack:
        index, parent = stack.pop()
        if index in world:
            raise document.error(f"node {index} is reached twice in its scene (a cycle or a "
                                 "node with two parents)")
        world[index] = parent @ _local_matrix(nodes[index])
        stack.extend((child, world[index]) for child in reversed(nodes[index].get("children", [])))
    return world


def _joint_matrices(document, skin_index, world):
    """``(j, 4, 4)``: each joint's world matrix times its inverse bind matrix."""
    skin = document.json["skins"][skin_index]
    joints = skin["joints"]
    missing = [j for j in joints if j not in world]
    if missing:
        raise document.error(f"skin {skin_index} has joint nodes outside the scene: {missing[:5]}")
    inverse_bind = (document.accessor(skin["inverseBindMatrices"]).reshape(-1, 4, 4).transpose(0, 2, 1)
                    if "inverseBindMatrices" in skin else np.tile(np.eye(4), (len(joints), 1, 1)))
    return np.array([world[j] for j in joints]) @ inverse_bind[:len(joints)]


def _morphed(document, primitive, weights, points, normals):
    """Points and normals with the default morph-target weights applied."""
    for target, weight in zip(primitive.get("targets", []), weights or []):
        if weight:
            if "POSITION" in target:
                points = points + weight * document.accessor(target["POSITION"])
            if normals is not None and "NORMAL" in target:
                normals = normals + weight * document.accessor(target["NORMAL"])
    return points, normals


def _triangles(document, primitive, count):
    """``(t, 3)`` corners of a triangle list (as authored), strip or fan (the strip's and
    fan's degenerate triangles, which join or restart them, left out)."""
    corners = (document.accessor(primitive["indices"])[:, 0] if "indices" in primitive
               else np.arange(count))
    if len(corners) and (corners.min() < 0 or corners.max() >= count):
        raise document.error(f"a primitive's indices go beyond its {count} points")
    mode = primitive.get("mode", 4)
    if mode == 4:
        return corners[:len(corners) // 3 * 3].reshape(-1, 3).astype(np.int64)
    if mode == 5:  # strip: every other triangle turned back to keep the winding
        k = np.arange(max(len(corners) - 2, 0))
        triangles = np.column_stack([corners[k], corners[k + 1 + k % 2], corners[k + 2 - k % 2]])
    else:  # fan
        k = np.arange(1, max(len(corners) - 1, 1))
        triangles = np.column_stack([np.full(len(k), corners[0]), corners[k], corners[k + 1]])
    keep = ((triangles[:, 0] != triangles[:, 1]) & (triangles[:, 1] != triangles[:, 2])
            & (triangles[:, 0] != triangles[:, 2]))
    return triangles[keep].astype(np.int64)


def _moved(matrix, points, normals):
    points = points @ matrix[:3, :3].T + matrix[:3, 3]
    if normals is not None:
        normals = _unit(normals @ np.linalg.inv(matrix[:3, :3]))
    return points, normals


def _skinned(document, attributes, joints, matrix, points, normals):
    """Points (and normals) posed by the skin: each point by the blend of its joints'
    matrices; a point with no weight by the node's own matrix."""
    blend = np.zeros((len(points), 4, 4))
    for n in range(len([a for a in attributes if a.startswith("JOINTS_")])):
        if f"WEIGHTS_{n}" not in attributes:
            continue
        index = document.accessor(attributes[f"JOINTS_{n}"])
        weight = document.accessor(attributes[f"WEIGHTS_{n}"])
        if index.shape != weight.shape or len(index) != len(points):
            raise document.error(f"JOINTS_{n} and WEIGHTS_{n} do not match its points")
        if index.max(initial=0) >= len(joints):
            raise document.error(f"JOINTS_{n} names joint {index.max()} of a skin of {len(joints)}")
        for k in range(index.shape[1]):
            blend += weight[:, k, None, None] * joints[index[:, k]]
    total = blend[:, 3, 3]
    blend[total <= 1e-9] = matrix
    blend /= np.where(total > 1e-9, total, 1.0)[:, None, None]
    posed = np.einsum("nij,nj->ni", blend[:, :3, :3], points) + blend[:, :3, 3]
    if normals is not None:
        normals = _unit(np.linalg.solve(blend[:, :3, :3].transpose(0, 2, 1), normals[..., None])[..., 0])
    return posed, normals


def _unit(vectors):
    return vectors / np.maximum(np.linalg.norm(vectors, axis=1, keepdims=True), 1e-300)
