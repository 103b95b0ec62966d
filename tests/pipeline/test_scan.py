"""A scan with the defects scans bring rigs like the clean body: warnings, not failures."""
import warnings

import numpy as np
import pytest

from kinskel_usd.model import Markers, PolygonMesh
from kinskel_usd.options import RigOptions
from kinskel_usd.pipeline.rig import rig_mesh
from realdata import CMU_PARENTS, LIMBS, TRUNK, clicked_markers
from scan_fixture import scanned


def _rig(points, triangles, markers, progress=None, options=None):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = rig_mesh(PolygonMesh(points, np.full(len(triangles), 3), triangles.ravel()),
                          markers, progress=progress, options=options)
    return result, [str(w.message) for w in caught]


@pytest.fixture(scope="module")
def rigs():
    clean, faces, scan, scan_faces, truth = scanned()
    clicked = clicked_markers(clean, faces, truth, np.array([0.0, 0, 1]),
                              names=tuple(CMU_PARENTS))
    markers = Markers(tuple(clicked), np.array(list(clicked.values())))
    steps = []
    scanned_rig = _rig(scan, scan_faces, markers, progress=lambda *step: steps.append(step))
    return _rig(clean, faces, markers), scanned_rig, np.ptp(clean[:, 1]), len(scan), steps, \
        (scan, scan_faces, truth)


def test_a_scan_rigs_like_the_clean_body(rigs):
    (clean, _), (scan, caught), height, vertices = rigs[:4]
    assert vertices > 200_000
    assert scan.skeleton.names == clean.skeleton.names
    assert list(scan.skeleton.parents) == list(clean.skeleton.parents)
    apart = np.linalg.norm(scan.skeleton.positions - clean.skeleton.positions, axis=1) / height
    assert apart.max() <= 0.005, dict(zip(scan.skeleton.names, np.round(100 * apart, 2)))
    assert any("loose shell" in w for w in caught), caught
    assert any("hole" in w for w in caught), caught


def test_every_scan_point_is_weighted_and_the_floor_follows_the_feet(rigs):
    _, (scan, _), height = rigs[:3]
    weights = scan.weights
    assert np.allclose(weights.weights.sum(axis=1), 1.0)
    names = list(scan.skeleton.names)
    floor_points = weights.indices[-50 - 3 * 42 - 49:-50 - 3 * 42, 0]  # the disc, before the bits
    assert {names[j] for j in floor_points} <= {"LeftFoot", "RightFoot", "LeftToeBase",
                                                 "RightToeBase", "LeftLeg", "RightLeg"}


def test_the_progress_bar_moves_within_the_long_stages_of_a_scan(rigs):
    steps = rigs[4]
    fractions = [done / total for done, total, _ in steps]
    assert fractions == sorted(fractions) and fractions[-1] == 1.0
    messages = [message for *_, message in steps]
    simplifying = [m for m in messages if m.startswith("simplifying")]
    carrying = [m for m in messages if m.startswith("every point on the proxy")]
    assert simplifying and len(carrying) >= 2, messages  # the carry reports batch by batch
    assert carrying[-1].endswith(f"of {rigs[3]:,}")


def test_a_scan_with_no_markers_gets_the_joints_proposed_on_it(rigs):
    # measured 2026-12-24, proposed on three voxel grids: limbs 1.06 % mean, trunk 1.27 %,
    # against the clean body's 1.05 and 1.30 %; the joints 0.45 % from the clean body's on
    # average, 1.50 % at most. On one grid (2026-12-22): limbs 1.24-1.25 %, trunk 1.50 %,
    # 0.67 % and 1.67 % from the clean body's. (The
    # hair cap is now left out as a layer worn over the head: with it in the body, trunk
    # 1.12 % with the head lifted to the cap, 0.77 % and 3.55 % from the clean body's.)
    # Before a ray grazing a fold of the noisy surface was counted as going neither in nor
    # out, the head joint was 7.8 % of the height in front of the face and the trunk 2.59 %
    (scan, scan_faces, truth), height = rigs[5], rigs[2]
    result, _ = _rig(scan, scan_faces, Markers((), np.zeros((0, 3))),
                     options=RigOptions(spine="back"))
    placed = dict(zip(result.marker_names, result.skeleton.positions))
    error = {n: 100 * np.linalg.norm(p - truth[n]) / height for n, p in placed.items()}
    parents = {n: result.marker_names[p] if p >= 0 else None
               for n, p in zip(result.marker_names, result.skeleton.parents)}
    assert parents == {n: CMU_PARENTS[n] for n in placed}
    assert np.mean([error[n] for n in LIMBS]) <= 1.2, error
    assert np.mean([error[n] for n in TRUNK]) <= 1.4 and max(error.values()) <= 4.0, error
