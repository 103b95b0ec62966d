"""Stage results kept on disk, keyed on the stage's inputs and options.

Re-rigging after markers moved, were added or removed reuses the contraction, by far the
most expensive stage: the runner keys it on the surface and the contraction options only.
Entries are ``.npz`` files written atomically and read without pickle: a result is a frozen
dataclass of arrays, numbers, strings, tuples, lists and dicts, and of other such
dataclasses from this package, written as arrays plus a JSON description. A damaged or
stale entry is ignored and recomputed.
"""
from __future__ import annotations

import json
import logging
import os
from dataclasses import fields, is_dataclass
from importlib import import_module
from pathlib import Path

import numpy as np

from ..files import replacing

log = logging.getLogger(__name__)

#: Bumped whenever the way results are written changes.
FORMAT = "stage-cache-v2"


def default_cache_dir():
    """``$KINSKEL_CACHE_DIR``, else ``$XDG_CACHE_HOME/kinskel_usd``, else ``~/.cache/kinskel_usd``."""
    if os.environ.get("KINSKEL_CACHE_DIR"):
        return Path(os.environ["KINSKEL_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "kinskel_usd"


class StageCache:
    """Stage results under a folder, one file per stage and key."""

    def __init__(self, folder=None):
        self.folder = Path(folder) if folder else default_cache_dir()

    def path(self, stage, key):
        return self.folder / f"{stage}-{key}.npz"

    def load(self, stage, key):
        """The result stored for ``stage`` under ``key``, or None."""
        path = self.path(stage, key)
        if not path.is_file():
            return None
        try:
            with np.load(path, allow_pickle=False) as data:
                arrays = {name: data[name] for name in data.files}
            description = json.loads(str(arrays.pop("__description__")))
            if description.get("format") != FORMAT:
                return None
            return _decode(description["value"], arrays)
        except (OSError, ValueError, KeyError, TypeError, AttributeError, ImportError) as error:
            log.warning("ignoring unreadable cache entry %s: %s", path, error)
            return None

    def store(self, stage, key, result):
        """Keep a result; failures to write only log (the cache is an optimisation)."""
        arrays = {}
        description = json.dumps({"format": FORMAT, "value": _encode(result, arrays)})
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
            with replacing(self.path(stage, key)) as temporary:
                with open(temporary, "wb") as stream:
                    np.savez(stream, __description__=np.array(description), **arrays)
        except OSError as error:
            log.warning("could not write the cache in %s: %s", self.folder, error)


def _encode(value, arrays):
    if isinstance(value, np.ndarray):
        name = f"a{len(arrays)}"
        arrays[name] = value
        return {"array": name}
    if is_dataclass(value):
        cls = type(value)
        return {"dataclass": f"{cls.__module__}:{cls.__qualname__}",
                "fields": {f.name: _encode(getattr(value, f.name), arrays) for f in fields(value)}}
    if isinstance(value, (tuple, list)):
        return {"tuple" if isinstance(value, tuple) else "list": [_encode(v, arrays) for v in value]}
    if isinstance(value, dict):
        return {"dict": [[k, _encode(v, arrays)] for k, v in value.items()]}
    if isinstance(value, (np.integer, np.floating, np.bool_)):
        value = value.item()
    if value is None or isinstance(value, (bool, int, float, str)):
        return {"value": value}
    raise TypeError(f"cannot keep a {type(value).__name__} in the stage cache")


def _decode(node, arrays):
    if "array" in node:
        return arrays[node["array"]]
    if "dataclass" in node:
        module, name = node["dataclass"].split(":")
        if module.split(".")[0] != __name__.split(".")[0]:
            raise ImportError(f"{module} is not one of this package's modules")
        cls = getattr(import_module(module), name)
        return cls(**{k: _decode(v, arrays) for k, v in node["fields"].items()})
    if "tuple" in node:
        return tuple(_decode(v, arrays) for v in node["tuple"])
    if "list" in node:
        return [_decode(v, arrays) for v in node["list"]]
    if "dict" in node:
        return {k: _decode(v, arrays) for k, v in node["dict"]}
    return node["value"]
