"""``kinskel demo [-o DIR] [--motion FILE.bvh]``: the whole job on the built-in sample."""
from __future__ import annotations


def add_parser(sub):
    parser = sub.add_parser("demo", help="rig, skin and animate the built-in humanoid",
                            description="Generate the built-in humanoid with its markers and a walk "
                            "cycle (written as BVH), rig it, bind it and retarget the walk onto it: "
                            "DIR/demo.usda and DIR/demo.usdz.")
    parser.add_argument("-o", "--output", default="kinskel_demo", help="folder (default: kinskel_demo)")
    parser.add_argument("--motion", help="a BVH clip instead of the built-in walk")
    parser.add_argument("--report", help="also write the report (always in DIR/demo.json) here")
    parser.set_defaults(run=run)


def run(args):
    from ..animation import demo

    from .progress import progress_for

    with progress_for(args) as progress:
        done = demo(args.output, motion=args.motion, progress=progress).report
    if args.report:
        from ..api import write_report

        write_report(done, args.report)
    if not args.quiet:
        moved = done["retarget"]
        print(f"wrote {done['usda']} and {done['usdz']}: the humanoid ({len(done['rig']['joints'])} "
              f"joints) walking, {moved['frames']} frames at {moved['fps']:g} fps")
        print(f"  from {done['asset']} (mesh and markers) and {done['motion']}; report {done['report']}")
        if done["pictures"]:
            print(f"  pictures: {', '.join(done['pictures'])}")
        print(f"  open it: usdview {done['usda']} | Blender: File > Import > Universal Scene "
              f"Description (Armatures on) | Quick Look / AR: {done['usdz']}")
    return 0
