"""Bending knees and elbows by 90 degrees: heat weights against rigid weights.

Figures for every body are printed by benchmarks/bench_weights.py. Measured there: rigid
weights stretch the edges at the joint 2-10 times their length (the mesh tears open at the
crease), heat weights at most 1.4 times (Blender's Automatic Weights on the same skeleton:
0.6-1.3, ``--blender``); heat weights lose 0.04-0.3 % of the body's volume at a 90 degree
bend (the collapse of linear blend skinning; Blender's 0.03-0.3 %), rigid ones change it by
0.01-0.15 % only because stretched and interpenetrating parts cancel. The volume rigid
parts cover twice (one sunk into the other) is 0.02-0.12 % of the body's; heat weights'
3-14 times less, except at Cesium Man's right elbow, where heat, rigid and Blender's
weights all cover 0.03 %.
"""
import warnings

import numpy as np
import pytest

from kinskel_usd.model import Markers, PolygonMesh
from kinskel_usd.options import RigOptions
from kinskel_usd.pipeline.rig import rig_mesh
from deformation_figures import BENDS, deformation
from realdata import body, clicked_markers


@pytest.fixture(scope="module", params=["mh_base_neutral", "cesium_man"])
def rigs(request):
    points, triangles, truth, front = body(request.param)
    markers = clicked_markers(points, triangles, truth, front)
    mesh = PolygonMesh(points, np.full(len(triangles), 3), triangles.ravel())
    found = Markers(tuple(markers), np.array(list(markers.values())))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return mesh, {kind: rig_mesh(mesh, found, options=RigOptions(weights=kind))
                      for kind in ("heat", "rigid")}


@pytest.mark.parametrize("joint", BENDS)
def test_heat_weights_do_not_tear_and_nothing_flies_off(rigs, joint):
    mesh, by_kind = rigs
    figures, apart = deformation(mesh, by_kind, joint)
    heat, rigid = figures["heat"], figures["rigid"]
    assert heat[2] < 1.5  # no edge near the joint stretched to 2.5 times its length
    assert rigid[2] > 2 * heat[2]  # rigid weights tear the crease open
    assert heat[3] < 0.005  # the body keeps 99.5 % of its volume
    assert apart < 0.10  # no point more than 10 % of the height from its rigid place
    # rigid parts sink into each other inside the crease; smooth weights cover 3-14 times
    # less twice, except at Cesium Man's right elbow where both cover about as much (0.03 %
    # of the body's volume; heat 1.11 times rigid, measured)
    assert heat[4] < 1.2 * rigid[4]


def test_covered_twice_is_the_lens_where_two_spheres_overlap():
    import trimesh
    from deformation_figures import covered_twice
    sphere = trimesh.creation.icosphere(subdivisions=4, radius=1.0)
    one = np.asarray(sphere.vertices)
    faces = np.asarray(sphere.faces)
    assert covered_twice(one, faces, np.zeros(3), 1.2) == 0.0
    apart = 1.0
    points = np.vstack([one, one + [apart, 0, 0]])
    triangles = np.vstack([faces, faces + len(one)])
    lens = np.pi * (4 + apart) * (2 - apart) ** 2 / 12  # two unit spheres 1 apart
    measured = covered_twice(points, triangles, np.array([apart / 2, 0, 0]), 1.2)
    assert abs(measured / lens - 1) < 0.05
