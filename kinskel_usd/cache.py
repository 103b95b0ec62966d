"""A contraction cache on disk, keyed on the mesh and the contraction options.

Re-rigging after markers moved, were added or removed reuses the contraction, by far the
most expensive step. Entries are ``.npz`` files written atomically; a damaged entry is
ignored and recomputed.
"""
from __future__ import annotations

import hashlib
import json
import logging
import os
from pathlib import Path

import numpy as np

from .files import replacing
from .geometry.contraction import Contraction

log = logging.getLogger(__name__)

#: Bumped whenever the contraction's results change for the same inputs.
FORMAT = "contraction-v1"


def default_cache_dir():
    """``$KINSKEL_CACHE_DIR``, else ``$XDG_CACHE_HOME/kinskel_usd``, else ``~/.cache/kinskel_usd``."""
    if os.environ.get("KINSKEL_CACHE_DIR"):
        return Path(os.environ["KINSKEL_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "kinskel_usd"


def mesh_key(vertices, triangles, options_key):
    """A hex digest that changes with the vertices, the triangles or the options."""
    digest = hashlib.sha256()
    digest.update(FORMAT.encode())
    digest.update(options_key.encode())
    digest.update(np.ascontiguousarray(vertices, dtype=np.float64).tobytes())
    digest.update(np.ascontiguousarray(triangles, dtype=np.int64).tobytes())
    return digest.hexdigest()


class ContractionCache:
    """Contractions stored under a folder, one file per mesh key."""

    def __init__(self, folder=None):
        self.folder = Path(folder) if folder else default_cache_dir()

    def _path(self, key):
        return self.folder / f"{key}.npz"

    def load(self, key, vertex_count):
        """The cached :class:`Contraction` for ``key``, or None."""
        path = self._path(key)
        if not path.is_file():
            return None
        try:
            with np.load(path, allow_pickle=False) as data:
                vertices = data["vertices"]
                info = json.loads(str(data["info"]))
        except (OSError, ValueError, KeyError) as error:
            log.warning("ignoring unreadable contraction cache %s: %s", path, error)
            return None
        if vertices.shape != (vertex_count, 3) or not np.isfinite(vertices).all():
            return None
        return Contraction(vertices, info["iterations"], info["area_ratio"],
                           info["volume_ratio"], info["stop_reason"], info["history"])

    def store(self, key, contraction):
        """Keep a contraction; failures to write only log (the cache is an optimisation)."""
        info = json.dumps({
            "iterations": contraction.iterations, "area_ratio": contraction.area_ratio,
            "volume_ratio": contraction.volume_ratio, "stop_reason": contraction.stop_reason,
            "history": contraction.history})
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
            with replacing(self._path(key)) as temporary:
                with open(temporary, "wb") as stream:
                    np.savez(stream, vertices=contraction.vertices, info=np.array(info))
        except OSError as error:
            log.warning("could not write the contraction cache in %s: %s", self.folder, error)
