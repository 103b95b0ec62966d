"""``kinskel pose RIGGED.usd --joint J --rotate AXIS DEGREES -o POSED.usda``."""
from __future__ import annotations


def add_parser(sub):
    parser = sub.add_parser("pose", help="write a one-frame pose to check how the mesh bends",
                            description="Turn joints about their own axes and write the pose as a "
                            "one-frame SkelAnimation, to see an elbow or knee bend before any "
                            "motion exists. --joint and --rotate go in pairs and may repeat.")
    parser.add_argument("input", help="a rigged USD file")
    parser.add_argument("-o", "--output", required=True, help="the USD file to write")
    parser.add_argument("--joint", action="append", required=True, help="joint name (leaf), e.g. LeftForeArm")
    parser.add_argument("--rotate", action="append", nargs=2, metavar=("AXIS", "DEGREES"),
                        required=True, help="joint-local axis X, Y or Z and an angle in degrees")
    parser.add_argument("--skeleton", help="prim path of the Skeleton (default: the only one)")
    parser.add_argument("--overwrite", action="store_true", help="allow replacing the input file")
    parser.add_argument("--report", help="write a JSON report of what was written")
    parser.set_defaults(run=run)


def run(args):
    from ..animation import pose_file
    from ..errors import BadInputError

    if len(args.joint) != len(args.rotate):
        raise BadInputError(f"{len(args.joint)} --joint but {len(args.rotate)} --rotate: give one "
                            "--rotate AXIS DEGREES per --joint")
    turns = []
    for joint, (axis, degrees) in zip(args.joint, args.rotate):
        try:
            turns.append((joint, axis, float(degrees)))
        except ValueError:
            raise BadInputError(f"joint {joint!r}: {degrees!r} is not an angle in degrees") from None
    from ..api import write_report

    result = pose_file(args.input, args.output, turns, skeleton=args.skeleton,
                       overwrite=args.overwrite)
    if args.report:
        write_report(result.report, args.report)
    if not args.quiet:
        print(f"wrote {args.output}: pose {result.animation} at frame 1")
    return 0
