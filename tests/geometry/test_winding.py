"""Triangles wound against their neighbours are wound as those are, and the rig does not
see them."""
import warnings

import numpy as np
import pytest
import trimesh

from kinskel_usd.geometry.surface import enclosed_volume, is_closed, triangulate
from kinskel_usd.geometry.winding import consistent_winding
from kinskel_usd.model import Markers, PolygonMesh
from kinskel_usd.pipeline.rig import rig_mesh


def test_the_triangles_turned_at_random_are_the_ones_found():
    sphere = trimesh.creation.icosphere(3)
    triangles = np.asarray(sphere.faces)
    turned = np.random.default_rng(5).random(len(triangles)) < 0.3
    wound = triangles.copy()
    wound[turned] = wound[turned][:, ::-1]
    fixed, flipped = consistent_winding(wound)
    assert np.array_equal(flipped, turned)
    assert np.array_equal(fixed, triangles)


def test_each_piece_keeps_the_winding_most_of_it_has():
    """Two spheres, one wound inwards throughout: each is left as it is (which way is out
    is the volume's question), and an edge three triangles share joins nothing."""
    a, b = trimesh.creation.icosphere(2), trimesh.creation.icosphere(2)
    inwards = np.asarray(b.faces)[:, ::-1] + len(a.vertices)
    triangles = np.vstack([a.faces, inwards, [[0, 1, len(a.vertices) * 2]]])
    fixed, flipped = consistent_winding(triangles)
    assert not flipped.any() and np.array_equal(fixed, triangles)


@pytest.fixture(scope="module")
def humanoid():
    """The MakeHuman base body (a real mesh: the sample humanoid moved 0.35 % only) and its
    true joints clicked from the front."""
    from realdata import body, clicked_markers

    points, triangles, truth, front = body("mh_base_neutral")
    clicked = clicked_markers(points, triangles, truth, front)
    return points, triangles, Markers(tuple(clicked), np.array(list(clicked.values())))


def _joints(points, triangles, markers):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        rig = rig_mesh(PolygonMesh(points, np.full(len(triangles), 3), triangles.ravel()), markers)
    return rig.skeleton.positions, [str(w.message) for w in caught]


@pytest.mark.parametrize("which", ["the left arm", "one triangle in 20"])
def test_a_part_mirrored_without_its_faces_turned_rigs_as_the_clean_body(humanoid, which):
    """Before, the mirrored arm moved the joints 3.0 % of the height (the rays through the
    body read its patch as the inside), triangles turned at random 3.1 %."""
    points, triangles, markers = humanoid
    clean, _ = _joints(points, triangles, markers)
    centres = points[triangles].mean(axis=1)
    height = np.ptp(points[:, 1])
    if which == "the left arm":
        turned = centres[:, 0] > 0.15 * height
    else:
        turned = np.random.default_rng(3).random(len(triangles)) < 0.05
    wound = triangles.copy()
    wound[turned] = wound[turned][:, ::-1]
    assert is_closed(wound)
    joints, said = _joints(points, wound, markers)
    assert np.linalg.norm(joints - clean, axis=1).max() < 0.002 * height
    share = f"{turned.mean():.1%} of the body's triangles are wound against their neighbours"
    assert any(share in m for m in said), said


def test_a_double_sided_export_rigs_as_its_one_sided_body(humanoid):
    """Each face again, wound the other way (back faces baked in by an exporter), on the
    same points or on copies of them: each face is taken once, warned about. Before, the
    joints moved 7.8 % of the height (each face's twin cancelled its crossings), and
    proposing found no surface in front of the hips."""
    from kinskel_usd.geometry.surface import distinct_triangles

    points, triangles, markers = humanoid
    clean, _ = _joints(points, triangles, markers)
    doubled = np.vstack([triangles, triangles[:, ::-1]])
    assert np.array_equal(distinct_triangles(doubled)[0], triangles)
    assert distinct_triangles(doubled)[1] == len(triangles)
    copies = np.vstack([points, points]), np.vstack([triangles, triangles[:, ::-1] + len(points)])
    for shape in ((points, doubled), copies):
        joints, said = _joints(*shape, markers)
        assert np.linalg.norm(joints - clean, axis=1).max() < 1e-9 * np.ptp(points[:, 1])
        assert any(f"{len(triangles)} triangle(s) repeat others" in m for m in said), said
