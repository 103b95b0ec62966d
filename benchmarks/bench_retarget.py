"""Benchmark of `kinskel retarget` (prints figures).

    python benchmarks/bench_retarget.py [--runs 3]

Median time of parse + retarget + write (in process) for the 2,752-frame CMU jump onto a
skeleton rigged from the 13k MakeHuman body (target <= 1.5 s), and for a 10,000-frame clip
made by repeating the jump's frames (target <= 3 s), with the time of each part.
"""
import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE.parent / "tests"))

import kinskel_usd  # noqa: E402
from kinskel_usd.motion.bvh import read_bvh  # noqa: E402
from realdata import DATA, import_makehuman_asset  # noqa: E402

JUMP = DATA / "motion/cmu_cgspeed/01_01_forward_jumps.bvh"


def long_clip(folder, frames):
    text = JUMP.read_text()
    head, body = text.split("MOTION")
    rows = body.strip().splitlines()[2:]
    rows = (rows * (frames // len(rows) + 1))[:frames]
    path = folder / f"long_{frames}.bvh"
    path.write_text(head + f"MOTION\nFrames: {frames}\nFrame Time: 0.008333\n" + "\n".join(rows) + "\n")
    return path


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--runs", type=int, default=3)
    args = parser.parse_args()
    folder = Path(tempfile.mkdtemp(prefix="kinskel-bench-"))
    asset, _ = import_makehuman_asset(folder)
    rig = folder / "rigged.usda"
    kinskel_usd.rig_file(asset, rig)
    for clip, target in ((JUMP, 1.5), (long_clip(folder, 10_000), 3.0)):
        totals, parses = [], []
        for _ in range(args.runs):
            started = time.perf_counter()
            read_bvh(clip)
            parses.append(time.perf_counter() - started)
            started = time.perf_counter()
            report = kinskel_usd.retarget_file(rig, clip, folder / "out.usdc", overwrite=True)
            totals.append(time.perf_counter() - started)
        print(f"{clip.name}: {report['frames']} frames; parse {statistics.median(parses):.3f} s; "
              f"parse + retarget + write (.usdc) {statistics.median(totals):.3f} s "
              f"(target <= {target} s), median of {args.runs}")
        started = time.perf_counter()
        kinskel_usd.retarget_file(rig, clip, folder / "out.usda", overwrite=True)
        print(f"  same, written as .usda: {time.perf_counter() - started:.3f} s")


if __name__ == "__main__":
    main()
