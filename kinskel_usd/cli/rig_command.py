"""``kinskel rig INPUT.usd -o OUTPUT.usda``: skeleton and binding for the body mesh."""
from __future__ import annotations


def add_parser(sub):
    parser = sub.add_parser("rig", help="build a skeleton inside the mesh and bind it",
                            description="Build a UsdSkel skeleton inside the body mesh from its "
                            "joint markers and bind the mesh to it. The input is never modified.")
    parser.add_argument("input", help="the USD file holding the mesh (and markers)")
    parser.add_argument("-o", "--output", required=True, help="the USD file to write")
    parser.add_argument("--markers", help="JSON markers in world space, instead of the stage's")
    parser.add_argument("--mesh", help="prim path of the body mesh (default: the only mesh)")
    parser.add_argument("--report", help="write a JSON report of joints, contraction and timings")
    parser.add_argument("--weights", choices=("heat", "rigid"), default="heat",
                        help="bone-heat skin weights (default) or rigid nearest-bone ones")
    parser.add_argument("--max-influences", type=int, default=4,
                        help="joints that may move one point (default 4)")
    parser.add_argument("--no-cache", action="store_true", help="do not reuse a cached contraction")
    parser.add_argument("--overwrite", action="store_true", help="allow replacing the input file")
    parser.add_argument("--layer", action="store_true",
                        help="write only the rig's opinions, in a layer that sublayers the input")
    parser.set_defaults(run=run)


def run(args):
    from ..api import rig_file
    from ..options import RigOptions
    from .progress import progress_for

    with progress_for(args) as progress:
        result = rig_file(args.input, args.output, markers=args.markers, mesh=args.mesh,
                          report_path=args.report,
                          options=RigOptions(use_cache=not args.no_cache, weights=args.weights,
                                             max_influences=args.max_influences),
                          overwrite=args.overwrite, progress=progress, layer=args.layer)
    if not args.quiet:
        contraction = result.report["contraction"]
        print(f"wrote {args.output}: {len(result.skeleton.names)} joints under "
              f"{result.skeleton_path}, mesh {result.mesh_path} bound "
              f"(contraction: {contraction['iterations']} iterations, area ratio "
              f"{contraction['area_ratio']:.3g}, cache {result.report['cache']})")
    return 0
