"""``kinskel import MESH -o OUT.usda [--markers FILE.json]``: a mesh file as a USD asset."""
from __future__ import annotations


def add_parser(sub):
    parser = sub.add_parser("import", help="write a USD asset from a mesh file and markers",
                            description="Write a USD asset from a mesh file (OBJ, PLY, OFF, STL, "
                            "glTF/GLB) and joint markers. Coordinates are never rescaled.")
    parser.add_argument("mesh", help="the mesh file")
    parser.add_argument("-o", "--output", required=True, help="the USD file to write")
    parser.add_argument("--markers", help='JSON {"JointName": [x, y, z], ...} in the mesh '
                        "file's coordinates")
    parser.add_argument("--up-axis", default="Y", choices=("Y", "Z", "y", "z"),
                        help="the mesh's up axis (default Y)")
    parser.add_argument("--meters-per-unit", type=float, default=None,
                        help="metres per mesh unit (default 1 for glTF/GLB, whose unit is the "
                        "metre; else 0.01, centimetres)")
    parser.add_argument("--overwrite", action="store_true", help="allow replacing an input file")
    parser.add_argument("--report", help="write a JSON report of what was written")
    parser.set_defaults(run=run)


def run(args):
    from ..api import import_mesh

    from ..api import write_report

    result = import_mesh(args.mesh, args.output, markers=args.markers, up_axis=args.up_axis,
                         meters_per_unit=args.meters_per_unit, overwrite=args.overwrite)
    if args.report:
        write_report(result.report, args.report)
    if not args.quiet:
        print(f"wrote {args.output} ({', '.join(result.meshes)})")
    return 0
