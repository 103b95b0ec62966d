"""The built-in sample: the generated humanoid as a USD asset with its markers.

``kinskel sample -o DIR`` writes ``DIR/humanoid.usda`` (mesh and 19 joint markers clicked
from the front) and ``DIR/humanoid.joints.json`` (its exact joint centres).
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .geometry.clicking import markers_seen_from
from .geometry.sample_body import make_humanoid
from .geometry.surface import triangulate
from .model import Markers, PolygonMesh

#: The markers of the sample (MakeHuman / CMU names).
SAMPLE_MARKERS = ("Hips", "Spine", "Spine1", "Neck", "Head") + tuple(
    side + part for side in ("Left", "Right")
    for part in ("Arm", "ForeArm", "Hand", "UpLeg", "Leg", "Foot", "ToeBase"))


def sample_humanoid():
    """``(mesh, markers, joints)`` of the built-in humanoid (metres, +Y up, facing +Z)."""
    return marked_body(make_humanoid(), "humanoid")


def marked_body(body, name):
    """``(mesh, markers, joints)`` of a generated :class:`~kinskel_usd.geometry.sample_body.Humanoid`
    (the sample, the segmented mannequin, the skirt), its :data:`SAMPLE_MARKERS` clicked
    from the front."""
    mesh = PolygonMesh(body.points, body.face_counts, body.face_indices, name=name)
    triangles, _ = triangulate(body.face_counts, body.face_indices)
    clicked = markers_seen_from(np.array([0.0, 0.0, 1.0]), body.points, triangles,
                                {n: body.joints[n] for n in SAMPLE_MARKERS})
    markers = Markers(tuple(clicked), np.array(list(clicked.values())))
    return mesh, markers, body.joints


def write_sample(folder):
    """Write ``humanoid.usda`` and ``humanoid.joints.json`` into ``folder``; returns their paths."""
    from .mesh_files import MeshPart
    from .usd.asset import build_asset
    from .usd.output import new_stage, save_layer

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    mesh, markers, joints = sample_humanoid()
    stage = new_stage()
    build_asset(stage, "Humanoid", [MeshPart("Body", mesh)], markers, up_axis="Y",
                meters_per_unit=1.0)
    usd_path = folder / "humanoid.usda"
    save_layer(stage.GetRootLayer(), usd_path)
    joints_path = folder / "humanoid.joints.json"
    joints_path.write_text(json.dumps({k: [round(float(x), 9) for x in v] for k, v in joints.items()},
                                      indent=1) + "\n")
    return usd_path, joints_path
