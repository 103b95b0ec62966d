import numpy as np
import pytest

from kinskel_usd.errors import BadInputError
from kinskel_usd.model import Skeleton, SkinWeights
from kinskel_usd.skeleton_tree import (checked_parents, children_lists, forward_kinematics,
                                       local_from_world, reindexed, subtree_sizes,
                                       topological_order)

#        0
#       / \
#      1   2
#     / \
#    3   4
PARENTS = np.array([-1, 0, 0, 1, 1])


def _turn(degrees, offset):
    c, s = np.cos(np.radians(degrees)), np.sin(np.radians(degrees))
    m = np.eye(4)
    m[:3, :3] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
    m[:3, 3] = offset
    return m


def test_children_order_and_sizes():
    assert children_lists(PARENTS) == [[1, 2], [3, 4], [], [], []]
    assert topological_order(PARENTS).tolist() == [0, 1, 2, 3, 4]
    assert subtree_sizes(PARENTS).tolist() == [5, 3, 1, 1, 1]


def test_topological_order_of_an_unordered_tree_and_a_forest():
    parents = np.array([2, -1, 1, 0])  # 1 -> 2 -> 0 -> 3
    order = topological_order(parents)
    assert order.tolist() == [1, 2, 0, 3]
    ordered = reindexed(parents, order)
    assert ordered.tolist() == [-1, 0, 1, 2]
    forest = np.array([-1, 0, -1, 2])
    assert topological_order(forest).tolist() == [0, 1, 2, 3]
    assert topological_order(forest, 2).tolist() == [2, 3]


def test_forward_kinematics_and_its_inverse_agree():
    local = np.stack([_turn(10 * j + 5, [j, 1.0, 0.5]) for j in range(5)])
    world = forward_kinematics(local, PARENTS)
    # joint 4 by hand: root . joint 1 . joint 4
    assert np.allclose(world[4], local[0] @ local[1] @ local[4])
    assert np.allclose(local_from_world(world, PARENTS), local)
    batched = forward_kinematics(np.stack([local, local]), PARENTS)
    assert batched.shape == (2, 5, 4, 4) and np.allclose(batched[1], world)


@pytest.mark.parametrize("parents, message", [
    ([1, -1], "comes before its parent"),
    ([-1, 5], "outside -1..1"),
    ([-1, -3], "outside"),
    ([[-1, 0]], "1-D"),
    ([-1.0, 0.5], "1-D array of joint indices"),
])
def test_bad_parents_are_refused_with_what_is_wrong(parents, message):
    with pytest.raises(BadInputError, match=message):
        checked_parents(parents)


def test_skeleton_checks_its_shapes_and_parents_on_construction():
    binds = np.tile(np.eye(4), (2, 1, 1))
    with pytest.raises(BadInputError, match="comes before its parent"):
        Skeleton(("A", "B"), [1, -1], binds)
    with pytest.raises(BadInputError, match="3 parents for 2 joints"):
        Skeleton(("A", "B"), [-1, 0, 1], binds)
    with pytest.raises(BadInputError, match=r"\(2, 4, 4\)"):
        Skeleton(("A", "B"), [-1, 0], np.eye(4))
    skeleton = Skeleton(["A", "B"], [-1, 0], binds)
    assert skeleton.names == ("A", "B") and skeleton.parents.dtype == np.int64


def test_skin_weights_check_their_shapes():
    with pytest.raises(BadInputError, match="must both be"):
        SkinWeights(np.zeros((3, 2), int), np.ones((3, 1)))
    with pytest.raises(BadInputError, match="negative"):
        SkinWeights(np.array([[-1]]), np.ones((1, 1)))
    with pytest.raises(BadInputError, match="not finite"):
        SkinWeights(np.zeros((1, 1), int), np.array([[np.nan]]))
    assert SkinWeights(np.zeros((2, 1), np.int32), np.ones((2, 1))).indices.dtype == np.int64
