"""glTF and GLB meshes read as viewers show them: nodes at their world transforms, skinned
meshes posed by their joints, strips and fans, sparse accessors and morph targets."""
import base64
import json

import numpy as np
import pytest
from scipy.spatial import cKDTree

from kinskel_usd.errors import BadInputError
from kinskel_usd.geometry.surface import triangulate
from kinskel_usd.mesh_files import read_mesh_file
from realdata import MESHES, need_data

TRIANGLE = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32)


class Gltf:
    """A glTF document built in a test: arrays go into one base64 buffer."""

    def __init__(self):
        self.blob = bytearray()
        self.json = {"asset": {"version": "2.0"}, "bufferViews": [], "accessors": [],
                     "meshes": [], "nodes": [], "scenes": [{"nodes": []}], "scene": 0}

    def accessor(self, array, kind, **extra):
        array = np.ascontiguousarray(array)
        types = {np.dtype(np.float32): 5126, np.dtype(np.uint8): 5121,
                 np.dtype(np.uint16): 5123, np.dtype(np.uint32): 5125}
        while len(self.blob) % 4:
            self.blob.append(0)
        self.json["bufferViews"].append({"buffer": 0, "byteOffset": len(self.blob),
                                         "byteLength": array.nbytes})
        self.blob += array.tobytes()
        self.json["accessors"].append({"bufferView": len(self.json["bufferViews"]) - 1,
                                       "componentType": types[array.dtype], "count": len(array),
                                       "type": kind, **extra})
        return len(self.json["accessors"]) - 1

    def mesh(self, points, indices=None, **primitive):
        primitive = {"attributes": {"POSITION": self.accessor(points, "VEC3"),
                                    **primitive.pop("attributes", {})}, **primitive}
        if indices is not None:
            primitive["indices"] = self.accessor(np.asarray(indices, np.uint16), "SCALAR")
        self.json["meshes"].append({"primitives": [primitive]})
        return len(self.json["meshes"]) - 1

    def node(self, root=True, **node):
        self.json["nodes"].append(node)
        if root:
            self.json["scenes"][0]["nodes"].append(len(self.json["nodes"]) - 1)
        return len(self.json["nodes"]) - 1

    def write(self, path):
        self.json["buffers"] = [{"byteLength": len(self.blob), "uri": "data:application/"
                                 "octet-stream;base64," + base64.b64encode(self.blob).decode()}]
        path.write_text(json.dumps(self.json))
        return path


def test_a_skinned_mesh_is_posed_by_its_joints_not_its_nodes_transform(tmp_path):
    gltf = Gltf()
    # joint 0 rests at the origin; joint 1 is moved 2 along +X in the file's pose, and its
    # inverse bind matrix takes points from where it was bound (1 along +Y) to its frame
    bind = np.eye(4, dtype=np.float32)
    bind[1, 3] = -1.0
    inverse_binds = gltf.accessor(np.stack([np.eye(4, dtype=np.float32), bind]).transpose(0, 2, 1)
                                  .reshape(2, 16), "MAT4")
    joints = [gltf.node(name="Root"), gltf.node(name="Arm", translation=[2, 0, 0])]
    gltf.json["skins"] = [{"joints": joints, "inverseBindMatrices": inverse_binds}]
    weights = np.array([[255, 0, 0, 0], [0, 255, 0, 0], [128, 127, 0, 0]], np.uint8)
    mesh = gltf.mesh(TRIANGLE + np.float32([0, 1, 0]), attributes={
        "JOINTS_0": gltf.accessor(np.array([[0, 1, 0, 0]] * 3, np.uint8), "VEC4"),
        "WEIGHTS_0": gltf.accessor(weights, "VEC4", normalized=True)})
    # the node's own transform (a scale of 100, as RobotExpressive's hands have) is ignored
    gltf.node(name="Hand", mesh=mesh, skin=0, scale=[100, 100, 100])
    (part,) = read_mesh_file(gltf.write(tmp_path / "skinned.gltf"))
    points = TRIANGLE + [0, 1, 0]
    moved = np.array([points[0], points[1] + [2, -1, 0],
                      points[2] + (127 / 255) * np.array([2, -1, 0])])
    assert np.allclose(part.mesh.points, moved, atol=1e-6)
    assert part.name == "Hand"


def test_nodes_are_placed_by_their_parents_and_a_mirror_keeps_faces_outward(tmp_path):
    gltf = Gltf()
    mesh = gltf.mesh(TRIANGLE, indices=[0, 1, 2])
    child = gltf.node(root=False, name="Mirrored", mesh=mesh, scale=[-1, 1, 1])
    gltf.node(name="Parent", translation=[0, 0, 5], rotation=[0, 0, np.sin(np.pi / 4), np.cos(np.pi / 4)],
              children=[child])
    (part,) = read_mesh_file(gltf.write(tmp_path / "nodes.gltf"))
    # mirrored in x, then turned 90 degrees about z and moved 5 along z
    assert np.allclose(part.mesh.points, [[0, 0, 5], [0, -1, 5], [-1, 0, 5]], atol=1e-6)
    p = part.mesh.points[part.mesh.face_indices]
    assert np.cross(p[1] - p[0], p[2] - p[0])[2] > 0  # as the unmirrored triangle faced


def test_strips_fans_sparse_accessors_and_default_morph_weights(tmp_path):
    gltf = Gltf()
    square = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], np.float32)
    strip = gltf.mesh(square, indices=[0, 1, 2, 3], mode=5)
    fan = gltf.mesh(square, indices=[0, 1, 3, 2], mode=6)
    base = gltf.accessor(square, "VEC3")
    gltf.json["accessors"][base]["sparse"] = {
        "count": 1, "indices": {"bufferView": gltf.json["accessors"][gltf.accessor(
            np.array([3], np.uint16), "SCALAR")]["bufferView"], "componentType": 5123},
        "values": {"bufferView": gltf.json["accessors"][gltf.accessor(
            np.array([[2, 2, 0]], np.float32), "VEC3")]["bufferView"]}}
    offset = gltf.accessor(np.tile(np.array([0, 0, 1], np.float32), (4, 1)), "VEC3")
    gltf.json["meshes"].append({"primitives": [{"attributes": {"POSITION": base},
                                                "indices": gltf.accessor(np.array([0, 1, 3], np.uint16), "SCALAR"),
                                                "targets": [{"POSITION": offset}]}],
                                "weights": [0.5]})
    for mesh in (strip, fan, 2):
        gltf.node(mesh=mesh, name=f"m{mesh}")
    parts = read_mesh_file(gltf.write(tmp_path / "kinds.gltf"))
    for part in parts[:2]:
        corners = part.mesh.points[part.mesh.face_indices.reshape(-1, 3)]
        normals = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
        assert len(corners) == 2 and (normals[:, 2] > 0).all(), part.name
    assert np.allclose(parts[2].mesh.points[3], [2, 2, 0.5])
    assert np.allclose(parts[2].mesh.points[0], [0, 0, 0.5])


def test_compressed_old_malformed_or_truncated_files_are_refused_naming_the_file(tmp_path):
    gltf = Gltf()
    gltf.node(mesh=gltf.mesh(TRIANGLE))
    path = gltf.write(tmp_path / "ok.gltf")
    document = json.loads(path.read_text())
    cases = {
        "draco.gltf": ({**document, "extensionsRequired": ["KHR_draco_mesh_compression"]},
                       "compressed with Draco"),
        "short.gltf": ({**document, "bufferViews": [{**document["bufferViews"][0], "byteLength": 8}]},
                       "shorter than its accessor"),
        "elsewhere.gltf": ({**document, "buffers": [{"byteLength": 36, "uri": "missing.bin"}]},
                           "cannot read its buffer"),
        "old.gltf": ({**document, "asset": {"version": "1.0"}}, "reads glTF 2.0"),
        "nodeless.gltf": ({**document, "scenes": [{"nodes": [7]}]}, "malformed glTF"),
    }
    for name, (content, message) in cases.items():
        (tmp_path / name).write_text(json.dumps(content))
        with pytest.raises(BadInputError, match=message) as raised:
            read_mesh_file(tmp_path / name)
        assert name in str(raised.value)


@pytest.mark.parametrize("gltf, ply", [
    ("cesiumman/CesiumMan.glb", "cesiumman/CesiumMan.rest_mesh.ply"),
    ("riggedfigure/RiggedFigure.glb", "riggedfigure/RiggedFigure.rest_mesh.ply"),
    ("quaternius/Superhero_Male_FullBody.gltf", "quaternius/Superhero_Male_FullBody.rest_mesh.ply"),
    ("robotexpressive/RobotExpressive.glb", "robotexpressive/RobotExpressive.rest_mesh.ply"),
])
def test_real_gltf_files_read_as_their_rest_meshes(gltf, ply):
    """Every shared glTF file reads as the rest mesh derived from it (rigid parts by their
    nodes, skinned ones by their joints): RobotExpressive's two skinned hands had been
    placed by their nodes' transforms, 1.8 units to either side of its wrists."""
    need_data()
    parts = read_mesh_file(MESHES / gltf)
    rest = read_mesh_file(MESHES / ply)[0].mesh

    def faces(mesh, triangles):
        corners = mesh.points[triangles]
        return corners.mean(axis=1), np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])

    centres, normals = faces(rest, triangulate(rest.face_counts, rest.face_indices)[0])
    ours = [faces(p.mesh, p.mesh.face_indices.reshape(-1, 3)) for p in parts]
    our_centres = np.concatenate([c for c, _ in ours])
    our_normals = np.concatenate([n for _, n in ours])
    size = np.ptp(rest.points, axis=0).max()
    apart, nearest = cKDTree(centres).query(our_centres)
    assert len(our_centres) == len(centres) and apart.max() < 1e-6 * size
    turned = np.linalg.norm(our_normals, axis=1) > 1e-9 * size ** 2
    assert (np.einsum("ij,ij->i", our_normals, normals[nearest])[turned] > 0).all()


def test_a_cut_off_glb_is_refused_by_import_in_one_line_and_nothing_is_written(tmp_path, capsys):
    import trimesh

    from kinskel_usd.cli.main import main

    whole = tmp_path / "box.glb"
    trimesh.creation.box().export(whole)
    cut = tmp_path / "cut.glb"
    cut.write_bytes(whole.read_bytes()[:200])
    assert main(["import", str(cut), "-o", str(tmp_path / "cut.usda")]) == 2
    error = capsys.readouterr().err.strip()
    assert len(error.splitlines()) == 1 and "cut.glb" in error and "past the end" in error
    assert not (tmp_path / "cut.usda").exists()


def test_an_unskinned_scene_reads_as_trimesh_reads_it(tmp_path):
    """Nodes with their own transforms, nested, one mesh used twice, UVs and normals: the
    same points, triangles and UVs as trimesh's reading (trimesh wrote the file)."""
    import trimesh
    from trimesh.transformations import rotation_matrix

    scene = trimesh.Scene()
    box = trimesh.creation.box(extents=(1, 2, 3))
    box.visual = trimesh.visual.TextureVisuals(uv=np.random.default_rng(1).random((len(box.vertices), 2)))
    scene.add_geometry(box, node_name="Box", transform=rotation_matrix(0.3, [1, 1, 0], [1, 2, 3]))
    scene.add_geometry(trimesh.creation.icosphere(1), node_name="Ball", parent_node_name="Box",
                       transform=trimesh.transformations.translation_matrix([0, 5, 0]))
    scene.add_geometry(box, node_name="Again", transform=trimesh.transformations.scale_matrix(2.0))
    path = tmp_path / "scene.glb"
    scene.export(path)
    ours = {p.name: p for p in read_mesh_file(path)}
    theirs = trimesh.load(path, force="scene", process=False)
    assert len(ours) == len(theirs.graph.nodes_geometry) == 3
    for node in theirs.graph.nodes_geometry:
        matrix, name = theirs.graph[node]
        geometry = theirs.geometry[name]
        points = trimesh.transform_points(geometry.vertices, matrix)
        part = ours[node]
        assert np.allclose(part.mesh.points, points, atol=1e-6), node
        assert np.array_equal(part.mesh.face_indices.reshape(-1, 3), geometry.faces), node
        if getattr(geometry.visual, "uv", None) is not None:
            assert np.allclose(part.uvs.values, geometry.visual.uv, atol=1e-6), node
