"""Geodesic farthest-point sampling (Section 4.1)."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

from .errors import InputError


def mesh_edges(faces: np.ndarray) -> np.ndarray:
    """The triangles' edges, each once, as sorted vertex pairs (e × 2) in lexicographic order.

    Each pair (a < b) is encoded as the integer ``a · n + b`` (n above every
    index), so one sort of integers replaces a sort of rows.
    """
    faces = np.asarray(faces, dtype=np.int64)
    if faces.size == 0:
        return np.zeros((0, 2), dtype=np.int64)
    pairs = np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    n = int(faces.max()) + 1
    codes = np.unique(pairs[:, 0] * n + pairs[:, 1])
    return np.stack([codes // n, codes % n], axis=1)


def edge_graph(vertices: np.ndarray, faces: np.ndarray, edges: np.ndarray | None = None) -> sp.csr_matrix:
    """Symmetric sparse graph of mesh edges weighted by their Euclidean length (``edges`` from :func:`mesh_edges`)."""
    edges = mesh_edges(faces) if edges is None else edges
    lengths = np.linalg.norm(vertices[edges[:, 0]] - vertices[edges[:, 1]], axis=1)
    n = vertices.shape[0]
    graph = sp.coo_matrix(
        (np.concatenate([lengths, lengths]), (np.concatenate(edges.T[::-1]), np.concatenate(edges.T))),
        shape=(n, n),
    )
    return graph.tocsr()


def uniform_cells(graph: sp.spmatrix, count: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """``count`` vertices drawn uniformly (seeded; sorted) and, for every vertex, the nearest of them along the edges.

    Returns ``(rows, nearest)``: ``nearest[v]`` is the drawn vertex whose
    geodesic Voronoi cell holds v (one multi-source Dijkstra), always one of
    ``rows``: a vertex that none reaches (a piece without a drawn vertex)
    joins the rows as its own nearest.
    """
    n = graph.shape[0]
    rows = np.sort(np.random.default_rng(seed).choice(n, size=min(count, n), replace=False))
    return geodesic_cells(graph, rows)


def geodesic_cells(graph: sp.spmatrix, seeds: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For every vertex, the seed nearest to it along the edges (one multi-source Dijkstra).

    Returns ``(centres, nearest)``: ``nearest[v]`` is the seed whose
    geodesic Voronoi cell holds v; a vertex that no seed reaches (a piece
    without a seed) is its own nearest and joins the seeds in the sorted
    ``centres``.
    """
    _, _, nearest = dijkstra(graph, directed=False, indices=seeds, min_only=True, return_predecessors=True)
    unreached = np.flatnonzero(nearest < 0)
    nearest[unreached] = unreached
    return np.union1d(seeds, unreached), nearest.astype(np.int64)


def sample_count(vertex_count: int, ratio: float, max_samples: int = 0) -> int:
    """Number of samples: ``max(1, round(ratio · n))``, at most ``max_samples`` when that is > 0."""
    if not (0.0 < ratio <= 1.0):
        raise InputError(f"sample ratio must lie in (0, 1], got {ratio}")
    count = max(1, int(round(ratio * vertex_count)))
    return min(count, int(max_samples)) if max_samples > 0 else count


#: Farthest-point sampling keeps an upper bound of the maximum of each run of
#: this many vertices, so finding the farthest vertex costs about n / CHUNK + CHUNK.
CHUNK = 128

#: Farthest-point steps run a bounded Dijkstra (compiled, but O(n) per call)
#: until one changes fewer than this share of the vertices; from then on
#: they relax distances outwards from the new sample (:meth:`NeighbourTable.relax`),
#: which costs only the size of the region that changes.
WAVE_SHARE = 1 / 48


class NeighbourTable:
    """Padded adjacency of a graph with n vertices, for relaxing distances a whole frontier at a time.

    ``neighbours`` and ``lengths`` are (n + 1) × (max degree): row v lists
    v's neighbours and the lengths of the edges to them, padded with the
    extra vertex n at length +inf; row n is all padding. So the neighbours
    of a set of vertices are one fancy-indexing operation, and padding never
    shortens a path. Memory: 16 bytes per row and neighbour slot (31 MB for
    214K vertices of degree ≤ 9), only while the sampling runs.
    """

    def __init__(self, graph: sp.csr_matrix):
        graph = sp.csr_matrix(graph)
        n = graph.shape[0]
        degree = np.diff(graph.indptr)
        width = int(degree.max()) if n else 0
        self.neighbours = np.full((n + 1, width), n, dtype=np.intp)
        self.lengths = np.full((n + 1, width), np.inf)
        present = np.arange(width) < degree[:, None]  # row-major order is CSR order
        self.neighbours[:n][present] = graph.indices.astype(np.intp)
        self.lengths[:n][present] = graph.data
        self._marks = np.empty(n + 1, dtype=np.intp)  # scratch of relax()
        self._order = np.arange(64 * max(width, 1))

    def relax(self, nearest: np.ndarray, source: int) -> None:
        """Lower ``nearest`` in place to ``min(nearest, d(source, ·))``.

        ``nearest`` has at least n + 1 entries; entry n (the padding vertex)
        is never lowered. Label-correcting shortest paths from ``source``
        that only follow improvements: ``d(v) ← min(d(v), d(u) + w_uv)`` for
        the neighbours v of the vertices u improved in the previous round,
        until nothing improves. A vertex not improved cannot lead to one that
        is, since ``nearest`` (a minimum of distance functions) already
        satisfies ``nearest(v) ≤ nearest(u) + w_uv``; the fixed point is the
        same as Dijkstra's, value for value.
        """
        neighbours, lengths, marks = self.neighbours, self.lengths, self._marks
        nearest[source] = 0.0
        reached = neighbours[source]
        candidate = lengths[source]
        better = candidate < nearest[reached]
        frontier = reached[better]  # a vertex's neighbours are distinct
        nearest[frontier] = candidate[better]
        while frontier.size:
            reached = neighbours[frontier]
            candidate = lengths[frontier]
            candidate += nearest[frontier][:, None]
            better = candidate < nearest[reached]
            reached = reached[better]
            np.minimum.at(nearest, reached, candidate[better])
            # each improved vertex once: the position written last for it (whichever) marks it
            k = reached.size
            if k > self._order.size:
                self._order = np.arange(2 * k)
            order = self._order[:k]
            marks[reached] = order
            frontier = reached[marks[reached] == order]


def farthest_point_samples(graph: sp.csr_matrix, count: int, seed: int = 0) -> np.ndarray:
    """Geodesic farthest-point sampling on the edge graph [ELPZ97, MD03].

    ``p_1`` is drawn from the seed; then ``p_{t+1} = argmax_v min_{s ≤ t} d(v, p_s)``
    with d the shortest-path distance along edges. Ties go to the lowest
    index, so the result is deterministic. Only vertices that get closer to
    the new sample than to all earlier ones change, and they form a
    connected region around it (its Voronoi cell). Early steps, whose cells
    are large, run a Dijkstra bounded by the covering radius
    ``r = max_v min_s d(v, p_s)``; once a step changes fewer than
    ``WAVE_SHARE`` of the vertices, each step relaxes distances outwards from
    the new sample only while they improve (:meth:`NeighbourTable.relax`). Both
    give the same floating-point distances, so the samples are those of one
    bounded Dijkstra per sample. A vertex of another connected component is
    at infinite distance and so is taken before any vertex already covered
    (by a Dijkstra through its component): every component gets samples.

    The farthest vertex is found from per-chunk upper bounds of the
    distances (distances only decrease): the chunk with the largest bound
    is re-measured until its bound is exact, and then holds the maximum.
    """
    graph = sp.csr_matrix(graph)
    n = graph.shape[0]
    count = min(count, n)
    rng = np.random.default_rng(seed)
    samples = np.empty(count, dtype=np.int64)
    samples[0] = rng.integers(n)
    # -inf padding (it includes the table's extra vertex n) is never improved, never the farthest
    nearest = np.full(-(-(n + 1) // CHUNK) * CHUNK, -np.inf)
    field = nearest[:n]
    # the graph is symmetric: directed traversal gives the same distances without symmetrising it per call
    field[:] = dijkstra(graph, directed=True, indices=int(samples[0]))
    chunks = nearest.reshape(-1, CHUNK)
    bounds = chunks.max(axis=1)
    table = None
    for t in range(1, count):
        while True:
            c = int(bounds.argmax())
            radius = chunks[c].max()
            if radius == bounds[c]:
                break
            bounds[c] = radius
        nxt = c * CHUNK + int(chunks[c].argmax())
        samples[t] = nxt
        if table is None or radius == np.inf:
            dist = dijkstra(graph, directed=True, indices=nxt, limit=radius)
            changed = np.count_nonzero(dist < field)
            np.minimum(field, dist, out=field)
            if table is None and radius < np.inf and changed < WAVE_SHARE * n:
                table = NeighbourTable(graph)
        else:
            table.relax(nearest, nxt)
    return samples
