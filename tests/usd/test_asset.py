"""kinskel import for every format it promises, and asset-level inputs."""

import numpy as np
import pytest
import trimesh
from pxr import Usd, UsdGeom

import kinskel_usd
from kinskel_usd.errors import BadInputError
from kinskel_usd.mesh_files import read_mesh_file
from realdata import MESHES, need_data

OBJ = """# a unit cube made of quads, with UVs and normals
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 0 0 1
v 1 0 1
v 1 1 1
v 0 1 1
vt 0 0
vt 1 0
vt 1 1
vt 0 1
vn 0 0 -1
vn 0 0 1
vn 0 -1 0
vn 1 0 0
vn 0 1 0
vn -1 0 0
f 1/1/1 4/4/1 3/3/1 2/2/1
f 5/1/2 6/2/2 7/3/2 8/4/2
f 1/1/3 2/2/3 6/3/3 5/4/3
f 2/1/4 3/2/4 7/3/4 6/4/4
f 3/1/5 4/2/5 8/3/5 7/4/5
f 4/1/6 1/2/6 5/3/6 8/4/6
"""


def _mesh(path):
    stage = Usd.Stage.Open(str(path))
    meshes = [UsdGeom.Mesh(p) for p in stage.Traverse() if p.IsA(UsdGeom.Mesh)]
    return stage, meshes


def test_obj_keeps_quads_uvs_and_normals(tmp_path):
    (tmp_path / "cube.obj").write_text(OBJ)
    kinskel_usd.import_mesh(tmp_path / "cube.obj", tmp_path / "cube.usda", up_axis="Z",
                            meters_per_unit=1.0, markers={"Hips": [0.5, 0.5, 0]})
    stage, (mesh,) = _mesh(tmp_path / "cube.usda")
    assert UsdGeom.GetStageUpAxis(stage) == "Z"
    assert list(mesh.GetFaceVertexCountsAttr().Get()) == [4] * 6
    st = UsdGeom.PrimvarsAPI(mesh).GetPrimvar("st")
    assert st.GetInterpolation() == "faceVarying" and len(st.GetIndices()) == 24
    normals = UsdGeom.PrimvarsAPI(mesh).GetPrimvar("normals")
    assert normals.GetInterpolation() == "faceVarying"
    assert np.allclose(normals.ComputeFlattened()[:4], [[0, 0, -1]] * 4)
    marker = stage.GetPrimAtPath("/cube/Markers/Hips")
    assert marker.GetAttribute("kinskel:joint").Get() == "Hips"


def test_obj_comments_and_continued_lines_read_as_the_plain_file(tmp_path):
    """The OBJ spec's backslash continues a line; ``#`` starts a comment anywhere on one."""
    plain = read_mesh_file(_written(tmp_path / "plain.obj", OBJ))[0].mesh
    lines = OBJ.splitlines()
    lines = [line.replace(" 0 ", " 0 \\\n  ", 1) if line.startswith("v ") else line for line in lines]
    lines = [line + "  # a corner's comment" if line.startswith("f ") else line for line in lines]
    odd = read_mesh_file(_written(tmp_path / "odd.obj", "\n".join(lines) + "\n"))[0].mesh
    assert np.array_equal(odd.points, plain.points) and len(plain.points) == 8
    assert np.array_equal(odd.face_indices, plain.face_indices)


def _written(path, text):
    path.write_text(text)
    return path


@pytest.mark.parametrize("suffix", [".ply", ".off", ".stl", ".glb"])
def test_trimesh_formats_import_without_rescaling(tmp_path, suffix):
    box = trimesh.creation.box(extents=(2.0, 4.0, 1.0))
    box.apply_translation([10, 20, 30])
    path = tmp_path / f"box{suffix}"
    box.export(path)
    kinskel_usd.import_mesh(path, tmp_path / "box.usda", meters_per_unit=0.01)
    stage, meshes = _mesh(tmp_path / "box.usda")
    points = np.concatenate([np.array(m.GetPointsAttr().Get()) for m in meshes])
    assert np.allclose(points.min(axis=0), [9, 18, 29.5]) and np.allclose(points.max(axis=0), [11, 22, 30.5])


def test_real_ply_and_glb_import(tmp_path):
    need_data()
    kinskel_usd.import_mesh(MESHES / "cesiumman/CesiumMan.rest_mesh.ply", tmp_path / "a.usda", meters_per_unit=1)
    kinskel_usd.import_mesh(MESHES / "cesiumman/CesiumMan.glb", tmp_path / "b.usda")
    stage_a, (ply,) = _mesh(tmp_path / "a.usda")
    stage_b, glb = _mesh(tmp_path / "b.usda")
    assert len(ply.GetPointsAttr().Get()) == 3273
    assert len(glb) == 1
    assert UsdGeom.PrimvarsAPI(glb[0]).GetPrimvar("st").IsDefined()
    assert len(glb[0].GetNormalsAttr().Get()) == len(glb[0].GetPointsAttr().Get())
    # glTF's unit is the metre; a PLY's is unknown (centimetres unless told)
    assert UsdGeom.GetStageMetersPerUnit(stage_b) == 1.0
    kinskel_usd.import_mesh(MESHES / "cesiumman/CesiumMan.rest_mesh.ply", tmp_path / "c.usda")
    assert UsdGeom.GetStageMetersPerUnit(Usd.Stage.Open(str(tmp_path / "c.usda"))) == 0.01


@pytest.mark.parametrize("text, message", [
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\n", "no faces"),
    ("v 0 0 0\nv 1 0 0\nf 1 2 3\n", "index 3 is outside"),
    ("v 0 zero 0\nf 1 2 3\n", "cannot read"),
])
def test_broken_obj_is_refused_with_its_line(tmp_path, text, message):
    (tmp_path / "bad.obj").write_text(text)
    with pytest.raises(BadInputError, match=message):
        kinskel_usd.import_mesh(tmp_path / "bad.obj", tmp_path / "bad.usda")
    assert not (tmp_path / "bad.usda").exists()


def test_markers_json_of_the_wrong_shape(tmp_path):
    (tmp_path / "cube.obj").write_text(OBJ)
    for content, message in (("[1, 2, 3]", "expected an object"),
                             ('{"Hips": [1, 2]}', "must be \\[x, y, z\\]"),
                             ('{"Hips": [1, 2, "a"]}', "must be \\[x, y, z\\]")):
        (tmp_path / "m.json").write_text(content)
        with pytest.raises(BadInputError, match=message):
            kinskel_usd.import_mesh(tmp_path / "cube.obj", tmp_path / "c.usda",
                                    markers=tmp_path / "m.json")


def test_a_mesh_at_the_stage_root_is_refused():
    lonely = Usd.Stage.CreateInMemory()
    mesh = UsdGeom.Mesh.Define(lonely, "/Body")
    box = trimesh.creation.box()
    mesh.CreatePointsAttr(box.vertices.tolist())
    mesh.CreateFaceVertexCountsAttr([3] * len(box.faces))
    mesh.CreateFaceVertexIndicesAttr(box.faces.ravel().tolist())
    with pytest.raises(BadInputError, match="is a root prim"):
        kinskel_usd.rig(lonely, markers={"Hips": [0, 0, 0.5], "Spine": [0, 0.4, 0.5]})


def test_obj_objects_become_meshes_of_their_own(tmp_path):
    """An OBJ with ``o`` objects (a body and its eyes, as Blender writes them): one part per
    object, with the points, UVs and normals its faces use, each corner's values as in the
    file."""
    cube = trimesh.creation.box()
    eye = trimesh.creation.box(extents=(0.1, 0.1, 0.1))
    eye.apply_translation([0, 0, 2])
    lines = []
    for o, mesh in (("Body", cube), ("Eye_L", eye)):
        start = sum(1 for line in lines if line.startswith("v "))
        lines.append(f"o {o}")
        lines += [f"v {x} {y} {z}" for x, y, z in mesh.vertices]
        lines += [f"vt {0.1 * k} {0.2 * k}" for k in range(len(mesh.vertices))]
        lines += [f"f {a + 1 + start}/{a + 1 + start} {b + 1 + start}/{b + 1 + start} "
                  f"{c + 1 + start}/{c + 1 + start}" for a, b, c in mesh.faces]
    (tmp_path / "char.obj").write_text("\n".join(lines) + "\n")
    body, eye_part = read_mesh_file(tmp_path / "char.obj")
    assert (body.name, eye_part.name) == ("Body", "Eye_L")
    assert len(body.mesh.points) == len(cube.vertices) and len(eye_part.mesh.points) == len(eye.vertices)
    assert np.allclose(eye_part.mesh.points[eye_part.mesh.face_indices], eye.vertices[eye.faces.ravel()])
    values = [0.1 * k for k in range(len(eye.vertices))]
    assert np.allclose(eye_part.uvs.values[eye_part.uvs.indices][:, 0], np.take(values, eye.faces.ravel()))
    kinskel_usd.import_mesh(tmp_path / "char.obj", tmp_path / "char.usda")
    _, meshes = _mesh(tmp_path / "char.usda")
    assert sorted(str(m.GetPath()) for m in meshes) == ["/char/Body", "/char/Eye_L"]
