"""Questions asked of a composed stage: skinned points per mesh, posed frames."""
import numpy as np
from pxr import Usd, UsdGeom, UsdSkel

from kinskel_usd.cli.main import main


def test_posed_frames_give_the_body_even_with_another_mesh_authored_first(tmp_path):
    import trimesh

    from kinskel_usd.usd.query import posed_frames, skinned_meshes
    from kinskel_usd.usd.read import read_mesh

    assert main(["--quiet", "sample", "-o", str(tmp_path)]) == 0
    stage = Usd.Stage.Open(str(tmp_path / "humanoid.usda"))
    root = stage.GetDefaultPrim()
    eye = trimesh.creation.icosphere(subdivisions=1, radius=0.012)
    head = max(read_mesh(stage.GetPrimAtPath("/Humanoid/Body"))[0].points, key=lambda p: p[1])
    mesh = UsdGeom.Mesh.Define(stage, root.GetPath().AppendChild("Eye"))
    mesh.CreatePointsAttr((np.asarray(eye.vertices) + head - [0, 0.08, -0.05]).tolist())
    mesh.CreateFaceVertexCountsAttr([3] * len(eye.faces))
    mesh.CreateFaceVertexIndicesAttr(np.asarray(eye.faces).ravel().tolist())
    root.SetMetadata("primOrder", ["Eye"] + [c.GetName() for c in root.GetChildren()
                                              if c.GetName() != "Eye"])
    assert root.GetChildren()[0].GetName() == "Eye"
    source = tmp_path / "with_eye.usda"
    stage.GetRootLayer().Export(str(source))
    rigged = tmp_path / "rigged.usda"
    assert main(["--quiet", "rig", str(source), "-o", str(rigged), "--mesh", "/Humanoid/Body"]) == 0

    stage = Usd.Stage.Open(str(rigged))
    body = stage.GetPrimAtPath("/Humanoid/Body")
    skeleton = next(p for p in stage.Traverse() if p.IsA(UsdSkel.Skeleton))
    meshes = skinned_meshes(stage, stage.GetDefaultPrim(), Usd.TimeCode.Default())
    assert list(meshes)[0] == "/Humanoid/Eye"  # the eye comes first
    [(_, points, joints)] = posed_frames(stage, body, skeleton, 1)
    rest = read_mesh(body)[0].points
    assert points.shape == rest.shape
    assert np.abs(points - rest).max() < 1e-5  # the body in its bind pose, not the eye
    assert len(joints) == 19
