"""The nearest-neighbour work counter of ``bench cli_work``."""

import numpy as np

from bench.cli_work import ProductWork
from ib_addon import maps


def test_the_work_counter_counts_every_block_product_and_leaves_the_search_as_it_was():
    rng = np.random.default_rng(0)
    points, queries = rng.standard_normal((300, 7)), rng.standard_normal((50, 7))
    exact = np.argmin(((queries[:, None, :] - points[None, :, :]) ** 2).sum(axis=2), axis=1)
    original = maps.nearest_by_products
    with ProductWork() as work:
        found = maps.nearest_by_products(*_converted(points, queries))
        maps.nearest_by_products(*_converted(points[:100], queries[:20]))
    assert np.array_equal(found, exact)
    assert work.multiply_adds == 300 * 50 * 7 + 100 * 20 * 7 and work.products == 2
    assert maps.nearest_by_products is original


def _converted(points, queries):
    points32, queries32, squared = maps.single_precision(points, queries)
    return points32, squared, queries32
