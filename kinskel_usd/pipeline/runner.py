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
    version : str
        Bump it whenever the stage's result changes for the same inputs.
    """

    name: str
    run: Callable
    inputs: tuple = ()
    option_fields: tuple = ()
    cached: bool = False
    reports_progress: bool = False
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


def run_stages(stages, inputs, *, options=None, progress=None, cache=None):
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

    Returns
    -------
    Run
    """
    results, records, made_by, keys = dict(inputs), [], {}, {}

    def key(name):
        """The cache key of a result (a stage's) or a digest of a run input, computed only
        when a cached stage asks for it, and once."""
        if name not in keys:
            stage = made_by.get(name)
            keys[name] = (_fingerprint(results[name]) if stage is None else
                          _stage_key(stage, options, [key(n) for n in stage.inputs]))
        return keys[name]

    names = [stage.name for stage in stages]
    for index, stage in enumerate(stages):
        missing = [name for name in stage.inputs if name not in results]
        if missing:
            raise KinskelError(f"stage {stage.name!r} needs {', '.join(missing)}, which no input "
                               f"or earlier stage ({', '.join(names[:index]) or 'none'}) gives")
        if stage.name in results:
            raise KinskelError(f"stage {stage.name!r}: a result of that name exists already")
        arguments = [results[name] for name in stage.inputs]
        made_by[stage.name] = stage
        started = time.perf_counter()
        with recorded_warnings() as caught:
            if progress:
                progress(index, len(stages), stage.name)
            result, status = None, None
            if stage.cached:
                status = "off" if cache is None else "miss"
                if cache is not None:
                    result = cache.load(stage.name, key(stage.name))
                    status = "miss" if result is None else "hit"
            if result is None:
                extra = {"progress": _part(progress, index, len(stages))} if stage.reports_progress else {}
                result = stage.run(*arguments, options=options, **extra)
                if status == "miss":
                    cache.store(stage.name, key(stage.name), result)
        seconds = time.perf_counter() - started
        log.info("%s: %.3f s%s", stage.name, seconds, f" (cache {status})" if status else "")
        records.append(StageRecord(stage.name, seconds, status, tuple(caught)))
        results[stage.name] = result
    if progress:
        progress(len(stages), len(stages), "done")
    return Run(results, tuple(records))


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
    digest.update(json.dumps([stage.name, stage.version, option_values, input_keys]).encode())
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
