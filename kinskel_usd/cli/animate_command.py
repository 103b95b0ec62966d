"""``kinskel animate BODY.usd MOTION.bvh -o OUT.usda``: rig and retarget in one go."""
from __future__ import annotations

from .retarget_command import add_options, motion_options
from .rig_command import add_rig_arguments, rig_options


def add_parser(sub):
    parser = sub.add_parser("animate", help="rig a body and retarget a BVH clip onto it, in one go",
                            description="kinskel rig followed by kinskel retarget, without the "
                            "intermediate file.")
    parser.add_argument("input", help="the USD file holding the mesh and its markers")
    parser.add_argument("motion", help="the BVH file")
    parser.add_argument("-o", "--output", required=True, help="the USD file to write")
    parser.add_argument("--markers", help="JSON markers in world space, instead of the stage's")
    parser.add_argument("--mesh", help="prim path of the body mesh")
    add_rig_arguments(parser)
    add_options(parser)
    parser.set_defaults(run=run)


def run(args):
    from ..animation import animate_file

    from .progress import progress_for

    with progress_for(args) as progress:
        report = animate_file(args.input, args.motion, args.output, markers=args.markers,
                              mesh=args.mesh, options=rig_options(args),
                              report_path=args.report, overwrite=args.overwrite,
                              progress=progress, **motion_options(args)).report
    if not args.quiet:
        moved = report["retarget"]
        print(f"wrote {args.output}: {len(report['rig']['joints'])} joints, {moved['frames']} "
              f"frames at {moved['fps']:g} fps")
    return 0
