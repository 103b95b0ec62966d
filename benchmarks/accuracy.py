"""Joint accuracy of `kinskel rig` on every body with ground truth (prints a table).

    python benchmarks/accuracy.py

Markers are clicked the way the tests click them (each true joint seen from the front).
Errors in % of the model's height; "limbs" = shoulders to toes, "trunk" = hips, spine,
neck, head.
"""
import sys
import warnings
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE.parent / "tests"))

from kinskel_usd.model import Markers, PolygonMesh  # noqa: E402
from kinskel_usd.pipeline.rig import rig_mesh  # noqa: E402
from kinskel_usd.sample import sample_humanoid  # noqa: E402
from realdata import BODIES, CMU_PARENTS, LIMBS, TRUNK, body, clicked_markers  # noqa: E402


def bodies():
    for name in BODIES:
        points, triangles, truth, front = body(name)
        yield name, PolygonMesh(points, np.full(len(triangles), 3), triangles.ravel(), name=name), \
            clicked_markers(points, triangles, truth, front), truth
    mesh, markers, truth = sample_humanoid()
    yield "generated humanoid", mesh, dict(zip(markers.names, markers.positions)), truth


def main():
    print(f"{'body':26s} {'limbs mean':>10s} {'worst':>6s} {'(joint)':14s} {'no toes':>8s} "
          f"{'trunk worst':>11s} {'hierarchy':>9s}")
    for name, mesh, markers, truth in bodies():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            result = rig_mesh(mesh, Markers(tuple(markers), np.array(list(markers.values()))))
        height = np.ptp(mesh.points[:, 1])
        placed = dict(zip(result.marker_names, result.skeleton.positions))
        error = {n: 100 * np.linalg.norm(placed[n] - truth[n]) / height for n in markers}
        limbs = [error[n] for n in LIMBS]
        no_toes = [error[n] for n in LIMBS if "ToeBase" not in n]
        worst = LIMBS[int(np.argmax(limbs))]
        parents = {result.marker_names[j]: (result.marker_names[p] if p >= 0 else None)
                   for j, p in enumerate(result.skeleton.parents)}
        print(f"{name:26s} {np.mean(limbs):9.2f}% {max(limbs):5.2f}% {worst:14s} "
              f"{np.mean(no_toes):7.2f}% {max(error[n] for n in TRUNK):10.2f}% "
              f"{'CMU' if parents == CMU_PARENTS else 'differs':>9s}")


if __name__ == "__main__":
    main()
