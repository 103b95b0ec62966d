"""The rig issue's accuracy bars on real bodies with ground-truth joints.

Markers are made the way a user clicks them: each true joint seen from the model's front,
on the first surface hit. Errors are in % of the model's height.
"""
import warnings

import numpy as np
import pytest

from kinskel_usd.errors import BadInputError
from kinskel_usd.model import Markers, PolygonMesh
from kinskel_usd.options import RigOptions
from kinskel_usd.pipeline.rig import rig_mesh
from kinskel_usd.sample import sample_humanoid
from realdata import (BODIES, CMU_PARENTS, LIMBS, MARKED, SPINE, TRUNK, body,
                      clicked_markers)

#: The glTF rigs' "leg_joint_*_5" (our ToeBase) sits 2.1-2.4 % of the height ahead of the
#: ankle, mid-foot, while the front view ray hits the shoe's tip 11.8-12.4 % ahead; the
#: MakeHuman toe joint sits 8 % ahead of the ankle, at the ball of the foot. No depth rule
#: serves both conventions. Cesium Man's toes still meet the limb bars (1.55 %); Rigged
#: Figure's (130 vertices, 3.8 %) do not, and are held to a bar of their own below.
GLTF_TOES = ("cesium_man", "rigged_figure")
TOE_CONVENTION_DIFFERS = ("rigged_figure",)


def _rig(points, face_counts, face_indices, markers, name):
    mesh = PolygonMesh(points, face_counts, face_indices, name=name)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return rig_mesh(mesh, Markers(tuple(markers), np.array(list(markers.values()))),
                        options=RigOptions(spine=SPINE.get(name, "middle")))


@pytest.fixture(scope="module", params=list(BODIES) + ["generated_humanoid"])
def rigged(request):
    name = request.param
    if name == "generated_humanoid":
        mesh, markers, truth = sample_humanoid()
        markers = dict(zip(markers.names, markers.positions))
        result = _rig(mesh.points, mesh.face_counts, mesh.face_indices, markers, name)
        return name, mesh.points, truth, result, markers
    points, triangles, truth, front = body(name)
    markers = clicked_markers(points, triangles, truth, front)
    result = _rig(points, np.full(len(triangles), 3), triangles.ravel(), markers, name)
    return name, points, truth, result, markers


def _errors(points, truth, result):
    height = np.ptp(points[:, 1])
    placed = dict(zip(result.marker_names, result.skeleton.positions))
    return {n: 100 * np.linalg.norm(placed[n] - truth[n]) / height for n in MARKED}


def test_limb_joints_are_within_one_percent_on_average(rigged):
    name, points, truth, result, markers = rigged
    errors = _errors(points, truth, result)
    limbs = [n for n in LIMBS if not (name in TOE_CONVENTION_DIFFERS and "ToeBase" in n)]
    figures = {n: round(errors[n], 2) for n in limbs}
    assert np.mean([errors[n] for n in limbs]) <= 1.0, figures
    assert max(errors[n] for n in limbs) <= 2.5, figures


def test_trunk_joints_are_within_four_percent(rigged):
    name, points, truth, result, markers = rigged
    errors = _errors(points, truth, result)
    assert max(errors[n] for n in TRUNK) <= 4.0, {n: round(errors[n], 2) for n in TRUNK}


def test_spine_in_the_back_is_makehumans_convention():
    points, triangles, truth, front = body("mh_male_young_average")
    markers = clicked_markers(points, triangles, truth, front)
    counts = np.full(len(triangles), 3)
    worst = {}
    for spine in ("middle", "back"):
        mesh = PolygonMesh(points, counts, triangles.ravel(), name="mh")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            result = rig_mesh(mesh, Markers(tuple(markers), np.array(list(markers.values()))),
                              options=RigOptions(spine=spine))
        placed = dict(zip(result.marker_names, result.skeleton.positions))
        worst[spine] = max((placed[n] - truth[n]) @ front for n in ("Spine", "Spine1"))
        limbs = {n: placed[n] for n in LIMBS}
        if spine == "middle":
            middle_limbs = limbs
    # the middle puts the spine in front of MakeHuman's by 4.5 % of the height, the back
    # by 2.9 % (measured); the limbs do not move
    height = np.ptp(points[:, 1])
    assert worst["back"] < worst["middle"] - 0.01 * height and worst["back"] < 0.035 * height, \
        worst
    assert all(np.allclose(limbs[n], middle_limbs[n]) for n in LIMBS)


@pytest.mark.parametrize("rigged", [n for n in list(BODIES) + ["generated_humanoid"]
                                    if n not in GLTF_TOES], indirect=True)
def test_toes_seen_head_on_go_back_to_the_ball_of_the_foot(rigged):
    # (the glTF rigs put their toe mid-foot: see GLTF_TOES)
    name, points, truth, result, markers = rigged
    errors = _errors(points, truth, result)
    methods = {j["marker"]: j["placement"] for j in result.report.joints}
    # measured 0.01-0.74 %; at the toe's contracted tip they were 0.44-2.09 %
    for toe in ("LeftToeBase", "RightToeBase"):
        assert methods[toe] == "ball-of-foot" and errors[toe] <= 0.9, (toe, errors[toe])


def test_an_unknown_spine_convention_is_refused():
    with pytest.raises(BadInputError, match="spine must be one of middle, back"):
        RigOptions(spine="front")


@pytest.mark.parametrize("rigged", GLTF_TOES, indirect=True)
def test_toe_lies_between_ankle_and_toe_tip_on_gltf_rigs(rigged):
    name, points, truth, result, markers = rigged
    placed = dict(zip(result.marker_names, result.skeleton.positions))
    forward = np.array([1.0, 0, 0]) if name == "cesium_man" else np.array([0, 0, 1.0])
    for side in ("Left", "Right"):
        ankle, toe, tip = truth[f"{side}Foot"], placed[f"{side}ToeBase"], markers[f"{side}ToeBase"]
        assert ankle @ forward < toe @ forward < tip @ forward


def test_hierarchy_is_the_cmu_hierarchy_of_the_marked_joints(rigged):
    name, points, truth, result, markers = rigged
    names, parents = result.marker_names, result.skeleton.parents
    found = {names[j]: (names[p] if p >= 0 else None) for j, p in enumerate(parents)}
    assert found == CMU_PARENTS


def test_contraction_is_reported_and_really_contracted(rigged):
    name, points, truth, result, markers = rigged
    report = result.report.contraction
    assert report["contracted"], report
    assert 1 <= report["iterations"] <= 20
    assert report["area_ratio"] < 0.1
