"""Random geodesic-ball regions of the evaluation."""

import numpy as np
import pytest
from scipy.sparse.csgraph import dijkstra

from ib_addon import InputError, Shape
from bench.regions import geodesic_balls, random_regions


@pytest.fixture(scope="module")
def shape(bumpy):
    return Shape(*bumpy)


def test_balls_are_the_vertices_within_the_radius(shape):
    centres, radii = np.array([5, 100, 400]), np.array([0.05, 0.2, 0.4])
    balls = geodesic_balls(shape.graph, centres, radii)
    full = dijkstra(shape.graph, directed=False, indices=centres)
    assert np.array_equal(balls.T, (full <= radii[:, None]).astype(float))


def test_regions_are_seeded_and_within_the_radius_range(shape):
    a = random_regions(shape, 12, seed=(4, 2), radius_range=(0.1, 0.3))
    b = random_regions(shape, 12, seed=(4, 2), radius_range=(0.1, 0.3))
    c = random_regions(shape, 12, seed=(4, 3), radius_range=(0.1, 0.3))
    assert np.array_equal(a.indicators, b.indicators) and np.array_equal(a.centres, b.centres)
    assert not np.array_equal(a.centres, c.centres)
    assert a.indicators.shape == (shape.vertex_count, 12)
    assert np.all((a.radii >= 0.1) & (a.radii <= 0.3))
    assert np.all(a.indicators[a.centres, np.arange(12)] == 1)
    area = shape.mass @ a.indicators
    assert np.all((area > 0) & (area < 1))


def test_larger_radii_give_larger_regions(shape):
    small = random_regions(shape, 20, seed=1, radius_range=(0.05, 0.05))
    large = random_regions(shape, 20, seed=1, radius_range=(0.3, 0.3))
    assert np.array_equal(small.centres, large.centres)
    assert np.all(large.indicators >= small.indicators)
    assert (shape.mass @ large.indicators).mean() > 5 * (shape.mass @ small.indicators).mean()


@pytest.mark.parametrize("count, radii", [(0, (0.1, 0.2)), (5, (0.0, 0.2)), (5, (0.3, 0.2))])
def test_bad_requests_are_input_errors(shape, count, radii):
    with pytest.raises(InputError):
        random_regions(shape, count, seed=0, radius_range=radii)
