import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from kinskel_usd.geometry.sample_body import make_humanoid
from kinskel_usd.geometry.surface import enclosed_volume, triangulate


def test_humanoid_is_watertight_one_piece_outward_and_deterministic():
    body = make_humanoid()
    assert 10_000 <= len(body.points) <= 20_000
    quads = body.face_indices.reshape(-1, 4)
    edges = np.sort(np.concatenate([quads[:, [0, 1]], quads[:, [1, 2]], quads[:, [2, 3]],
                                    quads[:, [3, 0]]]), axis=1)
    _, uses = np.unique(edges, axis=0, return_counts=True)
    assert (uses == 2).all()
    n = len(body.points)
    graph = sp.coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(n, n))
    assert connected_components(graph, directed=False)[0] == 1
    triangles, _ = triangulate(body.face_counts, body.face_indices)
    assert enclosed_volume(body.points, triangles) > 0
    again = make_humanoid()
    assert np.array_equal(again.points, body.points)
    assert np.array_equal(again.face_indices, body.face_indices)


def test_humanoid_stands_on_the_floor_at_its_height():
    body = make_humanoid(height=1.6)
    assert body.points[:, 1].min() == 0
    assert 1.55 < body.points[:, 1].max() < 1.7
    assert set(body.parents) == set(body.joints)
