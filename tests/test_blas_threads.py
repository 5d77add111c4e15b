"""BLAS runs on one thread for jobs on small meshes, and on its threads as they were for large ones."""

import numpy as np
import pytest
from threadpoolctl import threadpool_info, threadpool_limits

from ib_addon import blas_threads
from ib_addon.settings import Settings
from ib_addon.shape import Shape
from ib_addon.transfer import transfer_groups


def blas_thread_counts() -> list[int]:
    return [pool["num_threads"] for pool in threadpool_info() if pool["user_api"] == "blas"]


@pytest.fixture
def two_blas_threads():
    """Two threads to start from, whatever the environment asked, so that a limit to one shows."""
    if not blas_thread_counts():
        pytest.skip("no BLAS that threadpoolctl knows is loaded")
    with threadpool_limits(limits=2, user_api="blas"):
        assert set(blas_thread_counts()) == {2}
        yield


def test_a_small_job_runs_blas_on_one_thread_and_gives_the_threads_back(two_blas_threads):
    with blas_threads.blas_threads_for(7000, 13380):
        assert set(blas_thread_counts()) == {1}
    assert set(blas_thread_counts()) == {2}
    with pytest.raises(ValueError), blas_threads.blas_threads_for(500):
        raise ValueError("a failed job")
    assert set(blas_thread_counts()) == {2}


def test_a_large_job_keeps_the_threads(two_blas_threads):
    with blas_threads.blas_threads_for(7000, blas_threads.SINGLE_THREAD_BELOW):
        assert set(blas_thread_counts()) == {2}


def test_a_transfer_between_small_meshes_runs_on_one_blas_thread(two_blas_threads, sphere):
    vertices, faces = sphere
    source, target = Shape(vertices, faces), Shape(vertices * [1.0, 1.2, 0.9], faces)
    cap = (vertices[:, 2] > 0.3).astype(float)
    seen = []
    result = transfer_groups(source, target, {"cap": cap}, Settings(k=20), map_mode="identity",
                             progress=lambda stage, fraction: seen.append(tuple(blas_thread_counts())))
    assert seen and all(set(counts) == {1} for counts in seen), seen
    assert set(blas_thread_counts()) == {2}
    assert np.abs(result.weights[:, 0] - cap).max() < 0.5  # the job itself ran
