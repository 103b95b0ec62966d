"""A body that does not stand on the up axis it was given (lying down, upside down: the up
axis said wrong) is refused with the axis it stands on, and rigs as the standing one does
once that axis is passed."""
import warnings

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from kinskel_usd.errors import ImplausibleRigError, NotHumanoidError
from kinskel_usd.model import Markers, PolygonMesh
from kinskel_usd.pipeline.rig import rig_mesh
from kinskel_usd.sample import sample_humanoid

UP = np.array([0.0, 1.0, 0.0])
NONE = Markers((), np.zeros((0, 3)))


@pytest.fixture(scope="module")
def standing():
    body, markers, _ = sample_humanoid()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rig = rig_mesh(body, markers, up=UP)
        proposed = rig_mesh(body, NONE, up=UP)
    return body, markers, rig, proposed


def _turned(body, markers, rotation):
    mesh = PolygonMesh(rotation.apply(body.points), body.face_counts, body.face_indices)
    return mesh, Markers(markers.names, rotation.apply(markers.positions))


@pytest.mark.parametrize("degrees, axis, stands", [
    ((-90, 0, 0), "x", "-Z"),  # Z-up data read as Y-up: lying on its back
    ((0, 0, 180), "z", "-Y"),  # upside down
    ((0, 0, 90), "z", "-X"),  # on its side
])
def test_a_body_lying_or_upside_down_is_refused_naming_the_axis_it_stands_on(standing, degrees,
                                                                             axis, stands):
    body, markers, rig, _ = standing
    rotation = Rotation.from_euler("xyz", degrees, degrees=True)
    mesh, turned = _turned(body, markers, rotation)
    with pytest.raises(ImplausibleRigError, match=f"stands along {stands}.*pass --up {stands}"):
        rig_mesh(mesh, turned, up=UP)
    # told the axis it stands on, it rigs as the standing body does, turned
    again = rig_mesh(mesh, turned, up=rotation.apply(UP))
    assert np.abs(rotation.inv().apply(again.skeleton.positions)
                  - rig.skeleton.positions).max() < 1e-6 * np.ptp(body.points[:, 1])


def test_a_leaning_body_is_rigged():
    body, markers, _ = sample_humanoid()
    mesh, turned = _turned(body, markers, Rotation.from_euler("x", 30, degrees=True))
    assert len(rig_mesh(mesh, turned, up=UP).skeleton.names) == len(markers.names)


def test_proposing_on_a_lying_body_names_the_up_axis_to_pass(standing):
    body, markers, _, proposed = standing
    rotation = Rotation.from_euler("x", -90, degrees=True)
    mesh, _ = _turned(body, markers, rotation)
    with pytest.raises(NotHumanoidError, match="the body lies along Z: if that is its up axis, "
                                               "pass --up \\+Z or --up -Z"):
        rig_mesh(mesh, NONE, up=UP)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        again = rig_mesh(mesh, NONE, up=rotation.apply(UP))
    apart = rotation.inv().apply(again.skeleton.positions) - proposed.skeleton.positions
    assert np.abs(apart).max() < 0.005 * np.ptp(body.points[:, 1])


def test_the_command_refuses_an_upside_down_rig_and_writes_nothing(standing, tmp_path, capsys):
    from pxr import Usd

    from kinskel_usd.cli.main import main
    from kinskel_usd.mesh_files import MeshPart
    from kinskel_usd.usd.asset import build_asset

    body, markers, _, _ = standing
    mesh, turned = _turned(body, markers, Rotation.from_euler("z", 180, degrees=True))
    stage = Usd.Stage.CreateNew(str(tmp_path / "flipped.usda"))
    build_asset(stage, "Char", [MeshPart("Body", mesh)], turned, up_axis="Y", meters_per_unit=1)
    stage.GetRootLayer().Save()
    assert main(["rig", str(tmp_path / "flipped.usda"), "-o", str(tmp_path / "out.usda")]) == 1
    error = capsys.readouterr().err.strip().splitlines()
    assert len(error) == 1 and "pass --up -Y" in error[0]
    assert not (tmp_path / "out.usda").exists()
