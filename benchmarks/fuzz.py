"""More fuzzing than CI runs (prints figures).

    python benchmarks/fuzz.py [--examples 2000]

Runs the hypothesis tests of the BVH and markers readers (random mutations of a real BVH
file, random bytes as markers JSON) with many more examples than the 150 of CI; a failure
prints hypothesis's smallest failing example.
"""
import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--examples", type=int, default=2000)
    args = parser.parse_args()
    env = dict(os.environ, KINSKEL_FUZZ_EXAMPLES=str(args.examples))
    started = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                           str(HERE.parent / "tests" / "test_robustness.py"), "-k", "fuzzed"],
                          env=env, cwd=HERE.parent)
    print(f"fuzzing: {args.examples} examples per reader, {time.perf_counter() - started:.1f} s, "
          f"{'no failure' if done.returncode == 0 else 'FAILED'}")
    sys.exit(done.returncode)


if __name__ == "__main__":
    main()
