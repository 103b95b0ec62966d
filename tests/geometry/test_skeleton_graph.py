import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from kinskel_usd.geometry.contraction import contract
from kinskel_usd.geometry.correspondence import place_joints
from kinskel_usd.geometry.skeleton_graph import (cluster_links, connect_components,
                                                 joint_clusters, joint_tree, root_joint)
from kinskel_usd.skeleton_tree import topological_order
from kinskel_usd.geometry.surface import triangulate, unique_edges
from kinskel_usd.naming import joint_roles
from kinskel_usd.roles import JointRoles
from kinskel_usd.sample import sample_humanoid


def test_clusters_are_contiguous_on_the_mesh_and_linked_like_a_body():
    mesh, markers, _ = sample_humanoid()
    triangles, _ = triangulate(mesh.face_counts, mesh.face_indices)
    contracted = contract(mesh.points, triangles).vertices
    placed = place_joints(mesh.points, triangles, contracted, markers.positions,
                          joint_roles(markers.names),
                          up=np.array([0, 1.0, 0]))
    labels = joint_clusters(mesh.points, triangles, contracted, placed.seeds)
    edges = unique_edges(triangles)
    for joint in range(len(markers)):
        members = np.flatnonzero(labels == joint)
        assert len(members) > 0
        inside = np.isin(edges, members).all(axis=1)
        index = {v: i for i, v in enumerate(members)}
        e = np.array([[index[a], index[b]] for a, b in edges[inside]])
        graph = sp.coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(len(members),) * 2)
        assert connected_components(graph, directed=False)[0] == 1, markers.names[joint]
    links = cluster_links(triangles, labels, len(markers))
    name = {n: i for i, n in enumerate(markers.names)}
    assert links[name["LeftLeg"], name["LeftFoot"]]
    assert not links[name["LeftHand"], name["RightHand"]]


def _positions(*points):
    return np.array(points, dtype=float)


def test_tree_drops_the_longest_edge_of_a_cycle():
    # hips, two thighs that touch each other at the crotch, two knees
    positions = _positions([0, 1, 0], [0.1, 0.9, 0], [-0.1, 0.9, 0], [0.1, 0.5, 0], [-0.1, 0.5, 0])
    links = np.zeros((5, 5), bool)
    for a, b in ((0, 1), (0, 2), (1, 2), (1, 3), (2, 4)):
        links[a, b] = links[b, a] = True
    links[1, 2] = links[2, 1] = True
    positions[1:3, 0] *= 3  # the thighs are farther from each other than from the hips
    parents = joint_tree(positions, links, 0)
    assert parents.tolist() == [-1, 0, 0, 1, 2]


def test_limbs_do_not_hang_from_the_neck_when_the_chest_is_linked():
    names = ["Hips", "Spine1", "Neck", "LeftArm"]
    positions = _positions([0, 0, 0], [0, 0.3, 0], [0, 0.5, 0], [0.15, 0.45, 0])
    links = np.zeros((4, 4), bool)
    for a, b in ((0, 1), (1, 2), (1, 3), (2, 3)):
        links[a, b] = links[b, a] = True
    assert joint_tree(positions, links, 0)[3] == 2  # by distance alone: the neck
    assert joint_tree(positions, links, 0, joint_roles(names))[3] == 1


def test_root_is_the_pelvis_by_role_else_the_graph_centre():
    positions = _positions([0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0], [4, 0, 0])
    links = np.zeros((5, 5), bool)
    for a in range(4):
        links[a, a + 1] = links[a + 1, a] = True
    assert root_joint(JointRoles.unknown(5), positions, links) == 2
    roles = JointRoles((None, None, None, "pelvis", None), [0] * 5)
    assert root_joint(roles, positions, links) == 3


def test_disconnected_graph_is_joined_with_a_warning():
    import pytest

    positions = _positions([0, 0, 0], [1, 0, 0], [5, 0, 0])
    links = np.zeros((3, 3), bool)
    links[0, 1] = links[1, 0] = True
    with pytest.warns(UserWarning, match="linked by distance"):
        joined = connect_components(positions, links, ["a", "b", "c"])
    assert joined[1, 2] and not joined[0, 2]


def test_topological_order_puts_parents_first():
    parents = np.array([2, 2, -1, 0])
    order = topological_order(parents, 2).tolist()
    assert order.index(2) < order.index(0) < order.index(3)
