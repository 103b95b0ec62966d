import numpy as np
import pytest

from kinskel_usd.geometry.humanoid_tree import (attach_unplaced, named_parents, tree_faults)
from kinskel_usd.naming import joint_roles

UP = np.array([0.0, 1.0, 0.0])


def _parents_by_name(names, parents):
    return {n: (names[p] if p >= 0 else None) for n, p in zip(names, parents)}


def test_names_give_the_humanoid_tree_whatever_the_positions():
    from realdata import CMU_PARENTS

    names = list(CMU_PARENTS)
    # every joint at one point: nothing but the names can give the tree
    parents, root = named_parents(joint_roles(names), np.zeros((len(names), 3)), UP)
    got = _parents_by_name(names, parents)
    assert names[root] == "Hips"
    for name, parent in CMU_PARENTS.items():
        if name not in ("Spine1",):  # two spine joints at one point: either order
            assert got[name] == parent or {got[name], parent} <= {"Spine", "Spine1"}, name


def test_joints_of_one_role_chain_outward_and_missing_roles_are_skipped():
    names = ["Hips", "Spine2", "Spine", "Neck", "LeftArm", "LeftHand", "LeftUpLeg", "LeftFoot",
             "LeftToe", "LeftToeBase"]
    positions = np.array([[0, 1, 0], [0, 1.4, 0], [0, 1.15, 0], [0, 1.5, 0], [0.2, 1.4, 0],
                          [0.6, 1.4, 0], [0.1, 0.95, 0], [0.1, 0.1, 0], [0.1, 0, 0.2],
                          [0.1, 0, 0.1]], float)
    parents, root = named_parents(joint_roles(names), positions, UP)
    got = _parents_by_name(names, parents)
    assert got == {"Hips": None, "Spine": "Hips", "Spine2": "Spine", "Neck": "Spine2",
                   "LeftArm": "Spine2", "LeftHand": "LeftArm", "LeftUpLeg": "Hips",
                   "LeftFoot": "LeftUpLeg", "LeftToeBase": "LeftFoot",
                   "LeftToe": "LeftToeBase"}


def test_joints_without_a_role_hang_by_contact_and_never_across_sides():
    names = ["Hips", "LeftUpLeg", "RightUpLeg", "LeftTail", "Prop"]
    roles = joint_roles(names)
    assert roles.roles[3] is None and roles.sides[3] == 1
    positions = np.array([[0, 1, 0], [0.1, 0.9, 0], [-0.1, 0.9, 0], [-0.08, 0.8, -0.1],
                          [0, 1.2, 0.3]], float)
    parents, root = named_parents(roles, positions, UP)
    placed = parents >= 0
    placed[root] = True
    links = np.zeros((5, 5), bool)
    for a, b in ((0, 1), (0, 2), (3, 2), (3, 1)):
        links[a, b] = links[b, a] = True
    with pytest.warns(UserWarning, match="'Prop' hangs from 'Hips'"):
        got = attach_unplaced(parents, placed, positions, links, roles, names)
    # the left tail touches both thighs and is nearer the right one, but it is a left joint
    assert names[got[3]] == "LeftUpLeg"
    assert names[got[4]] == "Hips"


def test_faults_name_what_no_rig_does():
    names = ["Hips", "Spine1", "LeftArm", "LeftForeArm", "RightUpLeg", "RightLeg", "LeftUpLeg"]
    roles = joint_roles(names)
    good = np.array([-1, 0, 1, 2, 0, 4, 0])
    assert tree_faults(good, roles) == []
    cases = {(3, 5): "one side", (2, 4): "one side", (3, 6): "arm hangs from a leg", (5, 1): "leg hangs from the spine",
             (6, 4): "one side hangs from the other", (6, 3): "leg hangs from the arm"}
    for (child, parent), what in cases.items():
        bad = good.copy()
        bad[child] = parent
        faults = tree_faults(bad, roles)
        assert faults and faults[0][:2] == (child, parent) and what in faults[0][2]
    # a spine joint at the root stands for a pelvis nobody marked
    assert tree_faults(np.array([-1, 0, 0]), joint_roles(["Spine", "LeftUpLeg", "RightUpLeg"])) == []



def test_unnamed_joints_get_roles_from_the_midline_and_touching_clusters():
    from types import SimpleNamespace

    from kinskel_usd.geometry.humanoid_roles import humanoid_roles

    # a trunk of four, one leg of two and one arm of three on the left; the hand hangs
    # beside the knee, nearer it than to the elbow: only contact tells them apart
    positions = np.array([[0, 1.0, 0], [0, 1.3, 0], [0, 1.5, 0], [0, 1.65, 0], [0.1, 0.95, 0],
                          [0.1, 0.5, 0], [0.2, 1.4, 0], [0.25, 0.9, 0], [0.15, 0.55, 0.1]], float)
    links = np.zeros((9, 9), bool)
    for a, b in ((0, 1), (1, 2), (2, 3), (0, 4), (4, 5), (1, 6), (6, 7), (7, 8)):
        links[a, b] = links[b, a] = True
    vertices = np.array([[-0.4, 0, 0], [0.4, 1.8, 0]], float)
    axes = SimpleNamespace(up=np.array([0, 1.0, 0]), left=np.array([1.0, 0, 0]))
    roles, unplaced = humanoid_roles(positions, links, vertices, axes)
    assert unplaced == []
    assert roles.roles == ("pelvis", "spine", "neck", "head", "thigh", "shin", "upper_arm",
                           "forearm", "hand")
    assert roles.sides.tolist() == [0, 0, 0, 0, 1, 1, 1, 1, 1]
    links[7, 8] = links[8, 7] = False  # the hand on a part of its own
    roles, unplaced = humanoid_roles(positions, links, vertices, axes)
    assert roles is None and unplaced == [8]


def test_a_link_is_questioned_only_where_both_clusters_have_vertices():
    from kinskel_usd.geometry.humanoid_tree import named_link_gaps

    # vertices of joint 1 (the child) beside those of joint 2; joint 0, its named parent,
    # got no vertex of its own (a coarse mesh) or, second, a cluster far off
    vertices = np.array([[0.0, 0, 0], [0.1, 0, 0], [0.2, 0, 0], [0.3, 0, 0], [5.0, 0, 0]])
    positions = np.array([[4.9, 0, 0], [0.05, 0, 0], [0.25, 0, 0]])
    parents, named = np.array([-1, 0, 0]), np.ones(3, dtype=bool)
    links = np.zeros((3, 3), dtype=bool)
    empty_parent = np.array([1, 1, 2, 2, 2])
    assert named_link_gaps(vertices, empty_parent, links, positions, parents, named) == []
    far_parent = np.array([1, 1, 2, 2, 0])  # both children lie by each other, far from it
    assert {(c, p) for c, p, _ in named_link_gaps(vertices, far_parent, links, positions, parents,
                                                  named)} == {(1, 0), (2, 0)}
