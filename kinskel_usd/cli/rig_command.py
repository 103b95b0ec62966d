"""``kinskel rig INPUT.usd -o OUTPUT.usda``: skeleton and binding for the body mesh."""
from __future__ import annotations

from ..options import PROPOSE_MODES, SPINE_DEPTHS


def add_parser(sub):
    parser = sub.add_parser("rig", help="build a skeleton inside the mesh and bind it",
                            description="Build a UsdSkel skeleton inside the body mesh from its "
                            "joint markers and bind the mesh to it. The input is never modified.")
    parser.add_argument("input", help="the USD file holding the mesh (and markers)")
    parser.add_argument("-o", "--output", required=True, help="the USD file to write")
    parser.add_argument("--markers", help="JSON markers in world space, instead of the stage's")
    add_proposal_arguments(parser)
    parser.add_argument("--mesh", help="prim path of the body mesh (default: the only mesh)")
    parser.add_argument("--report", help="write a JSON report of joints, contraction and timings")
    add_rig_arguments(parser)
    parser.add_argument("--overwrite", action="store_true", help="allow replacing the input file")
    parser.add_argument("--layer", action="store_true",
                        help="write only the rig's opinions, in a layer that sublayers the input")
    parser.set_defaults(run=run)


def add_rig_arguments(parser):
    """``--weights``, ``--max-influences``, ``--spine`` and ``--no-cache``: how the body is
    rigged (read back by :func:`rig_options`)."""
    parser.add_argument("--weights", choices=("heat", "rigid"), default="heat",
                        help="bone-heat skin weights (default) or rigid nearest-bone ones")
    parser.add_argument("--max-influences", type=int, default=4,
                        help="joints that may move one point (default 4)")
    parser.add_argument("--spine", choices=SPINE_DEPTHS, default="middle",
                        help="where the hips, spine, neck and head joints sit between the "
                        "body's front and back: in the middle, as game and DCC rigs have them "
                        "(default), or in the back, nearer the real spine (MakeHuman's rig)")
    parser.add_argument("--no-cache", action="store_true", help="do not reuse a cached contraction")


def rig_options(args):
    """The :class:`~kinskel_usd.options.RigOptions` of :func:`add_rig_arguments` and, where
    the command has them, of :func:`add_proposal_arguments`."""
    from ..options import RigOptions, axis_vector

    front = getattr(args, "front", None)
    return RigOptions(use_cache=not args.no_cache, weights=args.weights,
                      max_influences=args.max_influences, spine=args.spine,
                      propose=getattr(args, "propose", "auto"),
                      front=axis_vector(front) if front else None)


def add_proposal_arguments(parser, *, propose=True):
    """``--propose``, ``--front`` and ``--up``: how markers are proposed from the mesh."""
    if propose:
        parser.add_argument("--propose", choices=PROPOSE_MODES, default="auto",
                            help="propose markers from the mesh: when fewer than 9 are given "
                            "(auto, the default), for every standard joint not given "
                            "(missing), or never")
    parser.add_argument("--front", help="the direction the body faces, e.g. +Z or -X "
                        "(default: found from the toes)")
    parser.add_argument("--up", help="the body's up axis, e.g. +Y or +Z (default: the "
                        "stage's upAxis)")


def run(args):
    from .. import two_processes
    from ..options import axis_vector
    from .progress import progress_for

    if two_processes.can_fork():
        rig_file = two_processes.rig_file
    else:
        from ..api import rig_file

    with progress_for(args) as progress:
        result = rig_file(args.input, args.output, markers=args.markers, mesh=args.mesh,
                          report_path=args.report, options=rig_options(args),
                          overwrite=args.overwrite, progress=progress, layer=args.layer,
                          up=axis_vector(args.up) if args.up else None)
    if not args.quiet:
        contraction = result.report["contraction"]
        print(f"wrote {args.output}: {len(result.skeleton.names)} joints under "
              f"{result.skeleton_path}, mesh {result.mesh_path} bound "
              f"(contraction: {contraction['iterations']} iterations, area ratio "
              f"{contraction['area_ratio']:.3g}, cache {result.report['cache']})")
        proposed = [j for j in result.report["joints"] if j["source"] == "auto"]
        if proposed:
            print(f"  {len(proposed)} of the markers proposed from the mesh (confidence "
                  f"{min(j['confidence'] for j in proposed):.2f} to "
                  f"{max(j['confidence'] for j in proposed):.2f}; --report lists them)")
    return 0
