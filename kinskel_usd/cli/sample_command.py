"""``kinskel sample -o DIR``: write the built-in humanoid with its markers."""
from __future__ import annotations


def add_parser(sub):
    parser = sub.add_parser("sample", help="write the built-in humanoid (mesh + markers) as USD",
                            description="Write the humanoid kinskel generates itself (watertight, "
                            "straight limbs, A-pose, 19 markers) to DIR/humanoid.usda, with its "
                            "exact joint centres in DIR/humanoid.joints.json.")
    parser.add_argument("-o", "--output", default="samples", help="folder (default: samples)")
    parser.add_argument("--report", help="write a JSON report of what was written")
    parser.set_defaults(run=run)


def run(args):
    from ..sample import write_sample

    from ..api import write_report

    paths = write_sample(args.output)
    if args.report:
        write_report({"output": [str(p) for p in paths]}, args.report)
    if not args.quiet:
        print("wrote " + ", ".join(str(p) for p in paths))
    return 0
