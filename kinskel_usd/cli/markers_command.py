"""``kinskel markers INPUT.usd -o OUTPUT.usda``: joint markers proposed from the mesh."""
from __future__ import annotations

from .rig_command import add_proposal_arguments


def add_parser(sub):
    parser = sub.add_parser("markers", help="propose joint markers on a humanoid mesh",
                            description="Propose the 19 standard joint markers (Hips, Spine, "
                            "Spine1, Neck, Head, each side's Arm, ForeArm, Hand, UpLeg, Leg, "
                            "Foot, ToeBase) on a standing humanoid from its shape, as marker "
                            "prims with kinskel:source = \"auto\" and a kinskel:confidence. "
                            "Markers already there (or given with --markers) are kept and the "
                            "others proposed around them. The input is never modified.")
    parser.add_argument("input", help="the USD file holding the mesh")
    parser.add_argument("-o", "--output", required=True, help="the USD file to write")
    parser.add_argument("--markers", help="JSON markers a person placed (world space)")
    parser.add_argument("--mesh", help="prim path of the body mesh (default: the only mesh)")
    parser.add_argument("--report", help="write a JSON report of the markers")
    parser.add_argument("--overwrite", action="store_true", help="allow replacing the input file")
    parser.add_argument("--layer", action="store_true",
                        help="write only the new markers, in a layer that sublayers the input")
    add_proposal_arguments(parser, propose=False)
    parser.set_defaults(run=run)


def run(args):
    from ..options import axis_vector
    from ..proposing import propose_markers_file

    result = propose_markers_file(args.input, args.output, markers=args.markers, mesh=args.mesh,
                                  up=axis_vector(args.up) if args.up else None,
                                  front=axis_vector(args.front) if args.front else None,
                                  overwrite=args.overwrite, layer=args.layer,
                                  report_path=args.report)
    if not args.quiet:
        markers = result.markers
        proposed = result.proposed
        print(f"wrote {args.output}: {len(proposed)} markers proposed, "
              f"{len(markers) - len(proposed)} given")
        for name, source, confidence in zip(markers.names, markers.sources, markers.confidence):
            print(f"  {name:14s} {source:4s} confidence {confidence:.2f}")
    return 0
