"""Joints proposed from the shape alone, on generated bodies (no real data needed)."""
import numpy as np
import pytest
import trimesh

from kinskel_usd.errors import NotHumanoidError
from kinskel_usd.geometry.proposal import PROPOSED, propose_joints
from kinskel_usd.geometry.sample_body import (_bones, capsule_union, joint_layout, make_humanoid,
                                              surface_nets)
from kinskel_usd.geometry.surface import triangulate
from kinskel_usd.roles import LEFT, RIGHT

NAMES = ("Hips", "Spine", "Spine1", "Neck", "Head") + tuple(
    side + part for side in ("Left", "Right")
    for part in ("Arm", "ForeArm", "Hand", "UpLeg", "Leg", "Foot", "ToeBase"))


def _turn(degrees, z_up=False):
    a = np.radians(degrees)
    turn = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
    return (np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]], float) @ turn) if z_up else turn


@pytest.fixture(scope="module")
def humanoid():
    body = make_humanoid()
    return body, triangulate(body.face_counts, body.face_indices)[0]


def _capsules(bones, cell=0.02):
    """A closed mesh of tapered capsules ``(a, b, ra, rb)``."""
    ends = np.array([p for a, b, *_ in bones for p in (a, b)])
    lo, hi = ends.min(axis=0) - 0.3, ends.max(axis=0) + 0.3
    axes = [np.arange(lo[i], hi[i], cell) for i in range(3)]
    points, quads = surface_nets(capsule_union(axes, bones, 0.02), lo, cell)
    return points, triangulate(np.full(len(quads), 4), quads.ravel())[0]


@pytest.mark.parametrize("facing, z_up", [(0, False), (90, False), (180, False), (270, False),
                                          (90, True)])
def test_the_generated_humanoid_facing_any_way(humanoid, facing, z_up):
    body, triangles = humanoid
    turn = _turn(facing, z_up)
    up = turn @ [0.0, 1.0, 0.0]
    proposal = propose_joints(body.points @ turn.T, triangles, up)
    assert proposal.front @ (turn @ [0.0, 0.0, 1.0]) > 0.99
    assert proposal.left @ (turn @ [1.0, 0.0, 0.0]) > 0.99
    height = np.ptp(body.points[:, 1])
    error = {n: np.linalg.norm(proposal.positions[k] - turn @ body.joints[n]) / height
             for k, n in enumerate(NAMES)}
    assert max(error.values()) < 0.04, error
    assert np.mean(list(error.values())) < 0.02, error
    assert ((proposal.confidence >= 0) & (proposal.confidence <= 1)).all()
    assert [(r, int(s)) for r, s in zip(proposal.roles.roles, proposal.roles.sides)] == list(PROPOSED)


def test_a_t_pose_and_a_steep_a_pose(humanoid):
    for angle in (0.0, 50.0):
        body = make_humanoid(arm_angle=angle)
        triangles = triangulate(body.face_counts, body.face_indices)[0]
        proposal = propose_joints(body.points, triangles, np.array([0.0, 1.0, 0.0]))
        height = np.ptp(body.points[:, 1])
        for k, name in enumerate(NAMES):
            assert np.linalg.norm(proposal.positions[k] - body.joints[name]) < 0.04 * height, \
                (angle, name)


@pytest.mark.parametrize("lean", [-4.0, 4.0])
def test_a_body_leaning_sideways_keeps_its_trunk_and_its_confidence(humanoid, lean):
    # standing 4 degrees off the stage's up (a scan on a slope): the trunk's joints go on
    # the body's own midplane, and left and right are compared in it. Measured 2026-12-22
    # on the MakeHuman base leaning 5 degrees: trunk 3.03 -> 1.41 % of the height, and 12
    # joints had been named as unsure, none now
    body, triangles = humanoid
    height = np.ptp(body.points[:, 1])
    trunk = []
    for degrees in (0.0, lean):
        a = np.radians(degrees)
        turn = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
        proposal = propose_joints(body.points @ turn.T, triangles, np.array([0.0, 1.0, 0.0]))
        trunk.append(np.mean([np.linalg.norm(proposal.positions[k] - turn @ body.joints[n])
                              for k, n in enumerate(NAMES[:5])]) / height)
    assert trunk[1] < trunk[0] + 0.005, trunk  # measured 1.55 % upright, 1.57 and 1.74 % leaning
    assert proposal.confidence.min() > 0.5, dict(zip(NAMES, np.round(proposal.confidence, 2)))


def test_known_joints_are_kept_and_the_others_no_worse(humanoid):
    body, triangles = humanoid
    up = np.array([0.0, 1.0, 0.0])
    alone = propose_joints(body.points, triangles, up)
    knees = {NAMES.index(n): body.joints[n] for n in ("LeftLeg", "RightLeg")}
    helped = propose_joints(body.points, triangles, up, known=knees)
    for k, position in knees.items():
        assert np.allclose(helped.positions[k], position)
        assert helped.confidence[k] == 1.0
    for k, name in enumerate(NAMES):
        if k not in knees:
            before = np.linalg.norm(alone.positions[k] - body.joints[name])
            after = np.linalg.norm(helped.positions[k] - body.joints[name])
            assert after <= before + 1e-9, name


def test_given_sides_settle_the_facing(humanoid):
    body, triangles = humanoid
    hands = {NAMES.index("LeftHand"): body.joints["LeftHand"],
             NAMES.index("RightHand"): body.joints["RightHand"]}
    proposal = propose_joints(body.points, triangles, np.array([0.0, 1.0, 0.0]), known=hands)
    assert proposal.front @ [0, 0, 1] > 0.99


@pytest.mark.parametrize("shape, part", [("sphere", None), ("box", None), ("four legs", "leg"),
                                         ("one arm", "arm"), ("sitting", "leg")])
def test_what_is_not_a_standing_humanoid_is_refused(shape, part):
    joints = joint_layout()
    bones = list(_bones(joints, 1.0))
    if shape == "sphere":
        mesh = trimesh.creation.icosphere(subdivisions=3, radius=0.8)
        points, triangles = np.asarray(mesh.vertices), np.asarray(mesh.faces)
    elif shape == "box":
        mesh = trimesh.creation.box(extents=(0.5, 1.8, 0.3))
        points, triangles = np.asarray(mesh.vertices), np.asarray(mesh.faces)
    elif shape == "four legs":  # a quadruped: a level trunk on four legs, a head in front
        body = [np.array([0, 0.8, -0.5]), np.array([0, 0.8, 0.5])]
        legs = [(np.array([x, 0.8, z]), np.array([x, 0.0, z]), 0.07, 0.05)
                for x in (-0.18, 0.18) for z in (-0.45, 0.45)]
        points, triangles = _capsules([(*body, 0.2, 0.2), *legs,
                                       (np.array([0, 0.9, 0.5]), np.array([0, 1.1, 0.85]), 0.1, 0.12)])
    elif shape == "one arm":
        points, triangles = _capsules([b for b in bones if not (b[0][0] > 0.15 and b[0][1] > 0.9
                                                                and b[1][1] < 1.45)])
    else:  # sitting: thighs level, shins down from the knees
        moved = dict(joints)
        for side in ("Left", "Right"):
            hip = joints[f"{side}UpLeg"]
            knee = hip + [0, 0, 0.42]
            shift = knee - joints[f"{side}Leg"]
            moved[f"{side}Leg"] = knee
            for below in ("Foot", "ToeBase", "ToeEnd"):
                moved[f"{side}{below}"] = joints[f"{side}{below}"] + shift * [1, 0, 1]
        points, triangles = _capsules(list(_bones(moved, 1.0)))
    with pytest.raises(NotHumanoidError) as refused:
        propose_joints(points, triangles, np.array([0.0, 1.0, 0.0]))
    assert refused.value.part == part or part is None
    assert "found" in str(refused.value)
    assert "arms raised" not in str(refused.value)  # said only of hands at the head's height


def test_sides_are_the_characters_own(humanoid):
    body, triangles = humanoid
    proposal = propose_joints(body.points, triangles, np.array([0.0, 1.0, 0.0]))
    for k, (role, side) in enumerate(PROPOSED):
        if side == LEFT:
            assert proposal.positions[k][0] > 0, role
        elif side == RIGHT:
            assert proposal.positions[k][0] < 0, role



def test_an_arm_passes_over_the_trunk_where_the_trunk_is_below_it():
    # a T: a trunk of radius 2 (x from -2 to 2) up to y = 10, an arm along x at y = 8 out
    # to x = 10; the arm's path from its tip inwards is over the trunk from x = 2 on
    from kinskel_usd.geometry.arms import over_the_trunk
    from kinskel_usd.geometry.limbs import LimbPath
    from kinskel_usd.geometry.rays import RayCaster
    from shapes import capped_cylinder

    trunk, trunk_triangles = capped_cylinder(2.0, 10.0, rings=30, segments=48)
    arm, arm_triangles = capped_cylinder(0.5, 9.0, rings=30, segments=16)
    arm = arm[:, [1, 0, 2]] + [1.0, 8.0, 0.0]  # along +x from x = 1 to 10
    arm_triangles = arm_triangles[:, [0, 2, 1]] + len(trunk)  # swapping axes flips them
    rays = RayCaster(np.vstack([trunk, arm]), np.vstack([trunk_triangles, arm_triangles]))
    x = np.linspace(9.8, 0.0, 50)
    points = np.column_stack([x, np.full_like(x, 8.0), np.zeros_like(x)])
    path = LimbPath(points, 9.8 - x, np.tile([-1.0, 0, 0], (50, 1)), np.full(50, 0.5))
    reach = over_the_trunk(path, rays, np.array([0.0, 1.0, 0.0]), 10.0, start=1.0)
    step = 9.8 / 49
    assert abs(reach - (9.8 - 2.0)) <= step / 16 + 1e-9
    # a path that stops short of the trunk (an arm hanging free of it) never passes over it
    short = LimbPath(points[:35], path.arc[:35], path.tangents[:35], path.clearance[:35])
    assert x[34] > 2.0
    assert over_the_trunk(short, rays, np.array([0.0, 1.0, 0.0]), 10.0, start=1.0) is None
