"""A body standing on a base of its own (a sculpt's plinth, a scan's turntable) rigs and is
proposed as the bare body; the base follows the feet."""
import warnings

import numpy as np
import pytest
import trimesh

import kinskel_usd
from kinskel_usd.geometry.proxy import body_proxy
from kinskel_usd.geometry.surface import prepare_surface
from kinskel_usd.model import Markers, PolygonMesh
from kinskel_usd.pipeline.rig import rig_mesh
from realdata import MARKED, body


def _on_a_plinth(points, triangles, thickness, sunk=0.0):
    """The body and a box under its feet, ``thickness`` of the height tall, its top
    ``sunk`` of the height into the soles."""
    height = np.ptp(points[:, 1])
    plinth = trimesh.creation.box(extents=(0.45 * height, thickness * height, 0.3 * height))
    plinth.apply_translation([points[:, 0].mean(), points[:, 1].min() + (sunk - thickness / 2)
                              * height, points[:, 2].mean()])
    return (np.vstack([points, plinth.vertices]),
            np.vstack([triangles, np.asarray(plinth.faces) + len(points)]))


def _proposed(points, triangles):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        markers = kinskel_usd.propose_markers(PolygonMesh(points, np.full(len(triangles), 3),
                                                          triangles.ravel()))
    return dict(zip(markers.names, markers.positions)), [str(w.message) for w in caught]


@pytest.mark.parametrize("thickness, sunk", [(0.04, 0.0), (0.15, 0.005)])
def test_markers_proposed_on_a_plinth_are_the_bare_bodys(thickness, sunk):
    """Measured: the thin plinth 0.00 % apart, the thick one sunk into the soles 0.05 % on
    average and 0.69 % at most (the input's box, which sets the frame the voxel grid lies
    in, is another: the grid's offset alone moves proposals that much). Before, the plinth
    was taken for part of the body and the proposal refused: "found 3 legs reaching the
    ground", and for the thick one "legs only -5 % of the height tall"."""
    points, triangles, _, _ = body("mh_base_neutral")
    bare, _ = _proposed(points, triangles)
    on_plinth, said = _proposed(*_on_a_plinth(points, triangles, thickness, sunk))
    height = np.ptp(points[:, 1])
    apart = {n: np.linalg.norm(bare[n] - on_plinth[n]) / height for n in MARKED}
    assert np.mean(list(apart.values())) <= 0.003 and max(apart.values()) <= 0.01, apart
    assert any("loose shell" in m for m in said), said


def test_the_plinth_follows_the_feet():
    points, triangles, _, _ = body("mh_base_neutral")
    bare, _ = _proposed(points, triangles)
    standing, faces = _on_a_plinth(points, triangles, 0.04)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rig = rig_mesh(PolygonMesh(standing, np.full(len(faces), 3), faces.ravel()),
                       Markers(tuple(bare), np.array(list(bare.values()))))
    names = rig.skeleton.names
    plinth = {names[j] for j in rig.weights.indices[len(points):, 0]}
    assert plinth <= {"LeftFoot", "RightFoot", "LeftToeBase", "RightToeBase", "LeftLeg",
                      "RightLeg"}, plinth


@pytest.mark.parametrize("which", ["robot_expressive", "mannequin"])
def test_separate_feet_are_not_a_base(which):
    """A robot's and a mannequin's feet are parts of their own under the legs, each under
    one side: they stay in the body."""
    if which == "mannequin":
        from kinskel_usd.geometry.sample_characters import make_segmented_mannequin

        figure = make_segmented_mannequin()
        counts, indices, points = figure.face_counts, figure.face_indices, figure.points
    else:
        from realdata import character

        points, triangles, _ = character(which)
        counts, indices = np.full(len(triangles), 3), triangles.ravel()
    surface = prepare_surface(points, counts, indices)
    told = body_proxy(surface.vertices, surface.triangles, up=np.array([0.0, 1.0, 0.0]))
    untold = body_proxy(surface.vertices, surface.triangles)
    assert told.loose_shells == untold.loose_shells
    assert len(told.triangles) == len(untold.triangles)
