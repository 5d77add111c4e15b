"""Seconds per stage of a command, so that a report's stages add up to the command's time."""

from __future__ import annotations

import os
import time
from contextlib import contextmanager


def seconds_since_process_start() -> float | None:
    """Seconds since this process started: the boot clock now less the process's start time in
    ``/proc/self/stat`` (field 22, clock ticks since boot), to a clock tick (10 ms). None where that is not
    to be had (not Linux)."""
    try:
        with open("/proc/self/stat", encoding="ascii") as stream:
            fields = stream.read().rsplit(")", 1)[1].split()  # the fields after "pid (name)", from field 3
        started = int(fields[19]) / os.sysconf("SC_CLK_TCK")
        return max(time.clock_gettime(time.CLOCK_BOOTTIME) - started, 0.0)
    except (OSError, ValueError, AttributeError, IndexError):
        return None


class StageSeconds:
    """Wall-clock seconds of named stages, measured from one start.

    ``merged(inner)`` adds the seconds an inner job measured itself (a
    transfer's own stages) to the stages timed here, and gives ``total``,
    the time since the start, and ``other``, what no stage covered
    (``total - Σ stages``), so the stages and ``other`` add up to ``total``.
    With ``from_process_start`` the start is the process's
    (:func:`seconds_since_process_start`, where it is known): the stage
    ``start`` is then the interpreter's start and the imports before the
    clock, and ``total`` the command's whole time.
    """

    def __init__(self, from_process_start: bool = False):
        self.start = time.perf_counter()
        self.seconds: dict[str, float] = {}
        before = seconds_since_process_start() if from_process_start else None
        if before is not None:
            self.start -= before
            self.seconds["start"] = before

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
