"""Benchmark of `kinskel rig` on the 13k-vertex MakeHuman body (prints figures).

    python benchmarks/bench_rig.py [--runs 5]

Prints the median time of each stage and of the whole rig run (in process: open, rig,
save), the median of a second run after moving one marker (contraction cache warm), the
contraction iterations, and peak memory. Targets (issue #2): whole run <= 1.5 s, second
run <= 0.3 s on the project's 2-core machines.
"""
import argparse
import resource
import statistics
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path


HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE.parent / "tests"))

import kinskel_usd  # noqa: E402
from kinskel_usd.options import RigOptions  # noqa: E402
from realdata import body, import_makehuman_asset  # noqa: E402


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--runs", type=int, default=5)
    args = parser.parse_args()
    folder = Path(tempfile.mkdtemp(prefix="kinskel-bench-"))
    asset, markers = import_makehuman_asset(folder)
    points, triangles, _, _ = body("mh_base_neutral")

    cold, stages = [], {}
    tracemalloc.start()
    for run in range(args.runs):
        started = time.perf_counter()
        result = kinskel_usd.rig_file(asset, folder / "rigged.usda",
                                      options=RigOptions(use_cache=False))
        cold.append(time.perf_counter() - started)
        for stage, seconds in result.report["timings_s"].items():
            stages.setdefault(stage, []).append(seconds)
    traced_peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()

    cache = folder / "cache"
    kinskel_usd.rig_file(asset, folder / "rigged.usda", options=RigOptions(cache_dir=str(cache)))
    warm = []
    moved = dict(markers)
    for run in range(args.runs):
        moved["LeftLeg"] = markers["LeftLeg"] + [0, 0.05 * (run + 1), 0]
        started = time.perf_counter()
        result = kinskel_usd.rig_file(asset, folder / "rigged.usda",
                                      markers={k: v.tolist() for k, v in moved.items()},
                                      options=RigOptions(cache_dir=str(cache)))
        warm.append(time.perf_counter() - started)
        assert result.report["cache"] == "hit"

    command = [sys.executable, "-m", "kinskel_usd", "--quiet", "rig", str(asset), "-o",
               str(folder / "cli.usda"), "--no-cache"]
    cli = []
    for run in range(3):
        started = time.perf_counter()
        subprocess.run(command, check=True)
        cli.append(time.perf_counter() - started)

    contraction = result.report["contraction"]
    print(f"mesh: mh_base_neutral.obj, {len(points)} vertices, {len(triangles)} triangles, "
          f"19 markers; {args.runs} runs, medians")
    for stage, values in stages.items():
        print(f"  stage {stage:20s} {statistics.median(values):7.3f} s")
    print(f"  whole rig run (open+rig+save) {statistics.median(cold):7.3f} s  (target <= 1.5 s)")
    print(f"  second run, one marker moved  {statistics.median(warm):7.3f} s  (target <= 0.3 s)")
    print(f"  kinskel rig command, with Python start-up {statistics.median(cli):7.3f} s")
    print(f"  contraction: {contraction['iterations']} iterations, area ratio "
          f"{contraction['area_ratio']:.4f}, volume ratio {contraction['volume_ratio']:.2e}")
    print(f"  peak memory: {traced_peak / 2**20:.0f} MiB traced allocations, "
          f"{resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MiB process peak RSS")


if __name__ == "__main__":
    main()
