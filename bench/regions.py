"""Random region indicators for the evaluation (Section 5.4): geodesic balls.

A region is the geodesic ball ``R = {v : d(c, v) ≤ r}`` around a centre c,
with d the shortest-path distance along the mesh edges (``Shape.graph``)
and the indicator ``f_R`` of eq. 5 (1 inside, 0 outside).

Distribution (the paper does not state its own): centres are drawn
uniformly over the surface, i.e. vertex v with probability equal to its
share of the area (its lumped mass), and radii uniformly in
``[RADIUS_MIN, RADIUS_MAX]``. Shapes are scaled to unit total area, so the
radii are fractions of ``sqrt(area)``; on the MakeHuman body (about 1.3
units tall at unit area) they give regions of about 0.5 % to 15 % of the
surface (4.4 % on average), from a patch on the back of the hand to most of a thigh. The range
was chosen so that the standard eigenbasis finds these regions about as
hard as the paper's (its std errors at k = 10–50 come out close to Table 1's).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse.csgraph import dijkstra

from ib_addon.errors import InputError
from ib_addon.shape import Shape

#: Radius range of the random balls, on the unit-area surface.
RADIUS_MIN = 0.05
RADIUS_MAX = 0.20


@dataclass(frozen=True)
class Regions:
    """Random regions of one shape.

    Attributes:
        indicators: n × R 0/1 float array over the shape's active vertices.
        centres: (R,) active vertex index of each ball's centre.
        radii: (R,) radius of each ball (unit-area units).
    """

    indicators: np.ndarray
    centres: np.ndarray
    radii: np.ndarray


def geodesic_balls(graph, centres, radii) -> np.ndarray:
    """Indicators ``f(v) = [d(c_i, v) ≤ r_i]`` of balls, one column per centre (n × R).

    One Dijkstra run per centre, bounded at the largest radius, so the
    work grows with the balls' size rather than with the mesh.
    """
    centres = np.asarray(centres, dtype=np.int64)
    radii = np.asarray(radii, dtype=np.float64)
    if centres.size == 0:
        return np.zeros((graph.shape[0], 0))
    distances = dijkstra(graph, directed=False, indices=centres, limit=float(radii.max()))
    return (distances <= radii[:, None]).T.astype(np.float64)


def random_regions(shape: Shape, count: int, seed, radius_range=(RADIUS_MIN, RADIUS_MAX)) -> Regions:
    """``count`` random geodesic balls on ``shape`` (see the module docstring).

    ``seed`` is anything ``numpy.random.default_rng`` accepts; the same seed
    gives the same regions.
    """
    low, high = (float(r) for r in radius_range)
    if count < 1:
        raise InputError(f"the number of regions must be at least 1, got {count}")
    if not (0 < low <= high):
        raise InputError(f"the radius range must satisfy 0 < min ≤ max, got {radius_range}")
    rng = np.random.default_rng(seed)
    mass = shape.mass
    centres = rng.choice(mass.size, size=count, p=mass / mass.sum())
    radii = rng.uniform(low, high, size=count)
    return Regions(geodesic_balls(shape.graph, centres, radii), centres, radii)
