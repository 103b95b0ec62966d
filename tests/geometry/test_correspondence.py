import numpy as np
import pytest

from kinskel_usd.geometry.contraction import contract
from kinskel_usd.naming import joint_roles
from kinskel_usd.geometry.clicking import markers_seen_from
from kinskel_usd.geometry.correspondence import body_axes, place_joints
from kinskel_usd.geometry.surface import triangulate
from kinskel_usd.sample import sample_humanoid
from shapes import bent_tube, capped_cylinder

UP = np.array([0.0, 1.0, 0.0])


def _surface_point(points, triangles, joint, direction):
    return markers_seen_from(direction, points, triangles, {"j": joint})["j"]


def test_a_marker_anywhere_around_a_straight_limb_gives_the_axis_point():
    points, triangles = capped_cylinder(radius=1.0, length=12.0, rings=60)
    # make the body wider than deep so that front-back is found along z
    points = points * [1.0, 1.0, 0.8]
    contracted = contract(points, triangles).vertices
    joint = np.array([0.0, 6.0, 0.0])
    for direction in ([0, 0, 1.0], [0, 0, -1.0]):
        marker = _surface_point(points, triangles, joint, np.array(direction))
        placed = place_joints(points, triangles, contracted, marker[None], joint_roles(["LeftLeg"]), up=UP)
        assert np.linalg.norm(placed.positions[0] - joint) < 0.05


def _elbow_in_bent_arms(angle):
    """The placed joint and the true one of an elbow marked in the crease of two arms side
    by side (along z), each bent forwards (towards -x) by ``angle``, so that the body is
    thinnest front to back (x) as a body is."""
    arm, triangles, elbow = bent_tube(radius=0.5, length=8.0, angle=angle, rings=80)
    points = np.concatenate([arm + [0, 0, 5], arm - [0, 0, 5]])
    triangles = np.concatenate([triangles, triangles + len(arm)])
    contracted = contract(points, triangles).vertices
    joint = elbow + [0, 0, 5]
    marker = _surface_point(points, triangles, joint, np.array([-1.0, 0, 0]))
    placed = place_joints(points, triangles, contracted, marker[None], joint_roles(["LeftForeArm"]), up=UP)
    return placed, joint


def test_a_marker_in_the_crease_of_a_bent_limb_finds_the_bend():
    placed, joint = _elbow_in_bent_arms(70.0)
    assert placed.methods[0] == "contracted"
    # on the viewing line, inside the tube; contraction cuts the corner of a 70 degree bend,
    # so the joint sits towards the crease, by 0.64 of the radius on the curve and 0.75
    # drawn 0.3 of the way to the middle of the section (measured)
    assert np.allclose(placed.positions[0][1:], joint[1:], atol=1e-9)
    assert np.linalg.norm(placed.positions[0] - joint) < 0.4  # radius 0.5


@pytest.mark.parametrize("angle, within", [(35.0, 0.1), (50.0, 0.2)])
def test_a_milder_bend_is_found_near_the_middle_of_its_section(angle, within):
    placed, joint = _elbow_in_bent_arms(angle)
    # measured 0.08 and 0.18 (0.14 and 0.22 on the curve alone)
    assert np.linalg.norm(placed.positions[0] - joint) < within


def test_body_axes_of_the_humanoid_face_front_and_know_it():
    mesh, markers, _ = sample_humanoid()
    axes = body_axes(mesh.points, UP, joint_roles(markers.names), markers.positions)
    assert axes.facing_known
    assert np.allclose(axes.front, [0, 0, 1], atol=1e-6)
    assert np.allclose(axes.left, [1, 0, 0], atol=1e-6)


def test_facing_falls_back_to_the_feet_without_left_right_sides():
    mesh, markers, _ = sample_humanoid()
    from kinskel_usd.roles import JointRoles

    sideless = JointRoles(joint_roles(markers.names).roles, np.zeros(len(markers), np.int8))
    axes = body_axes(mesh.points, UP, sideless, markers.positions)
    assert axes.facing_known and axes.front[2] > 0.99


def test_the_same_joints_at_any_scale():
    mesh, markers, truth = sample_humanoid()
    triangles, _ = triangulate(mesh.face_counts, mesh.face_indices)
    reference = None
    for scale in (1e-3, 1.0, 1e3):
        points = mesh.points * scale
        contracted = contract(points, triangles).vertices
        placed = place_joints(points, triangles, contracted, markers.positions * scale,
                              joint_roles(markers.names), up=UP)
        if reference is None:
            reference = placed.positions / scale
        else:
            assert np.allclose(placed.positions / scale, reference, atol=1e-4 * 1.75)


def test_markers_seen_from_the_front_lie_on_the_surface_in_front_of_the_joint():
    mesh, markers, truth = sample_humanoid()
    for name, marker in zip(markers.names, markers.positions):
        offset = marker - truth[name]
        assert offset[2] > 0 and np.allclose(offset[:2], 0, atol=1e-9)


def test_place_joints_does_not_modify_inputs():
    points, triangles = capped_cylinder()
    contracted = contract(points, triangles).vertices
    copies = points.copy(), contracted.copy()
    marker = np.array([[0.0, 5.0, 1.0]])
    place_joints(points, triangles, contracted, marker, joint_roles(["LeftLeg"]), up=UP)
    assert np.array_equal(points, copies[0]) and np.array_equal(contracted, copies[1])


def test_far_marker_warns():
    points, triangles = capped_cylinder()
    contracted = contract(points, triangles).vertices
    with pytest.warns(UserWarning, match="away from the surface"):
        place_joints(points, triangles, contracted, np.array([[0.0, 5.0, 4.0]]),
                     joint_roles(["LeftLeg"]), up=UP)


def test_a_marker_put_inside_the_body_is_the_joint_and_one_on_it_is_placed_inside():
    """A marker deep inside (a locator from another rig) stays where it was put, unwarned;
    one on the skin is placed inside, as ever."""
    import warnings

    points, triangles = capped_cylinder()
    contracted = contract(points, triangles).vertices
    inside, skin = np.array([0.3, 5.0, 0.2]), np.array([0.0, 5.0, 1.0])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        placed = place_joints(points, triangles, contracted, np.array([inside, skin]),
                              joint_roles(["LeftLeg", "LeftFoot"]), up=UP)
    assert placed.methods[0] == "inside" and np.array_equal(placed.positions[0], inside)
    assert placed.methods[1] != "inside" and np.linalg.norm(placed.positions[1] - skin) > 0.5


def test_markers_at_the_true_joints_give_the_true_joints():
    """The sample humanoid's true joints given as markers (inside the body) are its rig."""
    from kinskel_usd.model import Markers
    from kinskel_usd.pipeline.rig import rig_mesh

    body, markers, truth = sample_humanoid()
    names = tuple(n for n in markers.names if n in truth)
    rig = rig_mesh(body, Markers(names, np.array([truth[n] for n in names])), up=UP)
    placed = dict(zip(rig.skeleton.names, rig.skeleton.positions))
    assert max(np.linalg.norm(placed[n] - truth[n]) for n in names) < 1e-6


def test_the_ball_of_the_foot_lies_back_from_the_toe_tip_towards_the_ankle():
    from kinskel_usd.geometry.feet import BALL_SHARE, ball_of_the_foot

    entry, back = np.array([0.0, 0.03, 0.25]), np.array([0.0, 0.0, -1.0])
    ankle, tip = np.array([0.1, 0.08, -0.01]), np.array([0.0, 0.03, 0.17])
    ball = ball_of_the_foot((entry, back, 0.3), ankle, tip)
    # on the viewing line, BALL_SHARE of the depth from the ankle to the tip
    assert np.allclose(ball[:2], entry[:2])
    assert np.isclose(ball[2], -0.01 + BALL_SHARE * 0.18)


def test_a_foot_has_a_heel_when_its_sole_reaches_behind_the_ankle():
    from kinskel_usd.geometry.feet import has_heel
    from kinskel_usd.geometry.sample_body import capsule_union, surface_nets

    up, front = np.array([0.0, 1, 0]), np.array([0.0, 0, 1])
    shin = (np.array([0.0, 0.5, 0]), np.array([0.0, 0.08, 0]), 0.05, 0.04)
    foot = (np.array([0.0, 0.08, 0]), np.array([0.0, 0.03, 0.2]), 0.04, 0.03)
    heel = (np.array([0.0, 0.08, 0]), np.array([0.0, 0.035, -0.05]), 0.04, 0.035)
    axes = [np.arange(-0.1, 0.1, 0.01), np.arange(-0.05, 0.6, 0.01), np.arange(-0.15, 0.3, 0.01)]
    for capsules, heeled in (([shin, foot], False), ([shin, foot, heel], True)):
        points, _ = surface_nets(capsule_union(axes, capsules, 0.01),
                                 np.array([axis[0] for axis in axes]), 0.01)
        assert has_heel(points, np.array([0.0, 0.08, 0.0]), up, front) == heeled


def _trunk_flank():
    """A trunk (an elliptic cylinder 4 wide, 1.6 deep, along +Y) and a marker on its left
    flank whose normal is within 15 degrees of the left-right axis."""
    points, triangles = capped_cylinder(radius=1.0, length=6.0, rings=40, segments=96)
    points = points * [2.0, 1.0, 0.8]
    marker = np.array([1.99, 3.0, 0.8 * np.sqrt(1 - (1.99 / 2) ** 2)])
    return points, triangles, contract(points, triangles).vertices, marker


def test_a_shoulder_clicked_on_the_trunks_flank_stays_on_its_side_of_the_midplane():
    points, triangles, contracted, marker = _trunk_flank()
    placed = place_joints(points, triangles, contracted, marker[None], joint_roles(["LeftArm"]),
                          up=UP)
    # along the flank's normal, as far as the midplane (x = 0) and not across the whole
    # trunk: the middle of that stretch (measured x = 0.99; across the trunk, 0.45)
    assert 0.8 < placed.positions[0][0] < 1.2


def test_a_proposed_marker_is_seen_from_the_front_whatever_its_normal():
    points, triangles, contracted, marker = _trunk_flank()
    placed = place_joints(points, triangles, contracted, marker[None], joint_roles(["LeftArm"]),
                          up=UP, from_front=np.array([True]))
    # the front-back line through the marker: the middle of that chord
    np.testing.assert_allclose(placed.positions[0], [1.99, 3.0, 0.0], atol=0.02)


def test_a_toe_joint_slides_to_the_ball_of_the_foot_as_its_line_turns_along_the_foot():
    # no step: a toe's line at a cosine of 0.898 or 0.900 with the foot's curve (the
    # MakeHuman base with and without a prop) had put its joint on the curve's crossing or
    # on the ball of the foot, 0.9-1.4 % of the height apart
    from kinskel_usd.geometry.curve_crossing import ALONG_CURVE, TOE_TIP_FROM, toe_tip_share

    tilts = np.linspace(0.6, 1.0, 401)
    shares = np.array([toe_tip_share(t) for t in tilts])
    assert shares[0] == 0.0 and shares[-1] == 1.0 and np.all(np.diff(shares) >= 0)
    assert np.abs(np.diff(shares)).max() <= 1.01 * 0.001 / (ALONG_CURVE - TOE_TIP_FROM)
    assert toe_tip_share(ALONG_CURVE) == 1.0 and toe_tip_share(TOE_TIP_FROM) == 0.0
    # the base's toe at 0.898 and 0.900 (with a prop and without) takes the ball nearly alike
    assert toe_tip_share(0.898) >= 0.95 and toe_tip_share(0.900) == 1.0
