"""Writing files atomically: to a temporary file beside the target, then a rename.

Used for every file the project writes, so a failure never leaves a half-written output
and never touches a previous one.
"""
from __future__ import annotations

import os
import tempfile
from contextlib import contextmanager
from pathlib import Path


def _umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextmanager
def replacing(path, *, suffix=None):
    """Yield a temporary file name beside ``path``; on success it replaces ``path``.

    The temporary file is removed on any failure. The result gets the usual permissions
    (0666 less the umask), not the private ones of a temporary file.
    """
    path = Path(path)
    handle, temporary = tempfile.mkstemp(dir=path.resolve().parent, prefix=f".{path.name}.",
                                         suffix=suffix if suffix is not None else path.suffix)
    os.close(handle)
    try:
        yield temporary
        os.chmod(temporary, 0o666 & ~_umask())
        os.replace(temporary, path)
    finally:
        if os.path.exists(temporary):
            os.remove(temporary)


def write_text(path, text):
    """Write text to ``path`` atomically (UTF-8)."""
    with replacing(path) as temporary:
        Path(temporary).write_text(text, encoding="utf-8")
