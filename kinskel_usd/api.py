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
from dataclasses import dataclass
from pathlib import Path

from .errors import BadInputError, NotHumanoidError
from .files import write_text
from .marker_files import read_markers_json
from .mesh_files import GLTF_SUFFIXES, read_mesh_file
from .model import MIN_MARKERS, Markers
from .options import RigOptions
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
    from .pipeline.runner import recorded_warnings

    started = time.perf_counter()
    with recorded_warnings() as caught:
        body = read_body(stage, markers=markers, mesh=mesh, options=options, up=up)
        body.read_time = time.perf_counter() - started
        result = rig_body(body, options=options, progress=progress)
        written = author_rig(stage, body, result)
    return rig_result(body, result, written, caught)


@dataclass
class Body:
    """What a rig reads from a stage (:func:`read_body`): the body's prims (``prim``,
    ``parts``, kept where the stage is) and the plain data the stages take (``polygons``,
    ``markers``, ``up``)."""

    name: str
    prim: object
    choice: str
    parts: list
    polygons: object
    markers: Markers
    up: object
    read_time: float = 0.0

    def plain(self):
        """What the stages need, with no usd-core object in it (to hand to another process)."""
        return {"name": self.name, "polygons": self.polygons, "markers": self.markers,
                "up": self.up}


def read_body(stage, *, markers=None, mesh=None, options=None, up=None):
    """The :class:`Body` of a stage to rig (see :func:`rig` for the arguments)."""
    from .usd.character import body_mesh, character_markers
    from .usd.read import stage_name, up_vector

    name = stage_name(stage)
    found = _markers(markers) if markers is not None else character_markers(stage, mesh)
    prim, choice, parts, polygons = body_mesh(stage, mesh, found.positions)
    if (options or RigOptions()).propose == "never" and len(found) < MIN_MARKERS:
        raise BadInputError(f"{name}: {len(found)} joint marker(s) found; a skeleton needs "
                            f"at least {MIN_MARKERS} (add marker prims or pass "
                            "--markers FILE.json)")
    return Body(name, prim, choice, parts, polygons, found,
                up_vector(stage) if up is None else up)


def rig_body(body, *, options=None, progress=None):
    """Run the rig's stages on a body's plain data (a :class:`Body` or its
    :meth:`Body.plain` dict); needs no usd-core."""
    from .pipeline.rig import rig_mesh

    plain = body if isinstance(body, dict) else body.plain()
    try:
        return rig_mesh(plain["polygons"], plain["markers"], up=plain["up"], options=options,
                        progress=progress)
    except NotHumanoidError as error:
        raise NotHumanoidError(f"{plain['name']}: {error}", error.part) from None


def author_rig(stage, body, result):
    """Author a rig's result onto the stage the body was read from; returns what
    :func:`rig_result` takes as ``written``."""
    from .usd.character import record_markers, write_character_rig

    from .usd.validate import authored_rig

    started = time.perf_counter()
    paths, bound, skipped = write_character_rig(stage, body.prim, result, body.parts)
    record_markers(stage, body.prim, result.markers)
    authored_rig(stage, paths.skeleton, [body.prim] + list(bound))
    return paths, bound, skipped, time.perf_counter() - started


def rig_result(body, result, written, caught):
    """The :class:`RigResult` of a rig: ``caught``, the warnings' messages."""
    paths, bound, skipped, author_time = written
    report = result.report
    report.timings = {"read": body.read_time, **report.timings, "author": author_time}
    report.warnings = list(caught)
    report_dict = report.as_dict()
    prim = body.prim
    report_dict.update({"skel_root": str(paths.skel_root), "skeleton": str(paths.skeleton),
                        "body_mesh": str(prim.GetPath()), "body_choice": body.choice,
                        "body_parts": [str(part.GetPath()) for part, _ in body.parts],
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
    stage, opened = open_for_rig(input_path, output_path, overwrite=overwrite, layer=layer,
                                 progress=progress)
    result = rig(stage, markers=markers, mesh=mesh, options=options, progress=progress, up=up)
    save_rig(stage, result, input_path, output_path, opened=opened, report_path=report_path,
             layer=layer, progress=progress,
             digest=rig_digest(input_path, markers, options, mesh=mesh, up=up, layer=layer))
    return result


def open_for_rig(input_path, output_path, *, overwrite=False, layer=False, progress=None):
    """The stage :func:`rig_file` authors on (see :func:`kinskel_usd.usd.output.output_stage`),
    and the seconds it took to open."""
    from .usd.output import output_stage

    started = time.perf_counter()
    if progress:
        progress(0, 1, f"reading {Path(input_path).name}")
    stage = output_stage(input_path, output_path, overwrite=overwrite, layer=layer)
    return stage, time.perf_counter() - started


def save_rig(stage, result, input_path, output_path, *, opened, digest, report_path=None,
             layer=False, progress=None):
    """Save a rigged stage of :func:`open_for_rig` and write its report; completes
    ``result.report``."""
    from .usd.output import save_output

    started = time.perf_counter()
    if progress:
        progress(1, 1, f"writing {Path(output_path).name}")
    save_output(stage, input_path, output_path, layer, digest=digest)
    result.report["timings_s"]["open"] = round(opened, 4)
    result.report["timings_s"]["save"] = round(time.perf_counter() - started, 4)
    result.report["input"], result.report["output"] = str(input_path), str(output_path)
    if report_path:
        write_report(result.report, report_path)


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


def import_mesh(mesh_path, output_path, *, markers=None, up_axis="Y", meters_per_unit=None,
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
    meters_per_unit : float, optional
        Default 1 for glTF and GLB (whose unit is the metre), else 0.01 (centimetres).

    Returns
    -------
    ImportResult
    """
    from .usd.asset import build_asset
    from .usd.output import check_output_path, new_stage, save_layer

    if str(up_axis).upper() not in ("Y", "Z"):
        raise BadInputError(f"up axis must be Y or Z, got {up_axis!r}")
    if meters_per_unit is None:
        meters_per_unit = 1.0 if Path(mesh_path).suffix.lower() in GLTF_SUFFIXES else 0.01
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
