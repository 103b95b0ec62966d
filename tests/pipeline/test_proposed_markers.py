"""The rig from markers proposed from the mesh alone, on every body with ground truth.

Figures are % of the body's height against the body's own rig; limbs are shoulders to
toes. The bounds are what the proposal measures (benchmarks/bench_propose.py) with a small
margin, so a change that makes any body worse fails; the issue's goals that are not met
yet are listed in the README.
"""
import warnings

import numpy as np
import pytest

from kinskel_usd import naming
from kinskel_usd.geometry.clicking import markers_seen_from
from kinskel_usd.geometry.proposal import PROPOSED
from kinskel_usd.model import Markers, PolygonMesh
from kinskel_usd.options import RigOptions
from kinskel_usd.pipeline.proposal import PROPOSED_NAMES
from kinskel_usd.pipeline.rig import rig_mesh
from kinskel_usd.sample import sample_humanoid
from realdata import BODIES, CMU_PARENTS, LIMBS, SPINE, TRUNK, body, character

NONE = Markers((), np.zeros((0, 3)))
#: body -> (limbs mean, limbs worst, trunk mean) measured facing +Z, % of height (2026-12-24,
#: proposed on three voxel grids)
MEASURED = {
    "mh_base_neutral": (1.06, 1.81, 1.32), "mh_male_young_average": (1.33, 2.55, 1.87),
    "mh_female_young_average": (0.69, 1.00, 1.33), "mh_female_young_athletic": (0.80, 1.14, 1.24),
    "cesium_man": (2.06, 4.42, 2.50), "rigged_figure": (2.61, 3.28, 3.76),
    "quaternius_male": (1.39, 2.33, 2.30), "generated": (0.82, 1.50, 1.23),
}


def _subject(name):
    """``(mesh, truth)`` facing +Z with +Y up."""
    if name == "generated":
        mesh, _, truth = sample_humanoid()
        return mesh, truth
    if name in BODIES:
        points, triangles, truth, front = body(name)
        if front[0] > 0.5:  # Cesium Man faces +X: turn it to face +Z
            turn = np.array([[0.0, 0, -1], [0, 1, 0], [1, 0, 0]])
            points, truth = points @ turn.T, {k: turn @ v for k, v in truth.items()}
    else:
        points, triangles, truth = character(name)
    return PolygonMesh(points, np.full(len(triangles), 3), triangles.ravel(), name=name), truth


def _rig(mesh, truth, turn=np.eye(3), markers=NONE, propose="auto"):
    up = turn @ [0.0, 1.0, 0.0]
    turned = PolygonMesh(mesh.points @ turn.T, mesh.face_counts, mesh.face_indices, mesh.name)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = rig_mesh(turned, Markers(markers.names, markers.positions @ turn.T), up=up,
                          options=RigOptions(spine=SPINE.get(mesh.name, "middle"),
                                             propose=propose))
    height = np.ptp(mesh.points[:, 1])
    placed = dict(zip(result.marker_names, result.skeleton.positions @ turn))
    error = {n: 100 * np.linalg.norm(placed[n] - truth[n]) / height for n in placed if n in truth}
    parents = {result.marker_names[j]: (result.marker_names[p] if p >= 0 else None)
               for j, p in enumerate(result.skeleton.parents)}
    return result, error, parents, [str(w.message) for w in caught]


def _figures(error):
    limbs = [e for n, e in error.items() if n in LIMBS]
    return np.mean(limbs), max(limbs), np.mean([e for n, e in error.items() if n in TRUNK])


def test_the_proposed_names_have_the_proposed_roles():
    roles = naming.joint_roles(PROPOSED_NAMES)
    assert list(zip(roles.roles, map(int, roles.sides))) == list(PROPOSED)


@pytest.mark.parametrize("name", sorted(MEASURED))
def test_every_body_rigged_from_proposed_markers_alone(name):
    mesh, truth = _subject(name)
    result, error, parents, caught = _rig(mesh, truth)
    assert set(result.marker_names) == set(PROPOSED_NAMES)
    assert {j["source"] for j in result.report.joints} == {"auto"}
    # none is named as unsure: their feet had been (confidence 0.40-0.49, on 16 of the 40
    # rigs of these bodies in five facings) where the ankles are among the best joints
    assert not [w for w in caught if "low confidence" in w], caught
    assert parents == {n: CMU_PARENTS[n] for n in PROPOSED_NAMES}
    mean, worst, trunk = _figures(error)
    limit_mean, limit_worst, limit_trunk = MEASURED[name]
    assert mean <= limit_mean + 0.3 and worst <= limit_worst + 0.6 and trunk <= limit_trunk + 0.5, \
        {n: round(e, 2) for n, e in error.items()}


def _turn(degrees, z_up=False):
    a = np.radians(degrees)
    turn = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
    return (np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]], float) @ turn) if z_up else turn


@pytest.mark.parametrize("name", ["mh_base_neutral", "quaternius_male"])
@pytest.mark.parametrize("facing, z_up", [(90, False), (180, False), (270, False), (90, True)])
def test_any_facing_and_a_z_up_stage_give_the_same_rig(name, facing, z_up):
    mesh, truth = _subject(name)
    _, error, parents, _ = _rig(mesh, truth, _turn(facing, z_up))
    assert parents == {n: CMU_PARENTS[n] for n in PROPOSED_NAMES}
    mean, worst, trunk = _figures(error)
    limit_mean, limit_worst, limit_trunk = MEASURED[name]
    # the voxels are axis-aligned, so turning the body changes them: measured, the
    # MakeHuman base's worst is 1.81 % facing +Z, 1.83 % facing -Z (on one voxel grid, 1.98
    # and 2.98 %, a shoulder)
    assert mean <= limit_mean + 0.5 and worst <= limit_worst + 1.4 and trunk <= limit_trunk + 0.8


@pytest.mark.parametrize("name", ["mh_base_neutral", "mh_female_young_average"])
def test_a_body_with_its_crown_open_is_rigged_from_proposals_alone(name):
    # a scan without the top of its head: the triangles over 94 % of the height removed.
    # Its holes are capped before the body is made a solid: the outside had flowed in
    # through the crown, and the female was refused (no neck found). Measured: limbs
    # 1.35 / 0.75 %, trunk 1.54 / 1.58 %
    mesh, truth = _subject(name)
    triangles = mesh.face_indices.reshape(-1, 3)
    heights = mesh.points[:, 1]
    cut = heights.max() - 0.06 * np.ptp(heights)
    kept = triangles[mesh.points[triangles][:, :, 1].min(axis=1) <= cut]
    crownless = PolygonMesh(mesh.points, np.full(len(kept), 3), kept.ravel(), name=name)
    _, error, parents, _ = _rig(crownless, truth)
    assert parents == {n: CMU_PARENTS[n] for n in PROPOSED_NAMES}
    mean, worst, trunk = _figures(error)
    limit_mean, limit_worst, limit_trunk = MEASURED[name]
    assert mean <= limit_mean + 0.5 and worst <= limit_worst + 1.0 and trunk <= limit_trunk + 0.5, \
        {n: round(e, 2) for n, e in error.items()}


@pytest.mark.parametrize("gap", [0.0, 0.02])
@pytest.mark.parametrize("arm_angle", [0.0, 45.0])
def test_a_mannequin_of_separate_segments_is_rigged_from_proposals_alone(gap, arm_angle):
    # 16 closed segments, touching or 2 cm apart: the voxels close the gaps into one body.
    # Measured: limbs 0.53-0.99 %, worst 1.38-2.31 %, trunk 1.33-1.73 % (its hips 2.9-3.6 %)
    from kinskel_usd.geometry.sample_characters import make_segmented_mannequin
    from kinskel_usd.sample import marked_body

    mesh, _, truth = marked_body(make_segmented_mannequin(arm_angle=arm_angle, gap=gap),
                                 "mannequin")
    result, error, parents, _ = _rig(mesh, truth)
    assert parents == {n: CMU_PARENTS[n] for n in PROPOSED_NAMES}
    mean, worst, trunk = _figures(error)
    assert mean <= 1.3 and worst <= 2.6 and trunk <= 2.2, {n: round(e, 2) for n, e in error.items()}


@pytest.mark.parametrize("arm_angle", [0.0, 45.0])
def test_a_skirt_hiding_the_crotch_gets_hips_from_proportion_and_named_as_unsure(arm_angle):
    # the legs' paths meet in the skirt's solid and the first surface over the floor is its
    # hem: the hips had been 7.2-7.4 % of the height low, limbs 2.32-2.66 %, trunk 3.2-3.4 %,
    # at full confidence. Measured now: limbs 1.27 / 0.84 %, worst 2.63 / 1.62 %
    from kinskel_usd.geometry.sample_characters import make_skirted_humanoid
    from kinskel_usd.sample import marked_body

    mesh, _, truth = marked_body(make_skirted_humanoid(arm_angle=arm_angle), "skirt")
    _, error, parents, caught = _rig(mesh, truth)
    mean, worst, trunk = _figures(error)
    assert parents == {n: CMU_PARENTS[n] for n in PROPOSED_NAMES}
    assert mean <= 1.5 and worst <= 4.0 and trunk <= 2.0, error
    unsure = [w for w in caught if "low confidence" in w]
    assert unsure and "LeftUpLeg" in unsure[0] and "RightUpLeg" in unsure[0], caught


def test_arms_held_against_the_body_are_refused_naming_them():
    # 80 degrees below horizontal, the arms' paths join the trunk at the elbows: proposed
    # anyway (confidence 0.06), the arms were 13.6 % of the height off, 28 % at worst
    from kinskel_usd.errors import NotHumanoidError
    from kinskel_usd.geometry.sample_body import make_humanoid

    body = make_humanoid(arm_angle=80.0)
    mesh = PolygonMesh(body.points, body.face_counts, body.face_indices, name="arms down")
    with pytest.raises(NotHumanoidError) as refused, warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rig_mesh(mesh, NONE)
    message = str(refused.value)
    assert message.startswith("arms down: cannot propose markers for LeftArm, LeftForeArm"), message
    assert "RightArm" in message and "--propose missing" in message


@pytest.mark.parametrize("arm_angle", [-30.0, -15.0])
def test_arms_raised_above_horizontal_are_refused_saying_so(arm_angle):
    """Hands raised to the head's height are not taken for arms beside the trunk; the
    refusal says the arms may be raised, and which poses proposing takes."""
    from kinskel_usd.errors import NotHumanoidError
    from kinskel_usd.geometry.sample_body import make_humanoid

    body = make_humanoid(arm_angle=arm_angle)
    mesh = PolygonMesh(body.points, body.face_counts, body.face_indices, name="arms up")
    with pytest.raises(NotHumanoidError) as refused, warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rig_mesh(mesh, NONE)
    message = str(refused.value)
    assert "found 0 arms beside the trunk" in message and "arms raised" in message, message
    assert "\n" not in message


def test_the_robot_is_refused_naming_what_was_not_found_and_rigged_once_those_are_clicked():
    # its head is two fifths of its height and its arms hang forwards: the proposal found no
    # neck and arms that are no mirror images (confidence 0.00); rigged from them anyway, its
    # limbs were 8.2 % of the height off, its neck 30 %
    from kinskel_usd.errors import NotHumanoidError

    mesh, truth = _subject("robot_expressive")
    with pytest.raises(NotHumanoidError) as refused:
        _rig(mesh, truth)
    message = str(refused.value)
    assert "\n" not in message and "--markers FILE.json --propose missing" in message
    lost = message.split("cannot propose markers for ")[1].split(": not found")[0].split(", ")
    assert {"Neck", "Head", "LeftArm", "RightArm"} <= set(lost) <= set(PROPOSED_NAMES), message
    assert "Spine" not in lost and "Spine1" not in lost  # taken from the neck, once clicked
    # clicked (those its rig has: no toes), the rest is proposed around them: measured
    # limbs 1.30 % mean, trunk 4.2 % (its hips and spine, in a pelvis a sixth of the height)
    triangles = mesh.face_indices.reshape(-1, 3)
    clicked = markers_seen_from(np.array([0.0, 0.0, 1.0]), mesh.points, triangles,
                                {n: truth[n] for n in lost if n in truth})
    _, error, parents, _ = _rig(mesh, truth, propose="missing",
                                markers=Markers(tuple(clicked), np.array(list(clicked.values()))))
    assert parents == {n: CMU_PARENTS[n] for n in PROPOSED_NAMES}
    # the head and the arms' ends where clicked (the robot's elbows, knees and feet are off
    # where clicked as well, in accuracy.py: its left elbow 3.5 %)
    assert all(error[n] <= 1.0 for n in ("Neck", "Head", "LeftArm", "RightArm", "LeftHand",
                                         "RightHand")), error
    assert np.mean([e for n, e in error.items() if n in LIMBS]) <= 2.5, error


@pytest.mark.parametrize("facing, z_up", [(90, False), (180, False), (270, False), (90, True)])
def test_the_robot_neck_is_not_found_facing_any_way(facing, z_up):
    # its crown lies outside its head's parts, and its face plate is a part of its own a
    # fraction of a voxel in front of the head: measured in voxels at the crown and on the
    # plate alone below it, the head had seemed to narrow into a neck, taken with full
    # confidence 30 % of the height off (facing +Z, +X and on a Z-up stage)
    from kinskel_usd.errors import NotHumanoidError

    mesh, truth = _subject("robot_expressive")
    with pytest.raises(NotHumanoidError) as refused:
        _rig(mesh, truth, _turn(facing, z_up))
    lost = str(refused.value).split("cannot propose markers for ")[1].split(": not found")[0]
    assert {"Neck", "Head"} <= set(lost.split(", ")), str(refused.value)


def test_knees_given_stay_where_the_user_put_them_and_the_rest_is_no_worse():
    mesh, truth = _subject("mh_base_neutral")
    triangles = mesh.face_indices.reshape(-1, 3)
    knees = markers_seen_from(np.array([0.0, 0, 1]), mesh.points, triangles,
                              {n: truth[n] for n in ("LeftLeg", "RightLeg")})
    given = Markers(tuple(knees), np.array(list(knees.values())))
    result, error, parents, _ = _rig(mesh, truth, markers=given)
    _, alone, _, _ = _rig(mesh, truth)
    sources = {j["marker"]: j["source"] for j in result.report.joints}
    assert sources["LeftLeg"] == sources["RightLeg"] == "user"
    assert sum(s == "auto" for s in sources.values()) == 17
    clicked = markers_seen_from(np.array([0.0, 0, 1]), mesh.points, triangles,
                                {n: truth[n] for n in PROPOSED_NAMES})
    _, by_hand, _, _ = _rig(mesh, truth, markers=Markers(tuple(clicked),
                                                          np.array(list(clicked.values()))))
    for knee in ("LeftLeg", "RightLeg"):  # placed inside from the user's marker, as always
        assert abs(error[knee] - by_hand[knee]) < 0.1, (error[knee], by_hand[knee])
    for name in PROPOSED_NAMES:
        if name not in knees:
            assert error[name] <= alone[name] + 0.05, name


def test_knees_and_elbows_on_straight_limbs():
    # the generated humanoid's limbs are exactly straight: no bend shows where the joints
    # are. Measured: elbows 1.30 %, knees 0.59 % of the height from the exact joints.
    mesh, truth = _subject("generated")
    _, error, _, _ = _rig(mesh, truth)
    joints = [side + joint for side in ("Left", "Right") for joint in ("Leg", "ForeArm")]
    assert max(error[n] for n in joints) <= 1.5, {n: round(error[n], 2) for n in joints}


@pytest.mark.parametrize("name", ["mh_base_neutral", "generated"])
def test_a_body_turned_any_angle_about_up_gets_the_same_proposals(name):
    # measured: the MakeHuman base 1.24 % at 0, 20, 35 and 60 degrees; before the body's
    # centre was its centre of volume, 1.21 % facing +Z and 2.35 % (its hips 7 % low)
    # turned 20 degrees
    mesh, truth = _subject(name)
    means = []
    for degrees in (0, 20, 35, 60):
        _, error, parents, _ = _rig(mesh, truth, _turn(degrees))
        assert parents == {n: CMU_PARENTS[n] for n in PROPOSED_NAMES}
        means.append(_figures(error)[0])
    assert max(means) - min(means) <= 0.3, means



@pytest.mark.parametrize("name", ["mh_male_young_average", "quaternius_male"])
def test_proposals_do_not_hang_on_where_the_voxel_grid_lies(name):
    # the proposed joints themselves, the grid started a quarter, a half and three quarters
    # of a cell further out. Measured 2026-12-22, limbs mean / worst: the male 1.73-2.02 /
    # 2.8-3.2 %, Quaternius 1.45-2.11 / 2.3-3.9 %; before the shoulder was found on the
    # surface, 1.69-2.56 / 2.7-5.0 % and 1.44-4.07 / 2.3-9.6 % (an arm's clearance on the
    # voxels moved in whole steps)
    from kinskel_usd.geometry.proposal import propose_joints

    mesh, truth = _subject(name)
    triangles = mesh.face_indices.reshape(-1, 3)
    height = np.ptp(mesh.points[:, 1])
    for offset in (0.0, 0.25, 0.5, 0.75):
        found = propose_joints(mesh.points, triangles, np.array([0.0, 1.0, 0.0]),
                               grid_offset=offset)
        limbs = [100 * np.linalg.norm(found.positions[k] - truth[n]) / height
                 for k, n in enumerate(PROPOSED_NAMES) if n in LIMBS]
        assert np.mean(limbs) <= 2.2 and max(limbs) <= 4.0, (offset, np.round(limbs, 2))


def _proposed_on_four_grids(name):
    """``(proposals (4, 19, 3), truth, height)``: the body's proposed joints, the first grid
    started 0, 1/4, 1/2 and 3/4 of a cell further out."""
    from kinskel_usd.geometry.proposal import propose_joints

    mesh, truth = _subject(name)
    triangles = mesh.face_indices.reshape(-1, 3)
    found = [propose_joints(mesh.points, triangles, np.array([0.0, 1.0, 0.0]), grid_offset=offset)
             for offset in (0.0, 0.25, 0.5, 0.75)]
    return np.array([f.positions for f in found]), truth, np.ptp(mesh.points[:, 1])


@pytest.mark.parametrize("name", ["mh_base_neutral", "mh_male_young_average", "quaternius_male"])
def test_each_proposed_joint_stays_put_wherever_the_voxel_grid_lies(name):
    # proposed on three grids a third of a cell apart and taken where they agree. Measured
    # 2026-12-24, the farthest joint from its mean over the four offsets: the base 0.83 %,
    # the male 0.58 %, Quaternius 0.69 % of the height; on one grid, 1.24 % (a foot), 1.22 %
    # and 1.30 % (an arm)
    proposals, _, height = _proposed_on_four_grids(name)
    spread = np.linalg.norm(proposals - proposals.mean(axis=0), axis=2).max(axis=0) / height
    worst = int(np.argmax(spread))
    assert spread[worst] <= 0.01, (PROPOSED_NAMES[worst], round(100 * spread[worst], 2))


def test_legs_a_voxel_apart_do_not_lower_the_hips_below_the_crotch():
    # the Rigged Figure's thighs are about a voxel apart: on most grids the solid joined them
    # below the crotch and the legs' paths met there. Measured 2026-12-24, the thighs' worst
    # over four grid offsets 3.03 % of the height (its rig puts them 1.5 % below the
    # crotch), where they had been 6.58 % off (the hips 3-7 % low on three offsets of four)
    proposals, truth, height = _proposed_on_four_grids("rigged_figure")
    for name in ("LeftUpLeg", "RightUpLeg"):
        off = np.linalg.norm(proposals[:, PROPOSED_NAMES.index(name)] - truth[name], axis=1)
        assert off.max() <= 0.04 * height, (name, np.round(100 * off / height, 2))


@pytest.mark.parametrize("facing, z_up", [(0, False), (180, False), (270, False), (90, True)])
def test_the_makehuman_male_within_the_goal_facing_any_way(facing, z_up):
    # measured 2026-12-22: limbs 1.30-1.43 % over the five facings; facing -Z it was 1.55 %
    # at the start of the day and 1.63 % before the hips were checked against the crotch
    # (its hips 2.4 % low)
    mesh, truth = _subject("mh_male_young_average")
    _, error, parents, _ = _rig(mesh, truth, _turn(facing, z_up))
    assert parents == {n: CMU_PARENTS[n] for n in PROPOSED_NAMES}
    mean, worst, trunk = _figures(error)
    assert mean <= 1.5 and worst <= 4.0 and trunk <= 3.0, {n: round(e, 2) for n, e in error.items()}
