"""Geodesic farthest-point sampling (Section 4.1)."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

from .errors import InputError


def edge_graph(vertices: np.ndarray, faces: np.ndarray) -> sp.csr_matrix:
    """Symmetric sparse graph of mesh edges weighted by their Euclidean length."""
    edges = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    edges = np.unique(np.sort(edges, axis=1), axis=0)
    lengths = np.linalg.norm(vertices[edges[:, 0]] - vertices[edges[:, 1]], axis=1)
    n = vertices.shape[0]
    graph = sp.coo_matrix(
        (np.concatenate([lengths, lengths]), (np.concatenate(edges.T[::-1]), np.concatenate(edges.T))),
        shape=(n, n),
    )
    return graph.tocsr()


def sample_count(vertex_count: int, ratio: float, max_samples: int = 0) -> int:
    """Number of samples: ``max(1, round(ratio · n))``, at most ``max_samples`` when that is > 0."""
    if not (0.0 < ratio <= 1.0):
        raise InputError(f"sample ratio must lie in (0, 1], got {ratio}")
    count = max(1, int(round(ratio * vertex_count)))
    return min(count, int(max_samples)) if max_samples > 0 else count


#: Farthest-point sampling keeps the maximum of each run of this many
#: vertices, so finding the farthest vertex costs n / CHUNK, not n.
CHUNK = 1024

#: While an update touches more than this share of the vertices, it runs as
#: a full Dijkstra (compiled, O(n) per call); below, as a local relaxation
#: that touches only the vertices that get closer.
LOCAL_SHARE = 1 / 64


def farthest_point_samples(graph: sp.csr_matrix, count: int, seed: int = 0) -> np.ndarray:
    """Geodesic farthest-point sampling on the edge graph [ELPZ97, MD03].

    ``p_1`` is drawn from the seed; then ``p_{t+1} = argmax_v min_{s ≤ t} d(v, p_s)``
    with d the shortest-path distance along edges. Only vertices that get
    closer to the new sample than to all earlier ones change, and they form
    a connected region around it (its Voronoi cell), so each step relaxes
    distances outwards from the new sample only while they improve
    (:func:`relax_nearest`); early steps, whose cells are large, run a
    Dijkstra bounded by the covering radius ``r = max_v min_s d(v, p_s)``
    instead. Both give the same floating-point distances. A vertex of
    another connected component is at infinite distance and so is taken
    before any vertex already covered: every component gets samples.
    Ties go to the lowest index, so the result is deterministic.
    """
    graph = sp.csr_matrix(graph)
    n = graph.shape[0]
    count = min(count, n)
    rng = np.random.default_rng(seed)
    samples = np.empty(count, dtype=np.int64)
    samples[0] = rng.integers(n)
    # the graph is symmetric: directed traversal gives the same distances without symmetrising it per call
    nearest = dijkstra(graph, directed=True, indices=int(samples[0]))
    padded = -(-n // CHUNK) * CHUNK
    chunks = np.full(padded, -np.inf)
    chunks[:n] = nearest
    chunk_max = chunks.reshape(-1, CHUNK).max(axis=1)
    touched = n
    for t in range(1, count):
        c = int(np.argmax(chunk_max))
        nxt = c * CHUNK + int(np.argmax(chunks[c * CHUNK : (c + 1) * CHUNK]))
        radius = nearest[nxt]
        samples[t] = nxt
        if touched > LOCAL_SHARE * n or not np.isfinite(radius):
            limit = np.inf if not np.isfinite(radius) else radius
            dist = dijkstra(graph, directed=True, indices=nxt, limit=limit)
            changed = np.flatnonzero(dist < nearest)
            nearest[changed] = dist[changed]
        else:
            changed = relax_nearest(graph, nxt, nearest)
        touched = changed.size
        chunks[changed] = nearest[changed]
        rows = np.unique(changed // CHUNK)
        chunk_max[rows] = chunks.reshape(-1, CHUNK)[rows].max(axis=1)
    return samples


def relax_nearest(graph: sp.csr_matrix, source: int, nearest: np.ndarray) -> np.ndarray:
    """Lower ``nearest`` in place to ``min(nearest, d(source, ·))``; returns the vertices changed.

    Label-correcting shortest paths from ``source`` that only follow
    improvements: ``d(v) ← min(d(v), d(u) + w_uv)`` for the neighbours v of
    the vertices u improved in the previous round, until nothing improves.
    A vertex not improved cannot lead to one that is, since ``nearest``
    already satisfies ``nearest(v) ≤ nearest(u) + w_uv``; the fixed point
    is the same as Dijkstra's, value for value.
    """
    indptr, indices, weights = graph.indptr, graph.indices, graph.data
    nearest[source] = 0.0
    frontier = np.array([source])
    changed = [frontier]
    while frontier.size:
        starts = indptr[frontier]
        counts = indptr[frontier + 1] - starts
        offsets = np.repeat(starts - np.cumsum(counts) + counts, counts) + np.arange(counts.sum())
        neighbours = indices[offsets]
        candidate = np.repeat(nearest[frontier], counts) + weights[offsets]
        better = candidate < nearest[neighbours]
        if not np.any(better):
            break
        neighbours, candidate = neighbours[better], candidate[better]
        np.minimum.at(nearest, neighbours, candidate)
        frontier = np.unique(neighbours)
        changed.append(frontier)
    return np.unique(np.concatenate(changed))
