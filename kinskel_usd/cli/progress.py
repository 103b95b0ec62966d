"""A progress bar on stderr, for stages that take more than a moment.

Silent with ``--quiet`` and when stderr is not a terminal (logs, pipelines).
"""
from __future__ import annotations

import sys
import time
from contextlib import contextmanager


class ProgressBar:
    """A ``progress(done, total, message)`` callback that draws one line on stderr."""

    def __init__(self, *, enabled=True, stream=None, width=24):
        self.stream = stream or sys.stderr
        self.enabled = enabled and hasattr(self.stream, "isatty") and self.stream.isatty()
        self.width = width
        self.started = time.perf_counter()
        self.drawn = False

    def __call__(self, done, total, message=""):
        if not self.enabled:
            return
        fraction = min(max(done / total, 0.0), 1.0) if total else 1.0
        filled = int(round(fraction * self.width))
        elapsed = time.perf_counter() - self.started
        self.stream.write(f"\r[{'#' * filled}{'.' * (self.width - filled)}] {message[:60]:60s} "
                          f"{elapsed:5.1f} s")
        self.stream.flush()
        self.drawn = True

    def close(self):
        if self.enabled and self.drawn:
            self.stream.write("\n")
            self.stream.flush()


@contextmanager
def progress_for(args):
    """A :class:`ProgressBar` for a command (off with ``--quiet``), its line ended at exit."""
    bar = ProgressBar(enabled=not getattr(args, "quiet", False))
    try:
        yield bar
    finally:
        bar.close()
