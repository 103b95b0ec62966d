"""What the CLI and pipeline hooks call.

``rig(stage, ...)`` authors onto a ``Usd.Stage`` in memory (at its current edit target);
``rig_file`` and ``import_mesh`` are the path-based forms. Nothing here prints: warnings
go through :mod:`warnings` and into the result's report.
"""
from __future__ import annotations

import json
import time
import warnings
from pathlib import Path

from .errors import BadInputError, ImplausibleMotionError, KinskelError, NotHumanoidError
from .files import write_text
from .marker_files import read_markers_json
from .mesh_files import read_mesh_file
from .model import Markers
from .options import RigOptions
from .pipeline.proposal import MIN_MARKERS
from .pipeline.rig import rig_mesh
from .pipeline.runner import recorded_warnings
from .results import (AnimateResult, DemoResult, ImportResult, PoseResult, RetargetResult,
                      RigResult)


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
    from .usd.character import write_character_rig
    from .usd.read import ONLY_MESH, choose_mesh, read_markers, read_mesh, stage_name, up_vector
    from .usd.write import skel_root_path

    started = time.perf_counter()
    with recorded_warnings() as caught:
        prim, choice = choose_mesh(stage, mesh)
        if mesh is None and choice != ONLY_MESH:
            warnings.warn(f"body mesh: <{prim.GetPath()}>, {choice}")
        skel_root_path(prim)  # a mesh no SkelRoot can hold fails before any work
        polygons, _ = read_mesh(prim)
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
        paths, bound, skipped = write_character_rig(stage, prim, result)
    report = result.report
    report.timings = {"read": read_time, **report.timings, "author": time.perf_counter() - started}
    report.warnings = caught
    report_dict = report.as_dict()
    report_dict.update({"skel_root": str(paths.skel_root), "skeleton": str(paths.skeleton),
                        "body_mesh": str(prim.GetPath()), "body_choice": choice,
                        "bound_meshes": [str(prim.GetPath())] + [str(m.GetPath()) for m in bound],
                        "unbound_meshes": [str(m.GetPath()) for m in skipped]})
    return RigResult(result.skeleton, str(paths.skel_root), str(paths.skeleton),
                     str(paths.mesh), report=report_dict, warnings=list(caught))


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
    stage = output_stage(input_path, output_path, overwrite=overwrite, layer=layer)
    opened = time.perf_counter() - started
    result = rig(stage, markers=markers, mesh=mesh, options=options, progress=progress, up=up)
    started = time.perf_counter()
    save_output(stage, input_path, output_path, layer)
    result.report["timings_s"]["open"] = round(opened, 4)
    result.report["timings_s"]["save"] = round(time.perf_counter() - started, 4)
    result.report["input"], result.report["output"] = str(input_path), str(output_path)
    if report_path:
        write_report(result.report, report_path)
    return result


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


def pose_file(input_path, output_path, turns, *, skeleton=None, time=1.0, overwrite=False):
    """Write a one-frame pose of a rigged file, so a bend can be seen before any motion.

    Parameters
    ----------
    input_path, output_path : str or Path
    turns : dict of str to (axis, degrees), or list of (joint, axis, degrees)
        Rotations about the joints' own axes, e.g. ``{"LeftForeArm": ("X", 90)}``.
    skeleton : str, optional
        Prim path of the Skeleton; default the only one.
    time : float
        The frame's time code.

    Returns
    -------
    PoseResult
    """
    from .motion.pose import turned_pose
    from .usd.output import check_output_path, save_layer, stage_to_write
    from .usd.read import find_skeleton, read_skeleton
    from .usd.write import set_playback, write_animation

    check_output_path(output_path, inputs=[input_path], overwrite=overwrite)
    if not isinstance(turns, dict):
        turns = {joint: (axis, degrees) for joint, axis, degrees in turns}
    stage = stage_to_write(input_path, output_path)
    prim = find_skeleton(stage, skeleton)
    rig = read_skeleton(prim)
    for joint, (axis, degrees) in turns.items():
        if joint not in rig.names:
            raise BadInputError(f"skeleton <{prim.GetPath()}> has no joint {joint!r} "
                                f"(joints: {', '.join(rig.names[:8])}{', ...' if len(rig.names) > 8 else ''})")
        if str(axis).upper() not in ("X", "Y", "Z"):
            raise BadInputError(f"joint {joint!r}: axis must be X, Y or Z, got {axis!r}")
    local, _ = turned_pose(rig, turns)
    path = write_animation(stage, prim, local[None], [float(time)], name="Pose")
    set_playback(stage, time, time)
    save_layer(stage.GetRootLayer(), output_path)
    report = {"input": str(input_path), "output": str(output_path), "animation": str(path),
              "turns": [{"joint": j, "axis": a, "degrees": d} for j, (a, d) in turns.items()]}
    return PoseResult(str(path), report=report)


def retarget(stage, motion, *, joint_map=None, fps=None, in_place=False, skeleton=None,
             reference_frame=None, foot_fix=True, progress=None, source_up=None,
             source_units=None, force=False):
    """Retarget a BVH clip onto the skeleton of a rigged stage, as a SkelAnimation.

    Parameters
    ----------
    stage : pxr.Usd.Stage
        A rigged stage; authored at its current edit target.
    motion : str, Path or kinskel_usd.motion.bvh.Motion
        A BVH file or a clip already read.
    joint_map : dict or str/Path, optional
        Target joint -> source joint (a JSON file holds the same); default automatic.
    fps : float, optional
        Frame rate instead of the file's.
    in_place : bool
        Keep the root over the origin.
    skeleton : str, optional
        Prim path of the Skeleton; default the only one.
    reference_frame : int, optional
        The source frame holding the reference posture; default found from the clip.
    foot_fix : bool
        Pin feet in contact with the floor.
    progress : callable(done, total, message), optional
    source_up : (3,) array_like, optional
        The clip's up axis; default found from the clip (feet below the head).
    source_units : str, optional
        The clip's units (``m``, ``cm``, ``mm``, ``dm``, ``in``, ``cmu``); default found.
    force : bool
        Write a result that fails the checks (upright, limbs, travel), with a warning.

    Returns
    -------
    RetargetResult

    Raises
    ------
    BadInputError
        A clip, map or skeleton that cannot be used.
    ImplausibleMotionError
        The result fails a check (unless ``force``); nothing is authored.
    """
    from .motion.bvh import Motion, read_bvh
    from .motion.retarget import retarget as retarget_motion
    from .usd.read import find_skeleton, read_skeleton, up_vector
    from .usd.write import set_playback, write_animation

    step = progress or (lambda done, total, message: None)
    step(0, 3, "reading the clip")
    clip = motion if isinstance(motion, Motion) else read_bvh(motion, fps=fps)
    if isinstance(joint_map, (str, Path)):
        try:
            joint_map = json.loads(Path(joint_map).read_text(encoding="utf-8-sig"))
        except (OSError, ValueError) as error:
            raise BadInputError(f"{joint_map}: cannot read the joint map ({error})") from None
        if not isinstance(joint_map, dict) or not all(isinstance(v, str) for v in joint_map.values()):
            raise BadInputError("joint map: expected {\"TargetJoint\": \"SourceJoint\", ...}")
    prim = find_skeleton(stage, skeleton)
    target = read_skeleton(prim)
    step(1, 3, f"retargeting {clip.frames} frames")
    name = motion if isinstance(motion, (str, Path)) else "the clip"
    try:
        moved = retarget_motion(clip, target, up=up_vector(stage), joint_map=joint_map,
                                in_place=in_place, fps=fps, reference_frame=reference_frame,
                                foot_fix=foot_fix, source_up=source_up,
                                source_units=source_units, force=force)
    except ImplausibleMotionError as error:
        raise ImplausibleMotionError(f"{name} onto <{prim.GetPath()}>: {error}") from None
    times = [float(t) for t in range(1, len(moved.local) + 1)]
    step(2, 3, f"writing {len(times)} frames")
    path = write_animation(stage, prim, moved.local, times, world=moved.world)
    step(3, 3, "done")
    set_playback(stage, times[0], times[-1], moved.fps)
    report = dict(moved.report)
    report.update({"animation": str(path), "skeleton": str(prim.GetPath()),
                   "start_time_code": times[0], "end_time_code": times[-1],
                   "warnings": list(clip.warnings)})
    return RetargetResult(str(path), dict(moved.joint_map.pairs), len(times), moved.fps,
                          report=report, warnings=list(clip.warnings))


def retarget_file(rigged_path, motion_path, output_path, *, joint_map=None, fps=None,
                  in_place=False, skeleton=None, foot_fix=True, report_path=None,
                  overwrite=False, progress=None, layer=False, source_up=None,
                  source_units=None, force=False):
    """Path form of :func:`retarget`: the rigged file and the clip in, a new file out (with
    ``layer``, only the animation's opinions, over the rigged file).

    Returns
    -------
    RetargetResult
    """
    from .usd.output import output_stage, save_output

    stage = output_stage(rigged_path, output_path, inputs=[rigged_path, motion_path],
                         overwrite=overwrite, layer=layer)
    result = retarget(stage, motion_path, joint_map=joint_map, fps=fps, in_place=in_place,
                      skeleton=skeleton, foot_fix=foot_fix, progress=progress,
                      source_up=source_up, source_units=source_units, force=force)
    save_output(stage, rigged_path, output_path, layer)
    result.report.update({"input": str(rigged_path), "motion": str(motion_path),
                          "output": str(output_path)})
    if report_path:
        write_report(result.report, report_path)
    return result


def animate_file(input_path, motion_path, output_path, *, markers=None, mesh=None, options=None,
                 joint_map=None, fps=None, in_place=False, foot_fix=True, report_path=None,
                 overwrite=False, progress=None, source_up=None, source_units=None,
                 force=False):
    """Rig and retarget in one go: a USD asset with markers and a BVH clip in, an animated,
    skinned character out.

    Returns
    -------
    AnimateResult
    """
    from .usd.output import output_stage, save_output

    stage = output_stage(input_path, output_path, inputs=[input_path, motion_path],
                         overwrite=overwrite)
    rigged = rig(stage, markers=markers, mesh=mesh, options=options, progress=progress)
    moved = retarget(stage, motion_path, joint_map=joint_map, fps=fps, in_place=in_place,
                     foot_fix=foot_fix, skeleton=rigged.skeleton_path, progress=progress,
                     source_up=source_up, source_units=source_units, force=force)
    save_output(stage, input_path, output_path)
    report = {"rig": rigged.report, "retarget": moved.report, "input": str(input_path),
              "motion": str(motion_path), "output": str(output_path)}
    if report_path:
        write_report(report, report_path)
    return AnimateResult(rigged, moved, report=report, warnings=rigged.warnings + moved.warnings)


def demo(folder="kinskel_demo", *, motion=None, progress=None):
    """The main job on the built-in sample: the generated humanoid, rigged, skinned and
    walking, as ``demo.usda`` and ``demo.usdz`` in ``folder``.

    Parameters
    ----------
    folder : str or Path
    motion : str or Path, optional
        A BVH clip instead of the built-in walk cycle.

    Returns
    -------
    DemoResult
    """
    from .files import write_text
    from .motion.bvh import format_bvh
    from .motion.walk_cycle import walk_cycle
    from .sample import write_sample

    folder = Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise BadInputError(f"{folder}: cannot make the folder ({error.strerror})") from None
    asset, joints_file = write_sample(folder)
    if motion is None:
        joints = {k: v for k, v in json.loads(joints_file.read_text()).items()}
        motion = folder / "walk.bvh"
        write_text(motion, format_bvh(walk_cycle(joints)))
    usda, usdz = folder / "demo.usda", folder / "demo.usdz"
    animated = animate_file(asset, motion, usda, report_path=folder / "demo.json",
                            overwrite=True, progress=progress)
    from .usd.output import copy_as

    copy_as(usda, usdz)
    pictures = []
    try:
        from .preview import preview_file

        preview_file(usda, folder / "demo.png")
        preview_file(usda, folder / "demo_walk.png", frames=8)
        pictures = [str(folder / "demo.png"), str(folder / "demo_walk.png")]
    except KinskelError as error:  # matplotlib missing: the pictures are an optional extra
        warnings.warn(f"no pictures: {error}")
    paths = {"asset": str(asset), "motion": str(motion), "usda": str(usda), "usdz": str(usdz),
             "report": str(folder / "demo.json"), "pictures": pictures}
    return DemoResult(paths, animated, report={**paths, **animated.report},
                      warnings=list(animated.warnings))

