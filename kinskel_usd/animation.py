"""Putting motion on a rigged skeleton: what the CLI and pipeline hooks call.

``retarget(stage, clip, ...)`` authors a ``SkelAnimation`` onto a stage in memory (at its
current edit target); ``retarget_file``, ``animate_file`` (rig and retarget in one go) and
``pose_file`` are the path-based forms; ``demo`` walks the built-in sample. Nothing here prints: warnings go through
:mod:`warnings` and into the result's report.
"""
from __future__ import annotations

import json
import warnings
from pathlib import Path

from .api import rig, write_report
from .errors import BadInputError, ImplausibleMotionError, KinskelError
from .results import AnimateResult, DemoResult, PoseResult, RetargetResult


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
    from .usd.validate import authored_animation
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
    authored_animation(stage, path)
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
    from .usd.validate import authored_animation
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
    authored_animation(stage, path)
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
    digest = retarget_digest(rigged_path, motion_path, joint_map=joint_map, fps=fps,
                             in_place=in_place, skeleton=skeleton, foot_fix=foot_fix,
                             source_up=source_up, source_units=source_units, force=force,
                             layer=layer)
    save_output(stage, rigged_path, output_path, layer, digest=digest)
    result.report.update({"input": str(rigged_path), "motion": str(motion_path),
                          "output": str(output_path)})
    if report_path:
        write_report(result.report, report_path)
    return result


def retarget_digest(rigged_path, motion_path, *, joint_map=None, fps=None, in_place=False,
                    skeleton=None, foot_fix=True, source_up=None, source_units=None, force=False,
                    layer=False):
    """The digest a :func:`retarget_file` output records (see
    :func:`kinskel_usd.files.inputs_digest`)."""
    from .files import inputs_digest

    return inputs_digest("retarget", [rigged_path, motion_path, joint_map],
                         {"fps": fps, "in_place": in_place, "skeleton": skeleton,
                          "foot_fix": foot_fix, "source_up": source_up,
                          "source_units": source_units, "force": force, "layer": layer})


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

