"""``kinskel batch`` on worker processes and on real Dask (a LocalCluster, and a scheduler
and workers started as processes): outputs equal to what ``kinskel rig``/``retarget`` write
alone, reruns that skip what is done, killed workers and a killed batch, broken inputs."""
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from kinskel_usd.cli.main import main
from realdata import DATA, need_data
from usdcheck import assert_valid_usdskel

ROOT = Path(__file__).resolve().parents[2]


def _kinskel(*arguments, **kwargs):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    return subprocess.Popen([sys.executable, "-m", "kinskel_usd", *arguments], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kwargs)


@pytest.fixture(scope="module")
def library(tmp_path_factory):
    """Two characters and two clips, and the manifest that names them."""
    need_data()
    folder = tmp_path_factory.mktemp("library")
    assert main(["--quiet", "demo", "-o", str(folder / "demo")]) == 0
    (folder / "chars").mkdir()
    (folder / "clips").mkdir()
    for name in ("ada", "bo"):
        shutil.copy(folder / "demo" / "humanoid.usda", folder / "chars" / f"{name}.usda")
    shutil.copy(folder / "demo" / "walk.bvh", folder / "clips" / "walk.bvh")
    shutil.copy(DATA / "motion/rigify_reactidle/003_genuine.bvh", folder / "clips" / "idle.bvh")
    (folder / "manifest.json").write_text(json.dumps({"characters": ["chars/*.usda"],
                                                      "motions": ["clips/*.bvh"]}))
    return folder


def _report(outdir):
    return json.loads((outdir / "batch.json").read_text())


def test_the_progress_lines_count_items_and_time_left(library, tmp_path, capsys):
    import re

    outdir = tmp_path / "out"
    assert main(["batch", str(library / "manifest.json"), "-o", str(outdir), "--jobs", "2"]) == 0
    lines = [line for line in capsys.readouterr().err.splitlines() if line.startswith("[")]
    assert len(lines) == 6
    counted = [tuple(map(int, re.search(r"(\d+) done, (\d+) skipped, (\d+) failed", line).groups()))
               for line in lines]
    assert counted[-1] == (6, 0, 0) and all(sum(c) == k for k, c in enumerate(counted, 1))
    left = [float(re.search(r"about (\d+) s left", line).group(1)) for line in lines]
    assert left[-1] == 0 and max(left) > 0  # the estimate runs from the batch's start


def test_a_batch_on_processes_writes_what_the_commands_write_alone(library, tmp_path):
    outdir = tmp_path / "out"
    assert main(["--quiet", "batch", str(library / "manifest.json"), "-o", str(outdir), "--jobs", "2"]) == 0
    report = _report(outdir)
    assert (report["done"], report["failed"]) == (6, 0)
    assert main(["--quiet", "rig", str(library / "chars/ada.usda"), "-o", str(tmp_path / "ada.usda")]) == 0
    assert (tmp_path / "ada.usda").read_bytes() == (outdir / "ada/rigged.usda").read_bytes()
    assert main(["--quiet", "retarget", str(outdir / "ada/rigged.usda"), str(library / "clips/idle.bvh"),
                 "-o", str(tmp_path / "idle.usda")]) == 0
    assert (tmp_path / "idle.usda").read_bytes() == (outdir / "ada/idle.usda").read_bytes()
    for item in report["items"]:
        assert_valid_usdskel(item["output"])
    stamps = {p: p.stat().st_mtime_ns for p in outdir.rglob("*.usda")}
    started = time.perf_counter()
    assert main(["--quiet", "batch", str(library / "manifest.json"), "-o", str(outdir)]) == 0
    assert time.perf_counter() - started < 10
    assert _report(outdir)["skipped"] == 6
    assert stamps == {p: p.stat().st_mtime_ns for p in outdir.rglob("*.usda")}
    (library / "clips" / "walk.bvh").touch()  # same bytes: still up to date
    assert main(["--quiet", "batch", str(library / "manifest.json"), "-o", str(outdir)]) == 0
    assert _report(outdir)["skipped"] == 6


def test_broken_inputs_fail_with_their_reason_and_the_rest_is_done(library, tmp_path):
    folder = tmp_path / "mixed"
    shutil.copytree(library / "chars", folder / "chars")
    shutil.copytree(library / "clips", folder / "clips")
    (folder / "chars" / "broken.usda").write_text("#usda 1.0\ndef Xform \"X\" {\n")
    (folder / "clips" / "noise.bvh").write_bytes(os.urandom(4096))
    (folder / "manifest.json").write_text(json.dumps({"characters": ["chars/*.usda"],
                                                      "motions": ["clips/*.bvh"]}))
    assert main(["--quiet", "batch", str(folder / "manifest.json"), "-o", str(folder / "out")]) == 1
    report = _report(folder / "out")
    failed = {item["id"]: item["reason"] for item in report["items"] if item["status"] == "failed"}
    assert "broken/rigged" in failed and "broken/walk" in failed
    assert "ada/noise" in failed and "not a BVH" in failed["ada/noise"]
    assert report["done"] == 6 and report["failed"] == 6  # ada and bo: rig, walk, idle done
    assert main(["--quiet", "batch", str(tmp_path / "nope.json"), "-o", str(tmp_path / "o")]) == 2


def test_commands_for_a_farm_queue(library, tmp_path):
    assert main(["--quiet", "batch", str(library / "manifest.json"), "-o", str(tmp_path / "out"),
                 "--emit-commands", str(tmp_path / "jobs.txt")]) == 0
    lines = (tmp_path / "jobs.txt").read_text().splitlines()
    assert len(lines) == 6 and lines[0].startswith("kinskel rig ") and "retarget" in lines[1]
    for line in lines:  # each runs as it is, in this order
        assert main(line.split()[1:] + ["--quiet"]) == 0


def _cmdline(pid):
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes()
    except OSError:
        return b""


def _children(pid):
    done = subprocess.run(["pgrep", "-P", str(pid)], capture_output=True, text=True)
    return [int(p) for p in done.stdout.split()]


def test_a_killed_worker_is_retried_and_a_killed_batch_resumes(library, tmp_path):
    outdir = tmp_path / "out"
    batch = _kinskel("batch", str(library / "manifest.json"), "-o", str(outdir), "--jobs", "2")
    end = time.time() + 60
    workers = []
    while time.time() < end and len(workers) < 2:
        workers = [pid for pid in _children(batch.pid) if b"spawn_main" in _cmdline(pid)]
        time.sleep(0.05)
    time.sleep(0.5)  # the workers have items by now
    os.kill(workers[0], signal.SIGKILL)
    batch.wait(timeout=300)
    assert batch.returncode == 0, batch.stderr.read()
    report = _report(outdir)
    assert report["done"] == 6 and sum(item["retries"] for item in report["items"]) >= 1
    # a batch killed in the middle, then run again: only what did not finish runs
    shutil.rmtree(outdir)
    batch = _kinskel("--quiet", "batch", str(library / "manifest.json"), "-o", str(outdir), "--jobs", "1",
                     start_new_session=True)
    while time.time() < end + 120 and not list(outdir.rglob("rigged.usda")):
        time.sleep(0.05)
    os.killpg(batch.pid, signal.SIGKILL)
    batch.wait()
    finished = {p: p.stat().st_mtime_ns for p in outdir.rglob("*.usda")}
    assert finished and not [p for p in outdir.rglob(".*.usda*") if p.is_file()]  # no partial file
    assert main(["--quiet", "batch", str(library / "manifest.json"), "-o", str(outdir)]) == 0
    report = _report(outdir)
    assert report["skipped"] >= len(finished) and report["done"] == 6 - report["skipped"]
    assert all(p.stat().st_mtime_ns == t for p, t in finished.items())


def test_on_a_dask_local_cluster_and_on_scheduler_and_worker_processes(library, tmp_path):
    pytest.importorskip("distributed")
    from distributed import LocalCluster

    import kinskel_usd

    expected = tmp_path / "alone"
    assert main(["--quiet", "batch", str(library / "manifest.json"), "-o", str(expected)]) == 0
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:
        report = kinskel_usd.batch(library / "manifest.json", tmp_path / "local",
                                   scheduler=cluster.scheduler_address)
    assert (report["done"], report["failed"]) == (6, 0)
    for item in report["items"]:
        relative = Path(item["output"]).relative_to(tmp_path / "local")
        assert Path(item["output"]).read_bytes() == (expected / relative).read_bytes()
    port = 8786 + os.getpid() % 1000
    dask = shutil.which("dask", path=os.path.dirname(sys.executable)) or "dask"
    scheduler = subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", str(port),
                                  "--no-dashboard"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    workers = [subprocess.Popen([dask, "worker", f"tcp://127.0.0.1:{port}", "--nthreads", "1",
                                 "--no-dashboard"], env=env, stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL) for _ in range(2)]
    try:
        time.sleep(3)
        assert main(["--quiet", "batch", str(library / "manifest.json"), "-o", str(tmp_path / "remote"),
                     "--scheduler", f"tcp://127.0.0.1:{port}"]) == 0
        report = _report(tmp_path / "remote")
        assert report["done"] == 6
        for item in report["items"]:
            relative = Path(item["output"]).relative_to(tmp_path / "remote")
            assert Path(item["output"]).read_bytes() == (expected / relative).read_bytes()
    finally:
        for process in workers + [scheduler]:
            process.terminate()
        for process in workers + [scheduler]:
            process.wait(timeout=30)


@pytest.mark.parametrize("allowed, retries", [(0, 2), (3, 0)],
                         ids=["a scheduler that never resends", "a scheduler that resends"])
def test_a_killed_dask_worker_is_retried_as_many_times_as_asked(library, tmp_path, monkeypatch,
                                                                 allowed, retries):
    pytest.importorskip("distributed")
    import threading

    import dask
    from distributed import LocalCluster

    import kinskel_usd

    monkeypatch.setenv("KINSKEL_CACHE_DIR", str(tmp_path / "cold"))  # rigs that take a while
    outdir = tmp_path / "out"
    with dask.config.set({"distributed.scheduler.allowed-failures": allowed}):
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                          dashboard_address=None) as cluster:
            workers = [w.process.pid for w in cluster.workers.values()]

            def kill_when_a_rig_starts():
                end = time.time() + 60
                while time.time() < end and not list((outdir / ".kinskel-batch").glob("*rigged*")):
                    time.sleep(0.02)
                time.sleep(0.2)
                os.kill(workers[0], signal.SIGKILL)

            threading.Thread(target=kill_when_a_rig_starts, daemon=True).start()
            report = kinskel_usd.batch(library / "manifest.json", outdir, retries=retries,
                                       scheduler=cluster.scheduler_address)
    if retries:  # sent again from kinskel's side: the scheduler gave up at once
        assert (report["done"], report["failed"]) == (6, 0)
        assert sum(item["retries"] for item in report["items"]) >= 1
        for item in report["items"]:
            assert_valid_usdskel(item["output"])
    else:  # the scheduler sent it again, and its new worker refused it
        died = [item for item in report["items"] if "its worker died once" in item.get("reason", "")]
        assert died and report["failed"] >= 1 and report["done"] >= 1, report["items"]
        assert all(not Path(item["output"]).exists() for item in died)
