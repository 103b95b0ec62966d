"""A body in clothes modelled as surfaces of their own rigs as the bare body does, and the
clothes take the weights of the skin beneath them."""
import json
import warnings

import numpy as np
import pytest
from scipy.spatial import cKDTree

import kinskel_usd
from clothes_fixture import dressed, merged, thickened
from kinskel_usd.model import Markers, PolygonMesh
from kinskel_usd.options import RigOptions
from kinskel_usd.pipeline.rig import rig_mesh
from realdata import MARKED, clicked_markers


def _rig(points, triangles, markers):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = rig_mesh(PolygonMesh(points, np.full(len(triangles), 3), triangles.ravel()),
                          Markers(tuple(markers), np.array(list(markers.values()))),
                          options=RigOptions(spine="back"))
    return result, [str(w.message) for w in caught]


def _dense(rig, count, names):
    """Weights ``(count, joints)`` with joints in the order of ``names``."""
    order = [list(rig.skeleton.names).index(n) for n in names]
    dense = np.zeros((count, len(rig.skeleton.names)))
    rows = np.repeat(np.arange(count), rig.weights.indices.shape[1])
    np.add.at(dense, (rows, rig.weights.indices.ravel()), rig.weights.weights.ravel())
    return dense[:, order]


@pytest.fixture(scope="module")
def rigs():
    """The bare body clicked on its skin, and the dressed one clicked on its clothes (a
    shirt and shorts 1.2 % of the height off the skin), as a user clicks each."""
    points, triangles, layers, truth, front = dressed(offsets=(0.012,))
    worn, worn_triangles = merged(points, triangles, layers)
    bare = _rig(points, triangles, clicked_markers(points, triangles, truth, front))
    clothed = _rig(worn, worn_triangles, clicked_markers(worn, worn_triangles, truth, front))
    return bare, clothed, (points, triangles, worn, worn_triangles)


def test_the_joints_are_the_bare_bodys(rigs):
    """Measured: 0.00 % apart. Before the clothes were told from the body they were
    contracted with it: the feet 2.1 % of the height off, the knees 0.6 %."""
    (bare, _), (clothed, caught), (points, *_) = rigs
    height = np.ptp(points[:, 1])
    apart = {n: np.linalg.norm(clothed.skeleton.positions[list(clothed.skeleton.names).index(n)]
                               - bare.skeleton.positions[list(bare.skeleton.names).index(n)])
             / height for n in MARKED}
    assert max(apart.values()) <= 0.001, apart
    assert any("lie over the body" in w for w in caught), caught
    assert not any("not closed" in w or "away from the surface" in w for w in caught), caught


def test_the_body_keeps_its_weights_and_the_clothes_take_the_skins_beneath(rigs):
    """Measured: the skin's weights unchanged (0.000 on average), the clothes 0.006 from the
    skin they were lifted from (half the summed differences of a point's weights). Before:
    0.073 and 0.072, the bones seen from the clothes through the body as from nowhere."""
    (bare, _), (clothed, _), (points, _, worn, _) = rigs
    names = bare.skeleton.names
    skin = _dense(bare, len(points), names)
    dressed_weights = _dense(clothed, len(worn), names)
    body_change = 0.5 * np.abs(dressed_weights[:len(points)] - skin).sum(axis=1)
    assert body_change.mean() <= 0.005, body_change.mean()
    beneath = cKDTree(points).query(worn[len(points):])[1]  # the skin each was lifted from
    cloth = 0.5 * np.abs(dressed_weights[len(points):] - skin[beneath]).sum(axis=1)
    assert cloth.mean() <= 0.02 and np.percentile(cloth, 95) <= 0.08, cloth.mean()


def test_a_garment_with_a_thickness_rigs_as_the_bare_body(rigs):
    """A closed garment (an inner and an outer side, 0.6 and 1.5 % of the height off the
    skin, joined at their rims): measured 0.00 % apart."""
    (bare, _), *_ = rigs
    points, triangles, (inner, outer), truth, front = dressed(offsets=(0.006, 0.015))
    worn, worn_triangles = merged(points, triangles, [thickened(inner, outer)])
    clothed, caught = _rig(worn, worn_triangles, clicked_markers(worn, worn_triangles, truth,
                                                                  front))
    height = np.ptp(points[:, 1])
    apart = np.linalg.norm(clothed.skeleton.positions - bare.skeleton.positions, axis=1) / height
    assert clothed.skeleton.names == bare.skeleton.names and apart.max() <= 0.001, apart
    assert any("lie over the body" in w for w in caught), caught


def test_markers_proposed_on_the_clothed_body_are_the_bare_bodys(rigs):
    """Measured: 0.00 % apart. Before: up to 2.4 % of the height apart, the trunk's joints
    1.2-1.4 % (with a shirt and shorts cut another way, the shoulders 8.6 %)."""
    *_, (points, triangles, worn, worn_triangles) = rigs

    def proposed(p, t):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            markers = kinskel_usd.propose_markers(PolygonMesh(p, np.full(len(t), 3), t.ravel()))
        return dict(zip(markers.names, markers.positions))

    bare, clothed = proposed(points, triangles), proposed(worn, worn_triangles)
    height = np.ptp(points[:, 1])
    apart = {n: np.linalg.norm(bare[n] - clothed[n]) / height for n in MARKED}
    assert max(apart.values()) <= 0.002, apart


def test_a_jacket_over_a_shirt_as_meshes_of_their_own_rigs_and_binds_all_three(tmp_path):
    """Both garments together hold more of the surface than the body, so the rig is made
    on all three meshes: both are peeled off as layers, and every mesh is bound."""
    from pxr import Usd, UsdSkel

    from kinskel_usd.cli.main import main
    from usdcheck import assert_valid_usdskel

    points, triangles, layers, truth, front = dressed(offsets=(0.012, 0.025))
    obj = tmp_path / "dressed.obj"
    lines, start = [], 1
    for name, (p, t) in zip(("Body", "Shirt", "Jacket"), [(points, triangles)] + layers):
        lines.append(f"o {name}")
        lines += [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in p]
        lines += [f"f {a} {b} {c}" for a, b, c in t + start]
        start += len(p)
    obj.write_text("\n".join(lines) + "\n")
    worn, worn_triangles = merged(points, triangles, layers)
    markers = clicked_markers(worn, worn_triangles, truth, front)
    (tmp_path / "markers.json").write_text(json.dumps({k: v.tolist() for k, v in markers.items()}))
    asset, rigged, report = tmp_path / "dressed.usda", tmp_path / "rigged.usda", tmp_path / "r.json"
    assert main(["--quiet", "import", str(obj), "--markers", str(tmp_path / "markers.json"),
                 "-o", str(asset), "--meters-per-unit", "0.1"]) == 0
    assert main(["--quiet", "rig", str(asset), "-o", str(rigged), "--spine", "back",
                 "--report", str(report)]) == 0
    assert_valid_usdskel(rigged)
    stage = Usd.Stage.Open(str(rigged))
    bound = sorted(p.GetName() for p in stage.Traverse()
                   if p.GetTypeName() == "Mesh" and p.HasAPI(UsdSkel.BindingAPI))
    assert bound == ["Body", "Jacket", "Shirt"]
    said = json.loads(report.read_text())["warnings"]
    assert any("2 shell(s) lie over the body" in w for w in said), said
    bare, _ = _rig(points, triangles, markers)
    joints = {j["marker"]: np.array(j["position"])
              for j in json.loads(report.read_text())["joints"]}
    height = np.ptp(points[:, 1])
    for name in MARKED:
        placed = bare.skeleton.positions[list(bare.skeleton.names).index(name)]
        assert np.linalg.norm(joints[name] - placed) / height <= 0.001, name
