"""Skin weights: time of the bone-heat solve and how the mesh deforms (prints figures).

    python benchmarks/bench_weights.py [--runs 5]

For the 13k-vertex MakeHuman body with 19 joints: median time of the heat weights
(target <= 1.0 s). For every MakeHuman body, Cesium Man and the generated humanoid: each
knee and elbow bent by 90 degrees with heat and with rigid weights, over the vertices within
8 % of the height from the joint: |change of edge length| / length (median, 95th
percentile, maximum), the change of the closed mesh's volume, and how far heat-skinned
points end up from rigid-skinned ones.
"""
import argparse
import statistics
import sys
import warnings
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE.parent / "tests"))

from kinskel_usd.model import Markers, PolygonMesh  # noqa: E402
from kinskel_usd.options import RigOptions  # noqa: E402
from kinskel_usd.rigging import rig_mesh  # noqa: E402
from kinskel_usd.sample import sample_humanoid  # noqa: E402
from deformation_figures import BENDS, deformation  # noqa: E402
from realdata import body, clicked_markers  # noqa: E402

def _bodies():
    for name in ("mh_base_neutral", "mh_male_young_average", "mh_female_young_average",
                 "mh_female_young_athletic", "cesium_man"):
        points, triangles, truth, front = body(name)
        markers = clicked_markers(points, triangles, truth, front)
        yield name, PolygonMesh(points, np.full(len(triangles), 3), triangles.ravel()), \
            Markers(tuple(markers), np.array(list(markers.values())))
    mesh, markers, _ = sample_humanoid()
    yield "generated humanoid", mesh, markers


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--runs", type=int, default=5)
    args = parser.parse_args()
    warnings.simplefilter("ignore")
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
          "|dl|/l median / p95 / max, |dV|/V; heat vs rigid")
    for name, mesh, found in _bodies():
        rigs = {kind: rig_mesh(mesh, found, options=RigOptions(weights=kind))
                for kind in ("heat", "rigid")}
        for joint in BENDS:
            figures, apart = deformation(mesh, rigs, joint)
            h, r = figures["heat"], figures["rigid"]
            print(f"  {name:25s} {joint:13s} heat {h[0]:.3f} / {h[1]:.3f} / {h[2]:6.2f}, dV {h[3]:.4f}"
                  f" | rigid {r[0]:.3f} / {r[1]:.3f} / {r[2]:6.2f}, dV {r[3]:.4f}"
                  f" | heat-rigid max {100 * apart:.1f} % of height")


if __name__ == "__main__":
    main()
