"""``kinskel batch MANIFEST -o OUTDIR``: a library of characters rigged and animated."""
from __future__ import annotations

import sys


def add_parser(sub):
    parser = sub.add_parser("batch", help="rig a library of characters and put motions on them",
                            description="Rig every character of a manifest (JSON or TOML: "
                            '{"characters": ["chars/*.usda"], "motions": ["clips/*.bvh"], '
                            '"options": {"rig": {...}, "retarget": {...}}}) to '
                            "OUTDIR/<character>/rigged.usda and retarget every motion onto each "
                            "to OUTDIR/<character>/<motion>.usda; OUTDIR/batch.json reports every "
                            "item. Outputs up to date are skipped. Exit 0 when all items are done "
                            "or skipped, 1 when some failed, 2 for a bad manifest.")
    parser.add_argument("manifest")
    parser.add_argument("-o", "--outdir", required=True)
    parser.add_argument("--jobs", type=int, help="local worker processes (default: the cores)")
    parser.add_argument("--scheduler", help="tcp://HOST:PORT of a Dask scheduler (extra: dask)")
    parser.add_argument("--retries", type=int, default=2,
                        help="times an item whose worker died is sent again (default 2)")
    parser.add_argument("--force", action="store_true", help="redo items that are up to date")
    parser.add_argument("--emit-commands", help="write the kinskel commands, one per line, "
                        "instead of running them")
    parser.set_defaults(run=run)


def run(args):
    import time

    from ..batch_run import batch

    started = time.perf_counter()
    counts = {"done": 0, "skipped": 0, "failed": 0}

    def progress(item, done, total):
        counts[item["status"]] = counts.get(item["status"], 0) + 1
        if args.quiet:
            return
        run = counts["done"] + counts["failed"]  # skipped items take no time
        elapsed = time.perf_counter() - started
        left = elapsed / run * (total - done) if run else 0.0
        reason = f": {item.get('reason')}" if item["status"] == "failed" else ""
        print(f"[{done}/{total}] {item['status']:7s} {item['id']} ({item.get('seconds', 0):.1f} s; "
              f"{counts['done']} done, {counts['skipped']} skipped, {counts['failed']} failed; "
              f"about {left:.0f} s left){reason}", file=sys.stderr, flush=True)

    report = batch(args.manifest, args.outdir, scheduler=args.scheduler, jobs=args.jobs,
                   retries=args.retries, force=args.force, emit_commands=args.emit_commands,
                   progress=progress)
    if args.emit_commands:
        if not args.quiet:
            print(f"wrote {args.emit_commands}: {report['items']} commands")
        return 0
    if not args.quiet:
        print(f"{args.outdir}/batch.json: {report['done']} done, {report['skipped']} skipped, "
              f"{report['failed']} failed in {report['seconds']:.1f} s")
    return 1 if report["failed"] else 0
