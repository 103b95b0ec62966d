"""A scan with the defects scans bring rigs like the clean body: warnings, not failures."""
import warnings

import numpy as np
import pytest

from kinskel_usd.model import Markers, PolygonMesh
from kinskel_usd.pipeline.rig import rig_mesh
from realdata import CMU_PARENTS, clicked_markers
from scan_fixture import scanned


def _rig(points, triangles, markers, progress=None):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = rig_mesh(PolygonMesh(points, np.full(len(triangles), 3), triangles.ravel()),
                          markers, progress=progress)
    return result, [str(w.message) for w in caught]


@pytest.fixture(scope="module")
def rigs():
    clean, faces, scan, scan_faces, truth = scanned()
    clicked = clicked_markers(clean, faces, truth, np.array([0.0, 0, 1]),
                              names=tuple(CMU_PARENTS))
    markers = Markers(tuple(clicked), np.array(list(clicked.values())))
    steps = []
    scanned_rig = _rig(scan, scan_faces, markers, progress=lambda *step: steps.append(step))
    return _rig(clean, faces, markers), scanned_rig, np.ptp(clean[:, 1]), len(scan), steps


def test_a_scan_rigs_like_the_clean_body(rigs):
    (clean, _), (scan, caught), height, vertices, _ = rigs
    assert vertices > 200_000
    assert scan.skeleton.names == clean.skeleton.names
    assert list(scan.skeleton.parents) == list(clean.skeleton.parents)
    apart = np.linalg.norm(scan.skeleton.positions - clean.skeleton.positions, axis=1) / height
    assert apart.max() <= 0.005, dict(zip(scan.skeleton.names, np.round(100 * apart, 2)))
    assert any("loose shell" in w for w in caught), caught
    assert any("hole" in w for w in caught), caught


def test_every_scan_point_is_weighted_and_the_floor_follows_the_feet(rigs):
    _, (scan, _), height, _, _ = rigs
    weights = scan.weights
    assert np.allclose(weights.weights.sum(axis=1), 1.0)
    names = list(scan.skeleton.names)
    floor_points = weights.indices[-50 - 3 * 42 - 49:-50 - 3 * 42, 0]  # the disc, before the bits
    assert {names[j] for j in floor_points} <= {"LeftFoot", "RightFoot", "LeftToeBase",
                                                 "RightToeBase", "LeftLeg", "RightLeg"}


def test_the_progress_bar_moves_within_the_long_stages_of_a_scan(rigs):
    steps = rigs[-1]
    fractions = [done / total for done, total, _ in steps]
    assert fractions == sorted(fractions) and fractions[-1] == 1.0
    messages = [message for *_, message in steps]
    simplifying = [m for m in messages if m.startswith("simplifying")]
    carrying = [m for m in messages if m.startswith("weights to every point")]
    assert simplifying and len(carrying) >= 2, messages  # the carry reports batch by batch
    assert carrying[-1].endswith(f"of {rigs[3]:,}")
