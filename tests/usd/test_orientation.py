"""Which way a mesh's faces point: a left-handed mesh, a mesh mirrored by its transform and
a mesh wound inwards rig as the right-handed one does (the rays through the body count
where they enter it by the faces' normals)."""
import warnings

import numpy as np
import pytest
from pxr import Gf, Usd, UsdGeom

import kinskel_usd
from kinskel_usd.geometry.surface import reversed_faces, triangulate
from kinskel_usd.mesh_files import MeshPart
from kinskel_usd.model import PolygonMesh
from kinskel_usd.sample import sample_humanoid
from kinskel_usd.usd.asset import build_asset

INWARDS = "faces point into it"


@pytest.fixture(scope="module")
def body():
    """The sample humanoid in triangles (reversing a triangle twice gives it back)."""
    mesh, markers, _ = sample_humanoid()
    triangles, _ = triangulate(mesh.face_counts, mesh.face_indices)
    return mesh.points, triangles, markers


def _stage(points, triangles, markers, *, left=False, mirrored=False):
    stage = Usd.Stage.CreateInMemory()
    counts = np.full(len(triangles), 3)
    build_asset(stage, "Char", [MeshPart("Body", PolygonMesh(points, counts, triangles.ravel()))],
                markers, up_axis="Y", meters_per_unit=1)
    mesh = UsdGeom.Mesh(stage.GetPrimAtPath("/Char/Body"))
    if left:
        mesh.CreateOrientationAttr(UsdGeom.Tokens.leftHanded)
    if mirrored:
        UsdGeom.Xformable(mesh).AddScaleOp().Set(Gf.Vec3f(-1, 1, 1))
    return stage


def _rigged(stage):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        rig = kinskel_usd.rig(stage)
        proposed = kinskel_usd.propose_markers(stage, markers={})
    return rig.skeleton.bind_transforms[:, :3, 3], proposed.positions, [str(w.message) for w in caught]


def test_left_handed_and_mirrored_meshes_rig_as_the_right_handed_one(body):
    points, triangles, markers = body
    joints, proposals, said = _rigged(_stage(points, triangles, markers))
    flipped = triangles[:, ::-1]
    mirror = points * [-1, 1, 1]
    cases = {
        "leftHanded": _stage(points, flipped, markers, left=True),
        # points mirrored in the mesh, outwards there, and mirrored back by its transform
        "mirrored by its transform": _stage(mirror, flipped, markers, mirrored=True),
    }
    assert not any(INWARDS in m for m in said)
    for name, stage in cases.items():
        their_joints, their_proposals, their_said = _rigged(stage)
        assert not any(INWARDS in m for m in their_said), name
        assert np.abs(their_joints - joints).max() < 1e-9, name
        assert np.abs(their_proposals - proposals).max() < 1e-9, name


def _with_floor(points, triangles):
    """A floor disc under the feet, its own open shell (left out of the body, so the rig is
    computed on a proxy and the viewing lines cross the full surface)."""
    angles = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    low, middle = points[:, 1].min() - 0.01, points.mean(axis=0)
    disc = np.vstack([[middle[0], low, middle[2]],
                      np.column_stack([middle[0] + 0.7 * np.cos(angles), np.full(24, low),
                                       middle[2] + 0.7 * np.sin(angles)])])
    fan = np.array([[0, 1 + (k + 1) % 24, 1 + k] for k in range(24)]) + len(points)
    return np.vstack([points, disc]), np.vstack([triangles, fan])


@pytest.mark.parametrize("floor", [False, True])
def test_a_mesh_wound_inwards_is_warned_and_rigged_as_if_turned(body, floor):
    points, triangles, markers = body
    if floor:
        points, triangles = _with_floor(points, triangles)
    body_triangles = len(body[1])
    inwards = triangles.copy()
    inwards[:body_triangles] = triangles[:body_triangles, ::-1]
    joints, proposals, said = _rigged(_stage(points, triangles, markers))
    their_joints, their_proposals, their_said = _rigged(_stage(points, inwards, markers))
    assert not any(INWARDS in m for m in said)
    assert any(INWARDS in m for m in their_said), their_said
    assert any("loose shell" in m for m in their_said) == floor
    assert np.abs(their_joints - joints).max() < 1e-9
    assert np.abs(their_proposals - proposals).max() < 1e-9


def test_reversed_faces_turns_every_polygon():
    counts = np.array([3, 4, 5])
    indices = np.arange(12)
    assert reversed_faces(counts, indices).tolist() == [2, 1, 0, 6, 5, 4, 3, 11, 10, 9, 8, 7]


def test_points_with_time_samples_only_are_rigged_at_the_first_one(body, tmp_path):
    """An exporter that writes the points and the transform at frame 1 only (no default
    values): rigged as at that frame, said so, and the file passes the checks."""
    from pxr import Vt

    from usdcheck import assert_valid_usdskel

    points, triangles, markers = body
    joints, _, _ = _rigged(_stage(points, triangles, markers))
    stage = _stage(points, triangles, markers)
    mesh = UsdGeom.Mesh(stage.GetPrimAtPath("/Char/Body"))
    attribute = mesh.GetPointsAttr()
    attribute.Clear()
    attribute.Set(Vt.Vec3fArray.FromNumpy((points - [0, 0, 2]).astype(np.float32)), 1.0)
    # its transform sampled at that frame too, and only there: 2 along +Z
    mesh.AddTranslateOp().Set(Gf.Vec3d(0, 0, 2), 1.0)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        rig = kinskel_usd.rig(stage)
    said = [str(w.message) for w in caught]
    assert any("1 time sample(s) and no default; rigged as they are at time 1" in m for m in said), said
    assert np.abs(rig.skeleton.bind_transforms[:, :3, 3] - joints).max() < 1e-4
    path = tmp_path / "sampled.usda"
    stage.GetRootLayer().Export(str(path))
    assert_valid_usdskel(path)


@pytest.mark.parametrize("keys", [1, 3])
def test_markers_keyed_with_no_default_are_read_at_their_first_key(body, keys):
    """Locators keyed in a DCC and exported with time samples only (on the marker, or on a
    group above it): read where they are at the first key, not at the origin; several keys
    are said."""
    points, triangles, markers = body
    joints, _, _ = _rigged(_stage(points, triangles, markers))
    stage = _stage(points, triangles, markers)
    knee = stage.GetPrimAtPath("/Char/Markers/LeftLeg")
    translate = UsdGeom.Xformable(knee).GetOrderedXformOps()[0].GetAttr()
    where = translate.Get()
    translate.Clear()
    for key in range(keys):  # keyed at frames 5, 6, 7: only the first is read
        translate.Set(where + Gf.Vec3d(0, 0.1 * key, 0), 5.0 + key)
    group = UsdGeom.Xformable(stage.GetPrimAtPath("/Char/Markers"))
    group.AddTranslateOp().Set(Gf.Vec3d(0, 0, 0), 5.0)  # an ancestor keyed too, in place
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        rig = kinskel_usd.rig(stage)
    said = [str(w.message) for w in caught]
    assert np.abs(rig.skeleton.bind_transforms[:, :3, 3] - joints).max() < 1e-4
    assert not any("away from the surface" in m for m in said), said
    keyed = [m for m in said if "</Char/Markers/LeftLeg>: its transform has 3 time samples" in m]
    assert len(keyed) == (keys > 1), said
