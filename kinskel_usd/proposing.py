"""Proposing markers from the mesh: what ``kinskel markers`` and pipeline hooks call.

``propose_markers(stage_or_mesh, ...)`` returns markers; ``propose_markers_file`` writes
them into a copy of a USD asset (or a layer over it) as marker prims with
``kinskel:source = "auto"`` and their ``kinskel:confidence``, next to the person's own.
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from .errors import NotHumanoidError
from .model import Markers, PolygonMesh
from .options import RigOptions
from .pipeline.rig import RIG_STAGES
from .pipeline.runner import recorded_warnings, run_stages
from .results import MarkersResult

#: The rig's stages up to the proposal.
PROPOSAL_STAGES = tuple(s for s in RIG_STAGES if s.name in ("intake", "proxy", "markers"))


def propose_markers(stage_or_mesh, *, markers=None, mesh=None, up=None, front=None):
    """Markers for a humanoid mesh: the given ones, and proposals for the 19 standard joints
    they leave out (Hips, Spine, Spine1, Neck, Head and each side's Arm, ForeArm, Hand,
    UpLeg, Leg, Foot, ToeBase).

    Parameters
    ----------
    stage_or_mesh : pxr.Usd.Stage, PolygonMesh, or str/Path of a USD file
    markers : Markers, mapping or str/Path, optional
        Markers a person placed (world space); default the stage's marker prims.
    mesh : str, optional
        Prim path of the body mesh on a stage; default its only mesh.
    up : (3,) array_like, optional
        Default the stage's ``upAxis`` (+Y for a PolygonMesh).
    front : (3,) array_like, optional
        The direction the body faces; default found from the toes.

    Returns
    -------
    Markers
        ``names``, ``positions`` (world space, input units), ``sources`` (``"user"`` or
        ``"auto"``) and ``confidence`` (in [0, 1]).

    Raises
    ------
    BadInputError
        Among them :class:`~kinskel_usd.geometry.limbs.NotHumanoidError`, saying what was not
        found when the mesh is not a standing humanoid.
    """
    polygons, given, up, stage, _ = _inputs(stage_or_mesh, markers, mesh, up)
    return _proposed(polygons, given, up, front, stage)


def _proposed(polygons, given, up, front, stage=None):
    """The rig's intake and markers stages: ``given`` first, then the proposals. Refusals
    name the stage's file."""
    options = RigOptions(propose="missing", front=None if front is None else tuple(front))
    try:
        run = run_stages(PROPOSAL_STAGES, {"mesh": polygons, "given": given, "up": up},
                         options=options)
    except NotHumanoidError as error:
        if stage is None:
            raise
        from .usd.read import stage_name

        raise NotHumanoidError(f"{stage_name(stage)}: {error}", error.part) from None
    return run["markers"]


def propose_markers_file(input_path, output_path, *, markers=None, mesh=None, up=None,
                         front=None, overwrite=False, layer=False, report_path=None):
    """Write ``input_path`` with proposed markers added to ``output_path``.

    The person's markers stay as they are (those given in a file are written as ``"user"``
    marker prims); proposals are added under the asset's ``Markers`` scope. With ``layer``,
    the output holds only the new prims, over the input it sublayers. The input is never
    modified; the output is written atomically.

    Returns
    -------
    MarkersResult
    """
    from .api import write_report
    from .usd.character import record_markers
    from .usd.output import output_stage, save_output

    started = time.perf_counter()
    stage = output_stage(input_path, output_path, overwrite=overwrite, layer=layer)
    with recorded_warnings() as caught:
        polygons, given, up, _, body = _inputs(stage, markers, mesh, up)
        found = _proposed(polygons, given, up, front, stage)
        # the stage's own marker prims stay as they are; a file's markers and the
        # proposals become prims
        record_markers(stage, body, found)
    save_output(stage, input_path, output_path, layer)
    report = {"input": str(input_path), "output": str(output_path),
              "markers": [{"name": n, "position": p.tolist(), "source": s,
                           "confidence": round(float(c), 3)}
                          for n, p, s, c in zip(found.names, found.positions, found.sources,
                                                found.confidence)],
              "seconds": round(time.perf_counter() - started, 4), "warnings": list(caught)}
    if report_path:
        write_report(report, report_path)
    return MarkersResult(found, report=report, warnings=list(caught))


def _inputs(stage_or_mesh, markers, mesh, up):
    """``(PolygonMesh, given Markers, up, stage, body prim)`` from what the caller has (the
    last two None for a PolygonMesh). On a stage the mesh is the one the rig is made on: the
    body, or all the meshes of a body made of several (see ``usd.character.body_mesh``)."""
    if isinstance(stage_or_mesh, PolygonMesh):
        given = _given(markers) if markers is not None else Markers((), np.zeros((0, 3)))
        return (stage_or_mesh, given, np.asarray(up if up is not None else (0.0, 1.0, 0.0), float),
                None, None)
    from .usd.character import body_mesh, character_markers
    from .usd.read import up_vector

    stage = stage_or_mesh
    if isinstance(stage_or_mesh, (str, Path)):
        from .usd.read import open_stage

        stage = open_stage(stage_or_mesh)
    if not hasattr(stage, "GetPseudoRoot"):
        raise TypeError("propose_markers takes a Usd.Stage, a PolygonMesh or a USD file path")
    given = _given(markers) if markers is not None else character_markers(stage, mesh)
    prim, _, _, polygons = body_mesh(stage, mesh, given.positions)
    return polygons, given, np.asarray(up_vector(stage) if up is None else up, float), stage, prim


def _given(markers):
    from .api import _markers

    return _markers(markers)
