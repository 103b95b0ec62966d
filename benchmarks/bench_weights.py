"""Skin weights: time of the bone-heat solve and how the mesh deforms (prints figures).

    python benchmarks/bench_weights.py [--runs 5] [--blender]

For the 13k-vertex MakeHuman body with 19 joints: median time of the heat weights
(target <= 1.0 s). For every MakeHuman body, Cesium Man and the generated humanoid: each
knee and elbow bent by 90 degrees with heat and with rigid weights, over the vertices within
8 % of the height from the joint: |change of edge length| / length (median, 95th
percentile, maximum), the change of the closed mesh's volume, the volume it covers twice
near the joint (one part gone into another; both as fractions of the body's volume), and
how far heat-skinned points end up from rigid-skinned ones.

With --blender (needs bpy in .venv-blender, which the Blender test installs): every body is
rigged to a USD file, Blender imports it and weights the mesh again with its own Automatic
Weights on the imported armature; printed are how far its weights are from ours around each
knee and elbow, its time, and the same bend figures with its weights.
"""
import argparse
import dataclasses
import json
import statistics
import sys
import tempfile
import warnings
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE.parent / "tests"))

from kinskel_usd.model import Markers, PolygonMesh  # noqa: E402
from kinskel_usd.options import RigOptions  # noqa: E402
from kinskel_usd.pipeline.rig import rig_mesh  # noqa: E402
from kinskel_usd.sample import sample_humanoid  # noqa: E402
from deformation_figures import BENDS, agreement, deformation, dense_weights  # noqa: E402
from realdata import BODIES, MESHES, body, clicked_markers  # noqa: E402

def _bodies():
    for name in ("mh_base_neutral", "mh_male_young_average", "mh_female_young_average",
                 "mh_female_young_athletic", "cesium_man"):
        points, triangles, truth, front = body(name)
        markers = clicked_markers(points, triangles, truth, front)
        yield name, PolygonMesh(points, np.full(len(triangles), 3), triangles.ravel()), \
            Markers(tuple(markers), np.array(list(markers.values())))
    mesh, markers, _ = sample_humanoid()
    yield "generated humanoid", mesh, markers


def _figures(figures):
    return (f"{figures[0]:.3f} / {figures[1]:.3f} / {figures[2]:5.2f}, dV {figures[3]:.4f}, "
            f"twice {figures[4]:.5f}")


def compare_with_blender():
    import kinskel_usd
    from blender_runner import PYTHON, blender_objects, bound_mesh, group_weights, has_bpy

    if not has_bpy():
        sys.exit(f"no bpy at {PYTHON}: run tests/test_blender.py once (it installs it)")
    print("Blender's Automatic Weights on the same armature; around each joint (8 % of the "
          "height): dominant joint agreement, half L1 distance; bend figures |dl|/l median / "
          "p95 / max, |dV|/V, volume covered twice / V")
    # Blender's bone heat degrades at small sizes: give every body its real size in metres
    for name, meters_per_unit in (("mh_base_neutral", 0.1), ("mh_male_young_average", 0.1),
                                  ("mh_female_young_average", 0.1),
                                  ("mh_female_young_athletic", 0.1), ("cesium_man", 1.0)):
        points, triangles, truth, front = body(name)
        markers = clicked_markers(points, triangles, truth, front)
        mesh = PolygonMesh(points, np.full(len(triangles), 3), triangles.ravel())
        found = Markers(tuple(markers), np.array(list(markers.values())))
        rigs = {kind: rig_mesh(mesh, found, options=RigOptions(weights=kind))
                for kind in ("heat", "rigid")}
        with tempfile.TemporaryDirectory() as folder:
            folder = Path(folder)
            (folder / "markers.json").write_text(json.dumps({k: v.tolist() for k, v in markers.items()}))
            kinskel_usd.import_mesh(MESHES / BODIES[name][0], folder / "body.usda",
                                    markers=folder / "markers.json",
                                    meters_per_unit=meters_per_unit)
            kinskel_usd.rig_file(folder / "body.usda", folder / "rigged.usda")
            prim, written, joints, ours = bound_mesh(folder / "rigged.usda")
            objects = blender_objects(PYTHON, folder / "rigged.usda", 1, folder,
                                      automatic_weights=True)
        assert np.allclose(written, points, atol=1e-4 * np.ptp(points))
        theirs = group_weights(objects[prim], joints)
        order = np.argsort(-theirs, axis=1, kind="stable")
        blender = dataclasses.replace(rigs["heat"].weights, indices=order,
                                      weights=np.take_along_axis(theirs, order, axis=1))
        rigs["blender"] = dataclasses.replace(rigs["heat"], weights=blender)
        ours_dense = dense_weights(rigs["heat"].weights.indices, rigs["heat"].weights.weights,
                                   len(joints))
        assert np.abs(ours_dense - ours).max() < 1e-3  # the file holds what the core made
        print(f"  {name}: Blender {objects[prim]['automatic_seconds']:.2f} s, "
              f"{(theirs > 0).sum(axis=1).mean():.2f} influences per vertex; ours "
              f"{rigs['heat'].report.timings['weights']:.2f} s, "
              f"{(ours > 0).sum(axis=1).mean():.2f}")
        height = np.ptp(points[:, 1])
        for joint in BENDS:
            centre = rigs["heat"].skeleton.positions[rigs["heat"].skeleton.names.index(joint)]
            near = np.linalg.norm(points - centre, axis=1) < 0.08 * height
            same, apart = agreement(ours, theirs, near)
            figures = {kind: deformation(mesh, {"heat": rigs[kind], "rigid": rigs["rigid"]},
                                         joint)[0]["heat"] for kind in ("heat", "blender")}
            print(f"    {joint:13s} agree {100 * same:5.1f} %, apart {apart:.3f} | ours "
                  f"{_figures(figures['heat'])} | Blender {_figures(figures['blender'])}")


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--blender", action="store_true",
                        help="compare with Blender's Automatic Weights (needs bpy)")
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    if args.blender:
        compare_with_blender()
        return
    timings = []
    print("heat weights, mh_base_neutral (13,380 vertices, 19 joints):")
    points, triangles, truth, front = body("mh_base_neutral")
    markers = clicked_markers(points, triangles, truth, front)
    mesh = PolygonMesh(points, np.full(len(triangles), 3), triangles.ravel())
    found = Markers(tuple(markers), np.array(list(markers.values())))
    for _ in range(args.runs):
        result = rig_mesh(mesh, found)
        timings.append(result.report.timings["weights"])
    print(f"  median {statistics.median(timings):.3f} s over {args.runs} runs (target <= 1.0 s); "
          f"{(result.weights.weights > 0).sum(axis=1).mean():.2f} influences per vertex")
    print("90 degree bends, vertices within 8 % of the height of the joint: "
          "|dl|/l median / p95 / max, |dV|/V, volume covered twice / V; heat vs rigid")
    for name, mesh, found in _bodies():
        rigs = {kind: rig_mesh(mesh, found, options=RigOptions(weights=kind))
                for kind in ("heat", "rigid")}
        for joint in BENDS:
            figures, apart = deformation(mesh, rigs, joint)
            h, r = figures["heat"], figures["rigid"]
            print(f"  {name:25s} {joint:13s} heat {_figures(h)} | rigid {_figures(r)}"
                  f" | apart {100 * apart:.1f} % of height")


if __name__ == "__main__":
    main()
