"""Benchmark of `kinskel demo` end to end, as a user runs it (prints figures).

    python benchmarks/bench_demo.py [--runs 3]

Median wall time of the command (Python start-up included) writing the humanoid, the walk,
demo.usda, demo.usdz and the pictures (target <= 20 s).
"""
import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--runs", type=int, default=3)
    args = parser.parse_args()
    times = []
    for _ in range(args.runs):
        folder = tempfile.mkdtemp(prefix="kinskel-demo-")
        started = time.perf_counter()
        subprocess.run([sys.executable, "-m", "kinskel_usd", "--quiet", "demo", "-o", folder],
                       check=True, cwd=HERE.parent)
        times.append(time.perf_counter() - started)
    print(f"kinskel demo: median {statistics.median(times):.2f} s over {args.runs} runs "
          f"(target <= 20 s); files in {folder}: "
          + ", ".join(sorted(p.name for p in Path(folder).iterdir())))


if __name__ == "__main__":
    main()
