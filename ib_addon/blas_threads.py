"""How many threads the BLAS under numpy and scipy may use for a job, by the size of its meshes.

On meshes of a few thousand vertices most products are small (a block of
eight vectors against a few hundred, a map of 100 × 200), and OpenBLAS's
threads cost more than they save: ``python -m bench bodies --speed-only``
takes 3.6 / 4.0 s on its two 7K pairs with the default threads of a 2-core
machine and 3.4 / 3.3 s with one, 5.3 s against 4.9 s on the 13K pair. On
the 53K pair the threads win (18.0 s against 19.6 s), so jobs whose largest
mesh has at least :data:`SINGLE_THREAD_BELOW` vertices keep them
(docs/performance.md). The limit holds for the job only and is lifted after
it, also when the job fails; without a BLAS that threadpoolctl knows, it does
nothing.
"""

from __future__ import annotations

import functools
from contextlib import nullcontext

#: Jobs whose largest mesh has fewer vertices run BLAS on one thread.
SINGLE_THREAD_BELOW = 30_000

_controller = None


def controller():
    """threadpoolctl's view of the loaded BLAS libraries, made once (it scans the process's libraries)."""
    global _controller
    if _controller is None:
        from threadpoolctl import ThreadpoolController

        _controller = ThreadpoolController()
    return _controller


def blas_threads_for(*vertex_counts: int):
    """A context manager: one BLAS thread while it is open when every count is below :data:`SINGLE_THREAD_BELOW`,
    else the threads as they are."""
    if not vertex_counts or max(vertex_counts) >= SINGLE_THREAD_BELOW:
        return nullcontext()
    return controller().limit(limits=1, user_api="blas")


def sized_blas_threads(function):
    """Run ``function(source, target, ...)`` (two shapes first) under :func:`blas_threads_for` their sizes."""

    @functools.wraps(function)
    def wrapped(source, target, *args, **kwargs):
        with blas_threads_for(source.vertex_count, target.vertex_count):
            return function(source, target, *args, **kwargs)

    return wrapped
