"""Writing files atomically: to a temporary file beside the target, then a rename.

Used for every file the project writes, so a failure never leaves a half-written output
and never touches a previous one.
"""
from __future__ import annotations

import functools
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


@functools.lru_cache(maxsize=1)
def code_digest():
    """A digest of kinskel's own code (its modules' bytes): what is kept from a run (a
    cached stage result, an output's inputs digest) is not taken for what other code would
    make, whether kinskel was upgraded or edited within a version (a contraction cached by
    an earlier build of 0.1.0 moved joints 0.12 % of the height from what the code gives)."""
    import hashlib

    package = Path(__file__).resolve().parent
    digest = hashlib.sha256()
    for path in sorted(package.rglob("*.py")):
        digest.update(path.relative_to(package).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def inputs_digest(kind, sources, settings):
    """A digest of what makes an output: the verb, its input files' bytes (or values given
    in their place), the settings that change the result, and kinskel's version. An output
    records it (see :func:`kinskel_usd.usd.output.save_output`); the same digest means the
    output would come out the same, so a batch rerun can skip it.

    Parameters
    ----------
    kind : str
    sources : sequence of str, Path, mapping or None
        Files (by their bytes) or values (by their JSON).
    settings : mapping
        JSON-able settings.
    """
    import hashlib
    import json

    from . import __version__

    digest = hashlib.sha256(f"kinskel {__version__} {code_digest()} {kind}".encode())
    for source in sources:
        if isinstance(source, (str, Path)) and Path(source).is_file():
            digest.update(b"file")
            digest.update(Path(source).read_bytes())
        else:
            digest.update(json.dumps(source, sort_keys=True, default=repr).encode())
    digest.update(json.dumps(settings, sort_keys=True, default=repr).encode())
    return digest.hexdigest()

