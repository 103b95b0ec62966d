"""`kinskel batch` on 4 characters x 6 clips (prints figures).

    python benchmarks/bench_batch.py

The sample humanoid at four sizes of its own (heights 1.6 to 1.9 m, so that each needs its
own contraction) and six clips (the built-in walk at two speeds, the CMU walk, the Rigify
idle, the MakeHuman walk, the CMU dance). Wall time of the whole batch with --jobs 1, with
--jobs 2 and on a local Dask cluster of 2 worker processes, each from empty outputs and
a cold contraction cache; and a rerun with nothing changed.
"""
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE.parent / "tests"))

from realdata import DATA  # noqa: E402


def library(folder):
    import numpy as np

    from kinskel_usd.geometry.sample_body import make_humanoid
    from kinskel_usd.mesh_files import MeshPart
    from kinskel_usd.model import Markers, PolygonMesh
    from kinskel_usd.motion.bvh import format_bvh
    from kinskel_usd.motion.walk_cycle import walk_cycle
    from kinskel_usd.sample import SAMPLE_MARKERS
    from kinskel_usd.geometry.clicking import markers_seen_from
    from kinskel_usd.geometry.surface import triangulate
    from kinskel_usd.usd.asset import build_asset
    from kinskel_usd.usd.output import new_stage, save_layer

    (folder / "chars").mkdir(parents=True)
    (folder / "clips").mkdir()
    for height in (1.6, 1.7, 1.8, 1.9):
        body = make_humanoid(height=height)
        mesh = PolygonMesh(body.points, body.face_counts, body.face_indices, name="Body")
        triangles, _ = triangulate(body.face_counts, body.face_indices)
        clicked = markers_seen_from(np.array([0, 0, 1.0]), body.points, triangles,
                                    {n: body.joints[n] for n in SAMPLE_MARKERS})
        stage = new_stage()
        build_asset(stage, "Humanoid", [MeshPart("Body", mesh)],
                    Markers(tuple(clicked), np.array(list(clicked.values()))),
                    up_axis="Y", meters_per_unit=1.0)
        save_layer(stage.GetRootLayer(), folder / "chars" / f"h{int(height * 100)}.usda")
    joints = {k: v for k, v in make_humanoid().joints.items()}
    (folder / "clips" / "walk.bvh").write_text(format_bvh(walk_cycle(joints)))
    (folder / "clips" / "walk_fast.bvh").write_text(format_bvh(walk_cycle(joints, cycles=4.0)))
    for name, source in (("cmu_walk", "cmu_cgspeed/02_01_walk.bvh"),
                         ("idle", "rigify_reactidle/003_genuine.bvh"),
                         ("mh_walk", "makehuman/walk1.bvh"), ("dance", "cmu_cgspeed/05_06_modern_dance.bvh")):
        shutil.copy(DATA / "motion" / source, folder / "clips" / f"{name}.bvh")
    (folder / "manifest.json").write_text(json.dumps({"characters": ["chars/*.usda"],
                                                      "motions": ["clips/*.bvh"]}))


def run(folder, *arguments, cache):
    env = dict(os.environ, KINSKEL_CACHE_DIR=str(cache))
    started = time.perf_counter()
    subprocess.run([sys.executable, "-m", "kinskel_usd", "--quiet", "batch",
                    str(folder / "manifest.json"), *arguments], check=True, env=env)
    return time.perf_counter() - started


def main():
    folder = Path(tempfile.mkdtemp(prefix="kinskel-batch-"))
    library(folder)
    figures = {}
    for label, arguments in (("--jobs 1", ["--jobs", "1"]), ("--jobs 2", ["--jobs", "2"])):
        figures[label] = run(folder, "-o", str(folder / label.strip("-").replace(" ", "")), *arguments,
                             cache=folder / f"cache{label[-1]}")
    import dask
    from distributed import LocalCluster

    # the workers take the environment they start in: a cold cache of their own
    os.environ["KINSKEL_CACHE_DIR"] = str(folder / "cache_dask")
    # without Dask's MALLOC_TRIM_THRESHOLD_ for its workers, as the README advises for
    # clusters that run kinskel (it turns off glibc's adaptive mmap threshold, and every
    # large numpy array then costs fresh pages: 13-20 % slower here)
    environ = {k: v for k, v in dask.config.get("distributed.nanny.pre-spawn-environ").items()
               if k != "MALLOC_TRIM_THRESHOLD_"}
    with dask.config.set({"distributed.nanny.pre-spawn-environ": environ}), \
            LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None) as cluster:
        figures["Dask, 2 local workers"] = run(folder, "-o", str(folder / "dask"), "--scheduler",
                                               cluster.scheduler_address, cache=folder / "cache_dask")
    figures["rerun, nothing changed"] = run(folder, "-o", str(folder / "jobs2"), "--jobs", "2",
                                            cache=folder / "cache2")
    for label, seconds in figures.items():
        print(f"{label:26s} {seconds:6.2f} s")
    print(f"--jobs 2 over --jobs 1: {figures['--jobs 1'] / figures['--jobs 2']:.2f}x; Dask over the "
          f"process pool: {figures['Dask, 2 local workers'] / figures['--jobs 2']:.2f}")


if __name__ == "__main__":
    main()
