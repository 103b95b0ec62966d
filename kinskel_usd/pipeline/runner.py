"""One runner for every stage: timing, warnings, progress and caching happen here, once.

A :class:`Stage` names a plain function, the inputs it takes (the run's own inputs or
earlier stages' results, by name), the option fields it reads and whether its result is
kept on disk. The function itself does no bookkeeping: it takes plain data and returns a
frozen, picklable result with no USD types, so the same stages run in a command, a
pipeline hook, a batch worker or a web page's back end, and a stage can be swapped or
added (:func:`replace_stage`, :func:`insert_stage`) without touching the others.
"""
from __future__ import annotations

import hashlib
import json
import logging
import time
import warnings
from contextlib import contextmanager
from dataclasses import dataclass, field, fields, is_dataclass, replace
from typing import Callable

import numpy as np

from ..errors import KinskelError
from ..files import code_digest
from .beside import StageHelper, ready_beside

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Stage:
    """One step of a pipeline.

    Attributes
    ----------
    name : str
        The stage's name, which is also the name its result goes by.
    run : callable
        ``run(*inputs, options=options)`` (and ``progress=`` when ``reports_progress``),
        returning the result.
    inputs : tuple of str
        Names of the run's inputs or of earlier results, in the order ``run`` takes them.
    option_fields : tuple of str
        The option fields ``run`` reads: with the inputs, they key a cached result.
    cached : bool
        Keep the result on disk and reuse it when inputs and options are the same.
    reports_progress : bool
        ``run`` takes a ``progress(done, total, message)`` callback (long loops).
    concurrent : bool
        The stage may run in a forked child beside the others, once its inputs are there
        (see :func:`run_stages`): its inputs and result go through a pipe, so it should
        be worth more than pickling them.
    version : str
        Bump it whenever the stage's result changes for the same inputs.
    """

    name: str
    run: Callable
    inputs: tuple = ()
    option_fields: tuple = ()
    cached: bool = False
    reports_progress: bool = False
    concurrent: bool = False
    version: str = "1"


@dataclass(frozen=True)
class StageRecord:
    """What one stage did: its time in seconds, its cache use (``"hit"``, ``"miss"``,
    ``"off"`` or ``None`` for stages that are never cached) and its warnings."""

    name: str
    seconds: float
    cache: str | None
    warnings: tuple = ()


@dataclass(frozen=True)
class Run:
    """Every result of a run, by stage name (and the run's inputs), with its records."""

    results: dict
    records: tuple = field(default_factory=tuple)
    #: MiB the child running stages beside the parent used beyond what it shares with it
    #: (None without one).
    worker_memory_mib: float | None = None

    def __getitem__(self, name):
        return self.results[name]

    @property
    def warnings(self):
        return tuple(w for record in self.records for w in record.warnings)

    @property
    def timings(self):
        return {record.name: record.seconds for record in self.records}

    def cache(self, name):
        return next(record.cache for record in self.records if record.name == name)


@contextmanager
def recorded_warnings():
    """Collect the warnings raised inside as messages in the yielded list, and raise them
    again on the way out (so callers further up see them too). The one place warnings are
    recorded, for the runner and for the API's USD steps alike."""
    messages = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            yield messages
        finally:
            messages.extend(str(w.message) for w in caught)
    for w in caught:
        warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)


def run_stages(stages, inputs, *, options=None, progress=None, cache=None, beside=False):
    """Run ``stages`` in order on ``inputs``.

    Parameters
    ----------
    stages : sequence of Stage
    inputs : dict of str to object
        The run's own inputs (a mesh, markers, roles, the up direction).
    options : object, optional
        Handed to every stage as ``options=``; its fields named in ``option_fields`` key
        the cache.
    progress : callable(done, total, message), optional
        One bar for the whole run: stage ``i`` of ``n`` fills ``[i / n, (i + 1) / n]``,
        in steps where the stage reports its own progress.
    cache : StageCache, optional
        Where results of ``cached`` stages are kept; None computes everything.
    beside : bool
        Run the stages marked ``concurrent`` in a child forked at the start, beside the
        next stage that runs here once their inputs are there (the caller says whether
        this process may fork: :func:`~kinskel_usd.forked.fork_is_safe`). The same
        results and records, in the stages' order; their progress is drawn while this
        process waits for them.

    Returns
    -------
    Run
    """
    _check_order(stages, inputs)
    progress = _forwards(progress)
    results, records, keys = dict(inputs), {}, {}
    made_by = {stage.name: stage for stage in stages}
    index_of = {stage.name: index for index, stage in enumerate(stages)}

    def key(name):
        """The cache key of a result (a stage's) or a digest of a run input, computed only
        when a cached stage asks for it, and once."""
        if name not in keys:
            stage = made_by.get(name)
            keys[name] = (_fingerprint(results[name]) if stage is None else
                          _stage_key(stage, options, [key(n) for n in stage.inputs]))
        return keys[name]

    def run(stage, here, progress):
        index = index_of[stage.name]
        return _run_stage(stage, index, len(stages), here, options, progress, cache, key)

    beside = beside and any(s.concurrent and any(not t.concurrent for t in stages[k + 1:])
                            for k, s in enumerate(stages))
    # forked now, while the process holds little more than the run's inputs: a child forked
    # later shares the stages' freed temporaries, and this process pays a page fault for
    # each page it writes again (forked at the contraction, the 13k body's place stage took
    # 0.107 s instead of 0.062 s: 16k more faults)
    helper = StageHelper(stages, results, run) if beside else None

    def run_here(stage):
        for name in stage.inputs:
            ensure(name)
        results[stage.name], records[index_of[stage.name]] = run(stage, results, progress)

    def ensure(name):
        if name in results:
            return
        if helper is not None and name in helper.running:
            helper.collect(name, results, records, index_of, progress)
        if name not in results:  # not sent to the child, or its result could not come back
            run_here(made_by[name])

    try:
        for index, stage in enumerate(stages):
            if stage.name in results or (helper is not None and stage.name in helper.running):
                continue
            later = stages[index + 1:]
            if helper is not None and stage.concurrent and any(not s.concurrent for s in later):
                continue  # to the child beside the next stage run here, or here when needed
            if helper is not None and not helper.running and not stage.concurrent:
                helper.submit(ready_beside(stages, results), results)
            run_here(stage)
        for stage in stages:
            ensure(stage.name)
        worker_memory = helper.close() if helper is not None else None
    finally:
        if helper is not None:
            helper.stop()
    if progress:
        progress(len(stages), len(stages), "done")
    return Run(results, tuple(records[index] for index in sorted(records)), worker_memory)


def _check_order(stages, inputs):
    """Every stage's inputs come from the run's inputs or an earlier stage; no name twice."""
    names, known = [stage.name for stage in stages], set(inputs)
    for index, stage in enumerate(stages):
        missing = [name for name in stage.inputs if name not in known]
        if missing:
            raise KinskelError(f"stage {stage.name!r} needs {', '.join(missing)}, which no input "
                               f"or earlier stage ({', '.join(names[:index]) or 'none'}) gives")
        if stage.name in known:
            raise KinskelError(f"stage {stage.name!r}: a result of that name exists already")
        known.add(stage.name)


def _run_stage(stage, index, count, results, options, progress, cache, key):
    """``(result, StageRecord)`` of one stage: from the cache or run, timed, its warnings
    recorded."""
    arguments = [results[name] for name in stage.inputs]
    started = time.perf_counter()
    with recorded_warnings() as caught:
        if progress:
            progress(index, count, stage.name)
        result, status = None, None
        if stage.cached:
            status = "off" if cache is None else "miss"
            if cache is not None:
                result = cache.load(stage.name, key(stage.name))
                status = "miss" if result is None else "hit"
        if result is None:
            extra = {"progress": _part(progress, index, count)} if stage.reports_progress else {}
            result = stage.run(*arguments, options=options, **extra)
            if status == "miss":
                cache.store(stage.name, key(stage.name), result)
    seconds = time.perf_counter() - started
    log.info("%s: %.3f s%s", stage.name, seconds, f" (cache {status})" if status else "")
    return result, StageRecord(stage.name, seconds, status, tuple(caught))


def _forwards(progress):
    """``progress`` that never goes back (a stage run beside reports late); None stays None."""
    if progress is None:
        return None
    drawn = [0.0]

    def report(done, total, message=""):
        fraction = done / total if total else 1.0
        if fraction >= drawn[0]:
            drawn[0] = fraction
            progress(done, total, message)

    return report


def _part(progress, index, count):
    """A stage's own ``progress`` callback, drawn within its slot of the run's bar."""
    if progress is None:
        return None

    def report(done, total, message=""):
        fraction = min(max(done / total, 0.0), 1.0) if total else 1.0
        progress(index + fraction, count, message)

    return report


def replace_stage(stages, name, **changes):
    """``stages`` with the stage called ``name`` changed (``run=``, ``option_fields=`` …)."""
    if name not in [stage.name for stage in stages]:
        raise KeyError(f"no stage {name!r}")
    return tuple(replace(stage, **changes) if stage.name == name else stage for stage in stages)


def insert_stage(stages, stage, *, after):
    """``stages`` with ``stage`` added after the stage called ``after``."""
    position = [s.name for s in stages].index(after) + 1
    return tuple(stages[:position]) + (stage,) + tuple(stages[position:])


def _stage_key(stage, options, input_keys):
    digest = hashlib.sha256()
    option_values = {name: repr(getattr(options, name)) for name in stage.option_fields}
    digest.update(json.dumps([stage.name, stage.version, option_values, input_keys,
                              code_digest()]).encode())
    return digest.hexdigest()


def _fingerprint(value):
    """A digest of a plain value: arrays by their bytes, dataclasses field by field."""
    digest = hashlib.sha256()
    _feed(digest, value)
    return digest.hexdigest()


def _feed(digest, value):
    if isinstance(value, np.ndarray):
        digest.update(f"array{value.dtype.str}{value.shape}".encode())
        digest.update(np.ascontiguousarray(value).tobytes())
    elif is_dataclass(value):
        digest.update(type(value).__qualname__.encode())
        for f in fields(value):
            digest.update(f.name.encode())
            _feed(digest, getattr(value, f.name))
    elif isinstance(value, (list, tuple)):
        digest.update(f"seq{len(value)}".encode())
        for item in value:
            _feed(digest, item)
    elif isinstance(value, dict):
        for k in sorted(value):
            digest.update(repr(k).encode())
            _feed(digest, value[k])
    else:
        digest.update(repr(value).encode())
