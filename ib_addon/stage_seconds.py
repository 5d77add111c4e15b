"""Seconds per stage of a command, so that a report's stages add up to the command's time."""

from __future__ import annotations

import time
from contextlib import contextmanager


class StageSeconds:
    """Wall-clock seconds of named stages, measured from one start.

    ``merged(inner)`` adds the seconds an inner job measured itself (a
    transfer's own stages) to the stages timed here, and gives ``total``,
    the time since the start, and ``other``, what no stage covered
    (``total - Σ stages``), so the stages and ``other`` add up to ``total``.
    """

    def __init__(self):
        self.start = time.perf_counter()
        self.seconds: dict[str, float] = {}

    @contextmanager
    def stage(self, name: str):
        begin = time.perf_counter()
        try:
            yield
        finally:
            self.seconds[name] = self.seconds.get(name, 0.0) + time.perf_counter() - begin

    def merged(self, inner: dict[str, float]) -> dict[str, float]:
        """``inner`` plus the stages timed here (summed per name), ``other`` and ``total``, rounded to 0.1 ms."""
        seconds = dict(self.seconds)
        for name, value in inner.items():
            seconds[name] = seconds.get(name, 0.0) + value
        total = time.perf_counter() - self.start
        seconds["other"] = max(total - sum(seconds.values()), 0.0)
        rounded = {name: round(value, 4) for name, value in seconds.items()}
        rounded["total"] = round(total, 4)
        return rounded
