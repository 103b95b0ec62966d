"""``kinskel retarget RIGGED.usd MOTION.bvh -o OUT.usda``: motion capture as a SkelAnimation."""
from __future__ import annotations


def add_options(parser):
    """Options shared with ``kinskel animate``."""
    parser.add_argument("--map", help='JSON {"TargetJoint": "SourceJoint", ...} instead of the automatic map')
    parser.add_argument("--fps", type=float, help="frames per second instead of the file's")
    parser.add_argument("--in-place", action="store_true", help="keep the root over the origin")
    parser.add_argument("--no-foot-fix", action="store_true",
                        help="do not pin feet in contact with the floor (two-bone IK)")
    parser.add_argument("--source-up", help="the clip's up axis, e.g. +Y or +Z (default: found "
                        "from the clip, feet below the head)")
    parser.add_argument("--bvh-units", choices=("m", "cm", "mm", "dm", "in", "cmu"),
                        help="the clip's units (default: found from its skeleton's height)")
    parser.add_argument("--force", action="store_true",
                        help="write a result that fails the checks (upside down, limbs off "
                        "their source, a root that does not travel)")
    parser.add_argument("--report", help="write a JSON report")
    parser.add_argument("--overwrite", action="store_true", help="allow replacing an input file")


def motion_options(args):
    """The keywords of :func:`kinskel_usd.retarget_file` that ``add_options`` gives."""
    from ..options import axis_vector

    return {"joint_map": args.map, "fps": args.fps, "in_place": args.in_place,
            "foot_fix": not args.no_foot_fix, "source_up": axis_vector(args.source_up)
            if args.source_up else None, "source_units": args.bvh_units, "force": args.force}


def add_parser(sub):
    parser = sub.add_parser("retarget", help="retarget a BVH clip onto a rigged skeleton",
                            description="Retarget motion capture (BVH) onto the skeleton of a rigged "
                            "USD file and write it as a SkelAnimation. The joint map is automatic "
                            "(CMU, 3ds Max, MakeHuman, Mixamo in any namespace, Rigify, Unreal, "
                            "Unity/Bandai-Namco, Daz and SMPL names) unless --map gives one. A "
                            "result that is upside down, has limbs off their source or a root "
                            "that does not travel is not written (unless --force).")
    parser.add_argument("input", help="a rigged USD file (kinskel rig)")
    parser.add_argument("motion", help="the BVH file")
    parser.add_argument("-o", "--output", required=True, help="the USD file to write")
    add_options(parser)
    parser.add_argument("--skeleton", help="prim path of the Skeleton (default: the only one)")
    parser.add_argument("--layer", action="store_true",
                        help="write only the animation's opinions, in a layer over the input")
    parser.set_defaults(run=run)


def run(args):
    from ..animation import retarget_file

    from .progress import progress_for

    with progress_for(args) as progress:
        report = retarget_file(args.input, args.motion, args.output, skeleton=args.skeleton,
                               report_path=args.report, overwrite=args.overwrite,
                               progress=progress, layer=args.layer, **motion_options(args)).report
    if not args.quiet:
        print(f"wrote {args.output}: {report['frames']} frames at {report['fps']:g} fps, "
              f"{len(report['map'])} joints mapped, {len(report['unmapped_target'])} target joints unmapped")
    return 0
