"""Extremities of a shape (a body's head, hands and feet) and their pairing through a point map.

The intrinsic map's automatic landmarks (:func:`correspondence.intrinsic_map`)
come from here: each shape's extremities, found from its geometry alone,
are paired through a first estimate of the map, and the pairs that agree
become landmarks of a second estimate.
"""

from __future__ import annotations

import weakref

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

from ..sampling import farthest_point_samples

#: Farthest-point samples whose distances make the average geodesic distance.
AGD_SOURCES = 24

#: An extremity has the largest average geodesic distance within this share
#: of the shape's geodesic diameter around it …
EXTREMITY_RADIUS = 0.25

#: … and at least this many times the median one (a sphere's maxima are
#: within 4 % of it, a human's head top 9 % above and its hands and feet
#: 30–45 %) …
EXTREMITY_PROMINENCE = 1.05

#: … and at most this many are kept, the most prominent first.
MAX_EXTREMITIES = 12


def average_geodesic_distance(graph: sp.csr_matrix, sources: int = AGD_SOURCES) -> tuple[np.ndarray, float]:
    """``AGD(v) = (1/S) Σ_s d(v, p_s)`` over S geodesic farthest-point samples p_s (Hilaga et al. 2001).

    d is the shortest-path distance along the edges. Returns the AGD per
    vertex and the largest distance met, a lower bound of the geodesic
    diameter (exact up to a factor 2, and close for elongated shapes, whose
    farthest points are among the samples). A connected graph is assumed.
    """
    samples = farthest_point_samples(graph, min(sources, graph.shape[0]), seed=0)
    distances = dijkstra(graph, directed=True, indices=samples)
    return distances.mean(axis=0), float(distances.max())


#: :func:`shape_average_geodesic_distance` kept per shape.
_AVERAGES: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def shape_average_geodesic_distance(shape) -> tuple[np.ndarray, float]:
    """:func:`average_geodesic_distance` of a shape's edge graph, worked out once per shape (its extremities
    and its core, :func:`.scene_axes.core_frame`, both read it)."""
    if shape not in _AVERAGES:
        _AVERAGES[shape] = average_geodesic_distance(shape.graph)
    return _AVERAGES[shape]


def extremities(graph: sp.csr_matrix, average: tuple[np.ndarray, float] | None = None) -> tuple[np.ndarray, float]:
    """Vertices at the tips of a connected shape, and the radius r that defines them.

    A vertex v is an extremity when ``AGD(v) = max_{d(u, v) ≤ r} AGD(u)``
    with ``r = EXTREMITY_RADIUS · diameter`` (a local maximum of the
    average geodesic distance at that scale) and
    ``AGD(v) ≥ EXTREMITY_PROMINENCE · median(AGD)``. Candidates are visited
    from the largest AGD down; each visited vertex's ball of radius r is
    then passed over, so two extremities are more than r apart.
    Deterministic (ties go to the lowest index). At most
    ``MAX_EXTREMITIES``. ``average``: the graph's
    :func:`average_geodesic_distance` when already known.
    """
    agd, diameter = average_geodesic_distance(graph) if average is None else average
    radius = EXTREMITY_RADIUS * diameter
    floor = EXTREMITY_PROMINENCE * float(np.median(agd))
    passed = np.zeros(agd.size, dtype=bool)
    found = []
    for vertex in np.argsort(-agd, kind="stable"):
        if agd[vertex] < floor or len(found) == MAX_EXTREMITIES:
            break
        if passed[vertex]:
            continue
        ball = np.isfinite(dijkstra(graph, directed=True, indices=int(vertex), limit=radius))
        if agd[ball].max() <= agd[vertex]:
            found.append(int(vertex))
        passed |= ball
    return np.asarray(found, dtype=np.int64), radius


def paired_extremities(
    source_graph: sp.csr_matrix, source_tips: np.ndarray, target_tips: np.ndarray, p2p: np.ndarray, radius: float
) -> np.ndarray:
    """(source, target) pairs of extremities that a point map ``p2p`` (target → source vertex) puts together.

    A target extremity t and a source extremity s are paired when t's image
    ``p2p[t]`` lies within ``radius / 2`` of s along the source's edges and
    no other target extremity's image does (source extremities are more
    than ``radius`` apart, so no other s is that near). A pair is kept only
    where the map agrees with the geometry; two target tips sent to one
    source tip pair neither.
    """
    if source_tips.size == 0 or target_tips.size == 0:
        return np.zeros((0, 2), dtype=np.int64)
    distance = dijkstra(source_graph, directed=True, indices=source_tips)[:, p2p[target_tips]]  # (source tips, target tips)
    close = distance < 0.5 * radius
    alone = close & (close.sum(axis=1, keepdims=True) == 1) & (close.sum(axis=0, keepdims=True) == 1)
    s, t = np.nonzero(alone)
    order = np.argsort(t, kind="stable")
    return np.stack([source_tips[s[order]], target_tips[t[order]]], axis=1).astype(np.int64)
