"""``kinskel markers`` and ``kinskel rig`` without markers: proposals written as marker prims,
a person's markers kept, and a one-line refusal for what is not a standing humanoid."""
import hashlib
import json

import numpy as np
import pytest
import trimesh
from pxr import Usd, UsdGeom

import kinskel_usd
from kinskel_usd.cli.main import main
from kinskel_usd.pipeline.proposal import PROPOSED_NAMES
from usdcheck import assert_valid_usdskel


@pytest.fixture(scope="module")
def bare_body(tmp_path_factory):
    """The sample humanoid with its markers removed, and its true joints."""
    folder = tmp_path_factory.mktemp("bare")
    assert main(["--quiet", "sample", "-o", str(folder)]) == 0
    stage = Usd.Stage.Open(str(folder / "humanoid.usda"))
    stage.RemovePrim("/Humanoid/Markers")
    stage.GetRootLayer().Export(str(folder / "bare.usda"))
    joints = json.loads((folder / "humanoid.joints.json").read_text())
    return folder / "bare.usda", {k: np.array(v) for k, v in joints.items()}


def _markers(path):
    stage = Usd.Stage.Open(str(path))
    found = {}
    for prim in stage.Traverse():
        if prim.HasAttribute("kinskel:joint"):
            found[prim.GetAttribute("kinskel:joint").Get()] = (
                prim.GetAttribute("kinskel:source").Get(),
                prim.GetAttribute("kinskel:confidence").Get(),
                np.array(UsdGeom.Xformable(prim).ComputeLocalToWorldTransform(0).ExtractTranslation()))
    return found


def test_markers_proposes_all_nineteen_as_auto_marker_prims(bare_body, tmp_path, capsys):
    bare, joints = bare_body
    before = hashlib.sha256(bare.read_bytes()).hexdigest()
    output, report = tmp_path / "marked.usda", tmp_path / "markers.json"
    assert main(["markers", str(bare), "-o", str(output), "--report", str(report)]) == 0
    printed = capsys.readouterr().out
    assert "19 markers proposed, 0 given" in printed and "LeftLeg" in printed
    found = _markers(output)
    assert set(found) == set(PROPOSED_NAMES)
    assert {source for source, _, _ in found.values()} == {"auto"}
    assert all(0.0 <= confidence <= 1.0 for _, confidence, _ in found.values())
    assert len(json.loads(report.read_text())["markers"]) == 19
    assert_valid_usdskel(output)
    assert hashlib.sha256(bare.read_bytes()).hexdigest() == before
    # the knee marker lies on the front of the knee, within 2 % of the height of it
    height = 1.79
    knee = found["LeftLeg"][2]
    assert abs(knee[1] - joints["LeftLeg"][1]) < 0.02 * height
    assert knee[2] > joints["LeftLeg"][2]


def test_a_persons_markers_stay_and_the_rest_are_proposed(bare_body, tmp_path):
    bare, joints = bare_body
    knees = {"LeftLeg": (joints["LeftLeg"] + [0, 0, 0.06]).tolist(),
             "RightLeg": (joints["RightLeg"] + [0, 0, 0.06]).tolist()}
    (tmp_path / "knees.json").write_text(json.dumps(knees))
    output = tmp_path / "marked.usda"
    assert main(["--quiet", "markers", str(bare), "-o", str(output), "--markers",
                 str(tmp_path / "knees.json")]) == 0
    found = _markers(output)
    assert len(found) == 19
    assert found["LeftLeg"][0] == "user" and found["LeftLeg"][1] == 1.0
    assert np.allclose(found["LeftLeg"][2], knees["LeftLeg"])
    assert sum(source == "auto" for source, _, _ in found.values()) == 17
    # marker prims already on the stage are kept as they are, not written twice
    again = tmp_path / "again.usda"
    assert main(["--quiet", "markers", str(output), "-o", str(again), "--layer"]) == 0
    opened = Usd.Stage.Open(str(again))
    assert "kinskel:joint" not in opened.GetRootLayer().ExportToString()  # nothing was missing: the layer adds no marker
    assert set(_markers(again)) == set(found)


def test_rig_without_markers_proposes_them_and_says_so(bare_body, tmp_path, capsys):
    bare, _ = bare_body
    output, report = tmp_path / "rigged.usda", tmp_path / "rig.json"
    assert main(["rig", str(bare), "-o", str(output), "--report", str(report)]) == 0
    assert "19 of the markers proposed from the mesh" in capsys.readouterr().out
    joints = json.loads(report.read_text())["joints"]
    assert len(joints) == 19 and {j["source"] for j in joints} == {"auto"}
    assert all(0 <= j["confidence"] <= 1 for j in joints)
    assert_valid_usdskel(output)
    # the rig's output holds the proposals it was made from, as marker prims
    written = _markers(output)
    assert set(written) == set(PROPOSED_NAMES) and {s for s, _, _ in written.values()} == {"auto"}
    assert {n: round(c, 3) for n, (_, c, _) in written.items()} == {
        j["marker"]: j["confidence"] for j in joints}
    # the proposals written by `kinskel markers` rig to the same skeleton
    marked, again = tmp_path / "marked.usda", tmp_path / "again.usda"
    assert main(["--quiet", "markers", str(bare), "-o", str(marked)]) == 0
    assert main(["--quiet", "rig", str(marked), "-o", str(again), "--report",
                 str(tmp_path / "again.json")]) == 0
    first = {j["name"]: j["position"] for j in joints}
    second = {j["name"]: j["position"] for j in json.loads((tmp_path / "again.json").read_text())["joints"]}
    assert first.keys() == second.keys()
    assert max(np.linalg.norm(np.subtract(first[n], second[n])) for n in first) < 1e-4
    # the marker prims it was rigged from stay as they were: none added, none moved
    assert {n: v[2].tolist() for n, v in _markers(again).items()} == {
        n: v[2].tolist() for n, v in _markers(marked).items()}


def test_rig_with_a_markers_file_writes_them_where_the_rig_took_them(bare_body, tmp_path):
    bare, joints = bare_body
    given = {n: (p + [0, 0, 0.05]).tolist() for n, p in joints.items() if n in PROPOSED_NAMES}
    (tmp_path / "given.json").write_text(json.dumps(given))
    output = tmp_path / "rigged.usda"
    assert main(["--quiet", "rig", str(bare), "-o", str(output), "--markers",
                 str(tmp_path / "given.json")]) == 0
    written = _markers(output)
    assert set(written) == set(given) and {s for s, _, _ in written.values()} == {"user"}
    assert all(np.allclose(written[n][2], given[n]) for n in given)


def test_a_sphere_is_refused_in_one_line_and_nothing_is_written(tmp_path, capsys):
    stage = Usd.Stage.CreateNew(str(tmp_path / "ball.usda"))
    UsdGeom.Xform.Define(stage, "/Ball")
    ball = trimesh.creation.icosphere(subdivisions=3)
    mesh = UsdGeom.Mesh.Define(stage, "/Ball/Mesh")
    mesh.CreatePointsAttr(ball.vertices.tolist())
    mesh.CreateFaceVertexCountsAttr([3] * len(ball.faces))
    mesh.CreateFaceVertexIndicesAttr(ball.faces.ravel().tolist())
    stage.Save()
    for command in ("markers", "rig"):
        assert main([command, str(tmp_path / "ball.usda"), "-o", str(tmp_path / "out.usda")]) == 2
        error = capsys.readouterr().err.strip().splitlines()
        assert len(error) == 1 and "not a standing humanoid" in error[0], error
        assert str(tmp_path / "ball.usda") in error[0]
        assert not (tmp_path / "out.usda").exists()


def test_propose_markers_from_python(bare_body):
    bare, joints = bare_body
    stage = Usd.Stage.Open(str(bare))
    proposed = kinskel_usd.propose_markers(stage)
    assert set(proposed.names) == set(PROPOSED_NAMES)
    assert set(proposed.sources) == {"auto"}
    assert proposed.confidence.shape == (19,)
    # the same from a PolygonMesh, facing given
    from kinskel_usd.usd.read import read_mesh
    mesh, _ = read_mesh(stage.GetPrimAtPath("/Humanoid/Body"))
    again = kinskel_usd.propose_markers(mesh, front=(0, 0, 1))
    assert np.allclose(again.positions, proposed.positions)
    with pytest.raises(kinskel_usd.BadInputError, match="is not one of the joints"):
        kinskel_usd.propose_markers(stage, markers={"elbow thing": [0.3, 1.2, 0.1]})
