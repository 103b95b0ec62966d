"""``kinskel preview FILE.usd -o out.png``: pictures of a mesh, its skeleton or its motion."""
from __future__ import annotations


def add_parser(sub):
    parser = sub.add_parser("preview", help="draw the mesh and skeleton (or the motion) to a picture",
                            description="Front and side views of the mesh with the skeleton over "
                            "it, joints labelled; --frames N a contact sheet of the motion, --gif an "
                            "animation; --contraction the mesh after 1, 2, 4 and 6 contraction "
                            "iterations. Needs matplotlib (pip install 'kinskel_usd[preview]').")
    parser.add_argument("input", help="a USD file")
    parser.add_argument("-o", "--output", required=True, help="the picture (.png, or .gif)")
    parser.add_argument("--mesh", help="prim path of the body mesh")
    parser.add_argument("--frames", type=int, help="frames in a contact sheet of the motion")
    parser.add_argument("--gif", action="store_true", help="an animated GIF of the motion")
    parser.add_argument("--contraction", action="store_true", help="the contraction iterations")
    parser.add_argument("--report", help="write a JSON report (joints' pixel positions per view)")
    parser.set_defaults(run=run)


def run(args):
    from ..preview import preview_file

    from ..api import write_report

    pixels = preview_file(args.input, args.output, mesh=args.mesh, frames=args.frames, gif=args.gif,
                          contraction=args.contraction)
    if args.report:
        write_report({"input": args.input, "output": args.output,
                      "joint_pixels": {view: xy.tolist() for view, xy in pixels.items()}}, args.report)
    if not args.quiet:
        print(f"wrote {args.output}")
    return 0
