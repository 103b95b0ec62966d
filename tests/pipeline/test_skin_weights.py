"""Bone-heat skin weights on every mesh of the real data."""
import json
import warnings

import numpy as np
import pytest

from kinskel_usd import naming
from kinskel_usd.geometry.bone_heat import bone_heat_weights, segment_distances, skeleton_bones
from kinskel_usd.geometry.frames import joint_frames
from kinskel_usd.skeleton_tree import topological_order
from kinskel_usd.geometry.surface import prepare_surface
from kinskel_usd.model import Markers, PolygonMesh
from kinskel_usd.options import RigOptions
from kinskel_usd.pipeline.rig import rig_mesh
from realdata import BODIES, MESHES, body, clicked_markers, need_data

RIGGED = tuple(BODIES)  # every body of ../shared/data/meshes (the robot has its own test)


def _check_layout(indices, weights, joint_count, max_influences=4):
    assert indices.shape == weights.shape and indices.shape[1] <= max_influences
    assert np.isfinite(weights).all() and (weights >= 0).all()
    assert np.allclose(weights.sum(axis=1), 1.0, atol=1e-9)
    assert (np.diff(weights, axis=1) <= 1e-12).all()  # sorted, largest first
    assert (indices >= 0).all() and (indices < joint_count).all()


def _true_sides(points, truth, parents):
    """Side of the ground-truth bone nearest each point ("centre" for trunk bones)."""
    names = [n for n in truth if parents.get(n)]
    starts = np.array([truth[parents[n]] for n in names])
    ends = np.array([truth[n] for n in names])
    from kinskel_usd.geometry.bone_heat import Bones

    distance, _ = segment_distances(points, Bones(starts, ends, np.arange(len(names))))
    return np.array([naming.side(names[k]) for k in np.argmin(distance, axis=1)])


def _cross_side(points, truth, parents, names, indices, weights):
    """Points driven mostly by a joint of the other side of the body (points within 1 % of
    the height of the mid-plane belong to neither side)."""
    true = _true_sides(points, truth, parents)
    sides = np.array([naming.side(n) for n in truth])
    joints = np.array(list(truth.values()))
    left = joints[sides == naming.LEFT].mean(axis=0) - joints[sides == naming.RIGHT].mean(axis=0)
    left /= np.linalg.norm(left)
    middle = joints[sides == naming.CENTRE].mean(axis=0)
    height = np.ptp(points, axis=0).max()
    true[np.abs((points - middle) @ left) < 0.01 * height] = naming.CENTRE
    dominant = np.array([naming.side(names[i]) for i in indices[:, 0]])
    other = {naming.LEFT: naming.RIGHT, naming.RIGHT: naming.LEFT}
    return np.array([other.get(t) == d for t, d in zip(true, dominant)])


@pytest.fixture(scope="module", params=RIGGED)
def rigged(request):
    points, triangles, truth, front = body(request.param)
    markers = clicked_markers(points, triangles, truth, front)
    mesh = PolygonMesh(points, np.full(len(triangles), 3), triangles.ravel(), name=request.param)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = rig_mesh(mesh, Markers(tuple(markers), np.array(list(markers.values()))))
    return request.param, mesh, truth, result


def _gt_parents(name):
    mesh_file = BODIES[name][0]
    if mesh_file.startswith("makehuman"):
        rigs = json.loads((MESHES / mesh_file.replace(".obj", ".skeletons.json")).read_text())
        return {k: v["parent"] for k, v in rigs["rigs"]["cmu_mb"].items()}
    skeleton = json.loads((MESHES / mesh_file.replace(".rest_mesh.ply", ".skeleton.json")).read_text())
    from realdata import GLTF_NAMES

    named = {k: v.get("jointName_from_older_khronos_gltf", k) for k, v in skeleton["joints"].items()}
    return {GLTF_NAMES.get(named[k], named[k]): (GLTF_NAMES.get(named[v["parent"]], named[v["parent"]])
                                                if v["parent"] else None)
            for k, v in skeleton["joints"].items()}


def test_heat_weights_are_normalised_sorted_and_sparse(rigged):
    _, mesh, _, result = rigged
    _check_layout(result.weights.indices, result.weights.weights, len(result.skeleton.names))
    assert (result.weights.weights > 0).sum(axis=1).mean() > 1.5  # smooth, not rigid


def test_no_point_follows_the_other_side_of_the_body(rigged):
    name, mesh, truth, result = rigged
    wrong = _cross_side(mesh.points, truth, _gt_parents(name), result.skeleton.names,
                        result.weights.indices, result.weights.weights)
    where = mesh.points[wrong][:5].round(2).tolist()
    assert wrong.sum() == 0, f"{wrong.sum()} points follow a joint of the other side, e.g. {where}"


def test_weights_do_not_depend_on_units():
    need_data()
    points, triangles, truth, front = body("cesium_man")
    markers = clicked_markers(points, triangles, truth, front)
    results = []
    for scale in (1e-3, 1e3):
        mesh = PolygonMesh(points * scale, np.full(len(triangles), 3), triangles.ravel())
        found = Markers(tuple(markers), np.array(list(markers.values())) * scale)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            results.append(rig_mesh(mesh, found, options=RigOptions(use_cache=False)))
    dense = []
    for result in results:
        matrix = np.zeros((len(points), len(result.skeleton.names)))
        rows = np.repeat(np.arange(len(points))[:, None], result.weights.indices.shape[1], axis=1)
        np.add.at(matrix, (rows, result.weights.indices), result.weights.weights)
        dense.append(matrix)
    assert results[0].skeleton.names == results[1].skeleton.names
    assert np.abs(dense[0] - dense[1]).max() <= 1e-5


@pytest.mark.parametrize("rigged", ["cesium_man"], indirect=True)
def test_rigid_weights_stay_available(rigged):
    name, mesh, _, _ = rigged
    points, triangles, truth, front = body(name)
    markers = clicked_markers(points, triangles, truth, front)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rigid = rig_mesh(mesh, Markers(tuple(markers), np.array(list(markers.values()))),
                         options=RigOptions(weights="rigid"))
    assert rigid.weights.indices.shape[1] == 1 and (rigid.weights.weights == 1).all()


def test_robot_of_loose_open_parts_gets_weights_everywhere():
    """RobotExpressive: 65 open parts; its own 43-joint skeleton drives the heat."""
    need_data()
    import trimesh

    folder = MESHES / "robotexpressive"
    loaded = trimesh.load(folder / "RobotExpressive.rest_mesh.ply", process=False)
    skeleton = json.loads((folder / "RobotExpressive.skeleton.json").read_text())["joints"]
    names = [n for n in skeleton if not n.startswith("PoleTarget")]
    parents_by_name = {n: skeleton[n]["parent"] for n in names}
    parents = np.array([names.index(parents_by_name[n]) if parents_by_name[n] else -1 for n in names])
    positions = np.array([skeleton[n]["position"] for n in names], float)
    surface = prepare_surface(np.asarray(loaded.vertices), np.full(len(loaded.faces), 3),
                              np.asarray(loaded.faces).ravel())
    joints = surface.to_normalised(positions)
    order = topological_order(parents, int(np.flatnonzero(parents < 0)[0]))
    frames = joint_frames(joints, parents, order, up=np.array([0, 1.0, 0]),
                          front=np.array([0, 0, 1.0]))
    bones = skeleton_bones(frames, parents, np.full(len(names), 0.05))
    indices, weights, _ = bone_heat_weights(surface.vertices, surface.triangles, bones, len(names))
    _check_layout(indices, weights, len(names))
    truth = dict(zip(names, positions))
    wrong = _cross_side(np.asarray(loaded.vertices), truth, parents_by_name, names,
                        indices[surface.point_vertex], weights[surface.point_vertex])
    assert wrong.sum() == 0


def test_normals_point_outwards_whichever_way_the_faces_are_wound():
    from kinskel_usd.geometry.bone_heat import outward_normals
    from shapes import capped_cylinder

    points, triangles = capped_cylinder()
    side = (points[:, 1] > 0.5) & (points[:, 1] < 9.5)  # the wall, away from the caps
    radial = points[side] * [1, 0, 1]
    for wound in (triangles, triangles[:, ::-1]):
        normals = outward_normals(points, wound)
        assert (np.einsum("ij,ij->i", normals[side], radial) > 0.9).all()
    half = triangles.copy()
    half[::2] = half[::2, ::-1]  # every other triangle turned over: normals mean nothing
    assert outward_normals(points, half) is None


def test_a_bone_behind_the_surface_is_farther_than_its_distance():
    from kinskel_usd.geometry.bone_heat import Bones, facing_distances

    bones = Bones(np.array([[0.0, 0, 0], [2.0, 0, 0]]), np.array([[0.0, 1, 0], [2.0, 1, 0]]),
                  np.array([0, 1]))
    point = np.array([[1.0, 0.5, 0]])  # halfway between the bones, its normal towards bone 1
    distance, _ = facing_distances(point, np.array([[1.0, 0, 0]]), bones)
    assert distance[0, 0] == pytest.approx(1 / (0.5 * 2.001))  # normal points away: ~ its distance
    assert distance[0, 1] > 1000  # normal points at the bone: as good as out of reach


def test_faint_heat_is_dropped_and_faded_in_as_blender_does():
    from kinskel_usd.geometry.bone_heat import faded

    heat = np.array([[0.9, 0.06, 0.04, 0.02], [0.02, 0.01, 0.0, 0.0]])
    out = faded(heat)
    assert out[0].tolist() == pytest.approx([0.9, 0.06, 0.03, 0.0])
    assert out[1].tolist() == pytest.approx([0.02, 0.01, 0.0, 0.0])  # all faint: kept
