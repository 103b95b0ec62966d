"""Running a batch: local worker processes, or a Dask distributed cluster.

Rigs go first; each character's retargets are sent once its rig is back. A worker that
dies (killed, out of memory) takes its items with it: they are sent again, up to
``retries`` times, then reported failed. ``OUTDIR/batch.json`` reports every item: inputs,
output, status, the reason of a failure, time, warnings and retries.
"""
from __future__ import annotations

import json
import os
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

from .batch_items import attempts, attempts_file, commands, plan, run_item, times, up_to_date
from .errors import BadInputError
from .files import write_text


def batch(manifest, outdir, *, scheduler=None, jobs=None, retries=2, force=False,
          emit_commands=None, progress=None):
    """Rig every character of a manifest and put every motion on each.

    Parameters
    ----------
    manifest : str or Path
        JSON or TOML (see :mod:`kinskel_usd.batch_items`).
    outdir : str or Path
    scheduler : str, optional
        ``tcp://HOST:PORT`` of a Dask scheduler (the ``dask`` extra); default local worker
        processes.
    jobs : int, optional
        Local worker processes; default the machine's cores.
    retries : int
        Times an item whose worker died is sent again.
    force : bool
        Redo items whose outputs are up to date.
    emit_commands : str or Path, optional
        Write one ``kinskel`` command per line, in dependency order, instead of running.
    progress : callable(report of one item, done count, total), optional

    Returns
    -------
    dict
        The report written to ``OUTDIR/batch.json``.

    Raises
    ------
    BadInputError
        A manifest that cannot be read.
    """
    outdir = Path(outdir)
    items = plan(manifest, outdir)
    if emit_commands:  # the output folders made now, so that every command runs as it is
        for item in items:
            Path(item["output"]).parent.mkdir(parents=True, exist_ok=True)
        write_text(emit_commands, "\n".join(commands(items)) + "\n")
        return {"manifest": str(manifest), "commands": str(emit_commands), "items": len(items)}
    outdir.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    known = {} if force else _up_to_date(items)  # skipped here: no worker to start for them
    todo = [item for item in items if item["id"] not in known]
    if progress:
        for count, result in enumerate(known.values(), 1):
            progress(result, count, len(items))
    if not todo:
        results = known
    elif scheduler:
        results = _on_dask(todo, known, scheduler, retries, force, progress, len(items))
    else:
        results = _on_processes(todo, known, jobs or os.cpu_count() or 1, retries, force,
                                progress, len(items))
    reports = []
    for item in items:
        result = results.get(item["id"]) or {"id": item["id"], "status": "failed",
                                             "reason": "not run (the batch was stopped)"}
        inputs = [item["input"]] + ([item["motion"]] if item["kind"] == "retarget" else []) + \
            ([item["markers"]] if item.get("markers") else [])
        reports.append({**result, "inputs": inputs, "output": item["output"],
                        "retries": max(attempts(item) - 1, 0)})
    counts = {s: sum(r["status"] == s for r in reports) for s in ("done", "skipped", "failed")}
    report = {"manifest": str(Path(manifest).resolve()), "outdir": str(outdir.resolve()),
              "executor": scheduler or f"{jobs or os.cpu_count()} local processes",
              "seconds": round(time.perf_counter() - started, 3), **counts, "items": reports}
    write_text(outdir / "batch.json", json.dumps(report, indent=2) + "\n")
    return report


def _up_to_date(items):
    """Results of the items whose outputs are up to date, found without a worker."""
    known = {}
    for item in items:  # rigs come before the retargets that need them
        if item["kind"] == "retarget" and known.get(item["after"], {}).get("status") != "skipped":
            continue
        if up_to_date(item):
            known[item["id"]] = {"id": item["id"], "kind": item["kind"], "status": "skipped",
                                 "output": item["output"], "seconds": 0.0, "warnings": []}
    return known


def _ready_and_later(items, known):
    """``(ready, later)``: the items that can run now (rigs, and retargets whose rig is
    known already), and the other retargets by the id of the rig they wait for."""
    ready, later = [], {}
    for item in items:
        if item["kind"] == "retarget" and item["after"] not in known:
            later.setdefault(item["after"], []).append(item)
        else:
            ready.append(item)
    return ready, later


def _reset_attempts(items):
    for item in items:
        attempts_file(item).unlink(missing_ok=True)


def _on_processes(items, known, jobs, retries, force, progress, total):
    """Items on a pool of worker processes; a broken pool (a worker died) is replaced and
    its unfinished items sent again."""
    import multiprocessing

    _reset_attempts(items)
    by_id = {item["id"]: item for item in items}
    waiting, later = _ready_and_later(items, known)
    results, tries = dict(known), {}
    context = multiprocessing.get_context("spawn")
    pool = ProcessPoolExecutor(max_workers=jobs, mp_context=context)
    running = {}
    try:
        while waiting or running:
            while waiting:
                item = waiting.pop(0)
                after = results.get(item.get("after")) if item.get("after") else None
                running[pool.submit(run_item, item, force, after)] = item["id"]
            done, _ = wait(running, return_when=FIRST_COMPLETED)
            broken = False
            for future in done:
                key = running.pop(future)
                try:
                    results[key] = future.result()
                except BrokenProcessPool:
                    broken = True
                    tries[key] = tries.get(key, 0) + 1
                    if tries[key] > retries:
                        results[key] = {"id": key, "status": "failed",
                                        "reason": f"its worker died {times(tries[key])}"}
                    else:
                        waiting.append(by_id[key])
                    continue
                if progress:
                    progress(results[key], len(results), total)
                waiting.extend(later.pop(key, []))
            if broken:
                for future, key in list(running.items()):  # the pool is gone: all of them
                    running.pop(future)
                    tries[key] = tries.get(key, 0) + 1
                    waiting.append(by_id[key])
                pool.shutdown(wait=False, cancel_futures=True)
                pool = ProcessPoolExecutor(max_workers=jobs, mp_context=context)
    except KeyboardInterrupt:
        pool.shutdown(wait=True, cancel_futures=True)  # running items finish atomically
        raise
    pool.shutdown(wait=True)
    return results


def _on_dask(items, known, scheduler, retries, force, progress, total):
    """Items on a Dask distributed cluster. An item whose worker died is sent again, by the
    scheduler (its own ``allowed-failures``) or, once that gives up, from here, until
    workers have started it ``retries + 1`` times; the worker counts the starts on disk
    and refuses one more, so ``retries`` holds whatever the scheduler's setting."""
    try:
        import dask
        from distributed import Client, as_completed
    except ImportError:
        raise BadInputError("--scheduler needs Dask: pip install 'kinskel_usd[dask]'") from None
    _reset_attempts(items)
    with dask.config.set({"distributed.scheduler.allowed-failures": retries}):
        client = Client(scheduler, timeout="30s")
    try:
        # a character's retargets are sent once its rig is back, as plain data: a retarget
        # that waited on the rig's future would be kept on the worker holding it, and one
        # worker would get all of a character's clips
        ready, later = _ready_and_later(items, known)
        results, keys, by_id = dict(known), {}, {item["id"]: item for item in items}

        def send(item):
            after = results.get(item["after"]) if item.get("after") else None
            future = client.submit(run_item, item, force, after, retries, pure=False,
                                   key=f"kinskel-{item['id']}-{time.time_ns()}")
            keys[future.key] = item["id"]
            return future

        running = as_completed([send(item) for item in ready])
        for future in running:
            key = keys[future.key]
            try:
                results[key] = future.result()
            except Exception as error:  # noqa: BLE001 - KilledWorker and the like
                if attempts(by_id[key]) <= retries:
                    running.add(send(by_id[key]))
                    continue
                results[key] = {"id": key, "status": "failed",
                                "reason": f"its worker died {times(attempts(by_id[key]))} "
                                          f"({type(error).__name__})"}
            if progress:
                progress(results[key], len(results), total)
            for item in later.pop(key, []):
                running.add(send(item))
        return results
    finally:
        client.close()
