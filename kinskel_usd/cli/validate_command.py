"""``kinskel validate FILE``: usd-core's validators plus the UsdSkel rules they miss."""
from __future__ import annotations


def add_parser(sub):
    parser = sub.add_parser("validate", help="check a USD file's UsdSkel setup (any file)",
                            description="Run usd-core's validators and the UsdSkel rules they miss "
                            "(joint paths and order, unique leaf names, bind/rest consistency, "
                            "influence layout, range and normalisation, animation completeness, a "
                            "real skinning evaluation). One line per problem; exit 0 when there is "
                            "no error, 1 otherwise.")
    parser.add_argument("input", help="a .usda, .usdc, .usd or .usdz file")
    parser.add_argument("--strict", action="store_true", help="warnings fail too")
    parser.add_argument("--report", help="write the problems as JSON")
    parser.set_defaults(run=run)


def run(args):
    from ..api import write_report
    from ..usd.read import open_stage
    from ..usd.validate import validate_stage

    stage = open_stage(args.input)
    problems = validate_stage(stage, usdz=args.input.lower().endswith(".usdz"))
    for problem in problems:
        print(problem.line())
    errors = sum(p.severity == "error" for p in problems)
    warnings = len(problems) - errors
    if not args.quiet:
        print(f"{args.input}: {errors} error(s), {warnings} warning(s)")
    if args.report:
        write_report({"input": args.input, "problems": [p.__dict__ for p in problems]}, args.report)
    return 1 if errors or (args.strict and warnings) else 0
