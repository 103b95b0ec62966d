"""Joint accuracy of `kinskel rig` on every body with ground truth (prints a table).

    python benchmarks/accuracy.py

Markers are clicked the way the tests click them (each true joint seen from the front).
Errors in % of the model's height; "limbs" = shoulders to toes, "trunk" = hips, spine,
neck, head. "renamed": the tree when the same markers are called j01, j02 … (names kinskel
does not know): CMU's, another one, or an error saying which joints fit no humanoid tree.
MakeHuman bodies are rigged with ``spine="back"``, their rig's convention; the others with
the default, the middle.
"""
import sys
import warnings
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE.parent / "tests"))

from kinskel_usd.errors import KinskelError  # noqa: E402
from kinskel_usd.geometry.clicking import markers_seen_from  # noqa: E402
from kinskel_usd.geometry.sample_characters import (make_segmented_mannequin,  # noqa: E402
                                                    make_skirted_humanoid)
from kinskel_usd.model import Markers, PolygonMesh  # noqa: E402
from kinskel_usd.options import RigOptions  # noqa: E402
from kinskel_usd.pipeline.rig import rig_mesh  # noqa: E402
from kinskel_usd.sample import marked_body, sample_humanoid  # noqa: E402
from realdata import (BODIES, CHARACTERS, CMU_PARENTS, LIMBS, SPINE, TRUNK, body,  # noqa: E402
                      character, clicked_markers)


def bodies():
    for name in CHARACTERS:
        points, triangles, truth = character(name)
        yield name, PolygonMesh(points, np.full(len(triangles), 3), triangles.ravel(), name=name), \
            markers_seen_from(np.array([0.0, 0.0, 1.0]), points, triangles, truth), truth
    for name, make in (("generated mannequin", make_segmented_mannequin),
                       ("generated skirt, T-pose", make_skirted_humanoid)):
        mesh, markers, truth = marked_body(make(), name)
        yield name, mesh, dict(zip(markers.names, markers.positions)), truth
    for name in BODIES:
        points, triangles, truth, front = body(name)
        yield name, PolygonMesh(points, np.full(len(triangles), 3), triangles.ravel(), name=name), \
            clicked_markers(points, triangles, truth, front), truth
    mesh, markers, truth = sample_humanoid()
    yield "generated humanoid", mesh, dict(zip(markers.names, markers.positions)), truth


def main():
    print(f"{'body':26s} {'limbs mean':>10s} {'worst':>6s} {'(joint)':14s} {'no toes':>8s} "
          f"{'trunk worst':>11s} {'hierarchy':>9s} {'renamed j01..':>14s}")
    for name, mesh, markers, truth in bodies():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            result = rig_mesh(mesh, Markers(tuple(markers), np.array(list(markers.values()))),
                              options=RigOptions(spine=SPINE.get(name, "middle")))
        height = np.ptp(mesh.points[:, 1])
        placed = dict(zip(result.marker_names, result.skeleton.positions))
        error = {n: 100 * np.linalg.norm(placed[n] - truth[n]) / height for n in markers}
        marked_limbs = [n for n in LIMBS if n in markers]
        limbs = [error[n] for n in marked_limbs]
        no_toes = [error[n] for n in marked_limbs if "ToeBase" not in n]
        worst = marked_limbs[int(np.argmax(limbs))]
        parents = {result.marker_names[j]: (result.marker_names[p] if p >= 0 else None)
                   for j, p in enumerate(result.skeleton.parents)}
        print(f"{name:26s} {np.mean(limbs):9.2f}% {max(limbs):5.2f}% {worst:14s} "
              f"{np.mean(no_toes):7.2f}% {max(error[n] for n in TRUNK if n in markers):10.2f}% "
              f"{'CMU' if parents == {n: CMU_PARENTS[n] for n in markers} else 'differs':>9s} {renamed(mesh, markers):>14s}")


def renamed(mesh, markers):
    """The tree with the markers renamed j01, j02 …: CMU's, another, or an error."""
    names = [f"j{k + 1:02d}" for k in range(len(markers))]
    back = dict(zip(names, markers))
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            result = rig_mesh(mesh, Markers(tuple(names), np.array(list(markers.values()))))
    except KinskelError:
        return "error"
    parents = {back[result.marker_names[j]]: (back[result.marker_names[p]] if p >= 0 else None)
               for j, p in enumerate(result.skeleton.parents)}
    return "CMU" if parents == {n: CMU_PARENTS[n] for n in markers} else "differs"


if __name__ == "__main__":
    main()
