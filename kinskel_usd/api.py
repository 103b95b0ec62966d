"""What the CLI and pipeline hooks call.

``rig(stage, ...)`` authors onto a ``Usd.Stage`` in memory (at its current edit target);
``rig_file`` and ``import_mesh`` are the path-based forms. Motion (retarget, animate, pose)
and the demo are in :mod:`kinskel_usd.animation`, markers from the mesh in
:mod:`kinskel_usd.proposing`. Nothing here prints: warnings
go through :mod:`warnings` and into the result's report.
"""
from __future__ import annotations

import json
import time
import warnings
from pathlib import Path

from .errors import BadInputError, NotHumanoidError
from .files import write_text
from .marker_files import read_markers_json
from .mesh_files import read_mesh_file
from .model import Markers
from .options import RigOptions
from .pipeline.proposal import MIN_MARKERS
from .pipeline.rig import rig_mesh
from .pipeline.runner import recorded_warnings
from .results import ImportResult, RigResult


def rig(stage, *, markers=None, mesh=None, options=None, progress=None, up=None):
    """Build a skeleton inside the body mesh of a stage and bind the mesh to it.

    Parameters
    ----------
    stage : pxr.Usd.Stage
        Authored at its current edit target.
    markers : Markers, mapping or str/Path, optional
        Markers in world space: a :class:`Markers`, ``{"Joint": [x, y, z]}``, or a JSON
        file. Default: the stage's own marker prims (``KinskelJointMarkerAPI``).
        With none (no prims, no file) or only a few, the rest are proposed from the mesh
        (:attr:`RigOptions.propose`); the report says which, and how sure.
    mesh : str, optional
        Prim path of the body mesh; default the stage's only mesh.
    options : RigOptions, optional
    progress : callable(done, total, message), optional
    up : (3,) array_like, optional
        The body's up direction; default the stage's ``upAxis``.

    Returns
    -------
    RigResult

    Raises
    ------
    BadInputError
        No usable mesh, too few markers, a bad markers file, a mesh that is not a
        standing humanoid when markers are to be proposed.
    """
    from .usd.character import body_parts, joined, record_markers, write_character_rig
    from .usd.read import ONLY_MESH, choose_mesh, read_markers, stage_name, up_vector
    from .usd.write import skel_root_path

    started = time.perf_counter()
    with recorded_warnings() as caught:
        prim, choice = choose_mesh(stage, mesh)
        if mesh is None and choice != ONLY_MESH:
            warnings.warn(f"body mesh: <{prim.GetPath()}>, {choice}")
        skel_root_path(prim)  # a mesh no SkelRoot can hold fails before any work
        parts = body_parts(stage, prim)
        polygons = (parts[0][1] if len(parts) == 1 else
                    joined([part for _, part in parts], str(prim.GetPath())))
        if len(parts) > 1:
            warnings.warn(f"the body is made of {len(parts)} meshes (<{prim.GetPath()}> holds "
                          f"less than half their surface): rigged as one")
        found = _markers(markers) if markers is not None else read_markers(stage)
        if (options or RigOptions()).propose == "never" and len(found) < MIN_MARKERS:
            raise BadInputError(f"{stage_name(stage)}: {len(found)} joint marker(s) found; a "
                                f"skeleton needs at least {MIN_MARKERS} (add marker prims or "
                                "pass --markers FILE.json)")
        read_time = time.perf_counter() - started
        try:
            result = rig_mesh(polygons, found, up=up_vector(stage) if up is None else up,
                              options=options, progress=progress)
        except NotHumanoidError as error:
            raise NotHumanoidError(f"{stage_name(stage)}: {error}", error.part) from None
        started = time.perf_counter()
        paths, bound, skipped = write_character_rig(stage, prim, result, parts)
        record_markers(stage, prim, result.markers)
    report = result.report
    report.timings = {"read": read_time, **report.timings, "author": time.perf_counter() - started}
    report.warnings = caught
    report_dict = report.as_dict()
    report_dict.update({"skel_root": str(paths.skel_root), "skeleton": str(paths.skeleton),
                        "body_mesh": str(prim.GetPath()), "body_choice": choice,
                        "body_parts": [str(part.GetPath()) for part, _ in parts],
                        "bound_meshes": [str(prim.GetPath())] + [str(m.GetPath()) for m in bound],
                        "unbound_meshes": [str(m.GetPath()) for m in skipped]})
    return RigResult(result.skeleton, str(paths.skel_root), str(paths.skeleton),
                     str(paths.mesh), report=report_dict, warnings=list(caught))


#: The RigOptions fields that change a rig (not where the cache is, or whether it is used).
RESULT_OPTIONS = ("contraction", "neighbours", "weights", "max_influences", "propose", "front",
                  "spine")


def _markers(markers):
    if isinstance(markers, Markers):
        return markers
    if isinstance(markers, (str, Path)):
        return read_markers_json(markers)
    from .marker_files import markers_from_mapping

    return markers_from_mapping(dict(markers))


def rig_file(input_path, output_path, *, markers=None, mesh=None, report_path=None,
             options=None, overwrite=False, progress=None, layer=False, up=None):
    """Rig a USD file and write the result to another file.

    The output keeps everything the input composes to (flattened) and adds the rig; with
    ``layer``, the output holds only the rig's opinions over the input, which it sublayers
    (the input stays the asset). The input is never modified; the output is written
    atomically.

    Returns
    -------
    RigResult
    """
    from .usd.output import output_stage, save_output

    started = time.perf_counter()
    if progress:
        progress(0, 1, f"reading {Path(input_path).name}")
    stage = output_stage(input_path, output_path, overwrite=overwrite, layer=layer)
    opened = time.perf_counter() - started
    result = rig(stage, markers=markers, mesh=mesh, options=options, progress=progress, up=up)
    started = time.perf_counter()
    if progress:
        progress(1, 1, f"writing {Path(output_path).name}")
    save_output(stage, input_path, output_path, layer,
                digest=rig_digest(input_path, markers, options, mesh=mesh, up=up, layer=layer))
    result.report["timings_s"]["open"] = round(opened, 4)
    result.report["timings_s"]["save"] = round(time.perf_counter() - started, 4)
    result.report["input"], result.report["output"] = str(input_path), str(output_path)
    if report_path:
        write_report(result.report, report_path)
    return result


def rig_digest(input_path, markers=None, options=None, *, mesh=None, up=None, layer=False):
    """The digest a :func:`rig_file` output records (see :func:`kinskel_usd.files.inputs_digest`)."""
    from .files import inputs_digest

    settings = {f: getattr(options or RigOptions(), f) for f in RESULT_OPTIONS}
    if isinstance(markers, Markers):
        markers = {"names": markers.names, "positions": markers.positions.tolist()}
    return inputs_digest("rig", [input_path, markers],
                         {**settings, "mesh": mesh, "up": up, "layer": layer})


def write_report(report, path):
    """Write a report dict as JSON (atomically)."""
    write_text(path, json.dumps(report, indent=2) + "\n")


def import_mesh(mesh_path, output_path, *, markers=None, up_axis="Y", meters_per_unit=0.01,
                overwrite=False):
    """Write a USD asset from a mesh file (OBJ, PLY, OFF, STL, glTF/GLB) and markers.

    Parameters
    ----------
    mesh_path : str or Path
    output_path : str or Path
        .usda, .usdc, .usd or .usdz.
    markers : str, Path, mapping or Markers, optional
        In the mesh file's own coordinates (they are never rescaled).
    up_axis : {"Y", "Z"}
    meters_per_unit : float

    Returns
    -------
    ImportResult
    """
    from .usd.asset import build_asset
    from .usd.output import check_output_path, new_stage, save_layer

    if str(up_axis).upper() not in ("Y", "Z"):
        raise BadInputError(f"up axis must be Y or Z, got {up_axis!r}")
    if not meters_per_unit > 0:
        raise BadInputError(f"meters per unit must be positive, got {meters_per_unit!r}")
    check_output_path(output_path, inputs=[mesh_path], overwrite=overwrite)
    parts = read_mesh_file(mesh_path)
    found = _markers(markers) if markers is not None else None
    stage = new_stage()
    paths = build_asset(stage, Path(mesh_path).stem, parts, found, up_axis=str(up_axis),
                        meters_per_unit=meters_per_unit)
    save_layer(stage.GetRootLayer(), output_path)
    written = [str(p) for p in paths]
    report = {"input": str(mesh_path), "output": str(output_path), "meshes": written,
              "markers": None if markers is None or isinstance(markers, (dict, Markers))
              else str(markers), "marker_count": len(found) if found is not None else 0,
              "up_axis": str(up_axis).upper(), "meters_per_unit": meters_per_unit}
    return ImportResult(written, report["marker_count"], report=report)
