"""Conversions between point-to-point maps and functional maps.

Direction convention, everywhere: a point map ``p2p[target_vertex] = source_vertex``
(target N, source M); a functional map C (k_N × k_M) takes source
spectral coefficients to target coefficients. A *barycentric* map sends each
target vertex to a point inside a source triangle: ``(face, weights)`` with
three weights summing to 1; as a matrix Π (n_N × n_M) it has three entries
per row.
"""

from __future__ import annotations

import copy
import weakref

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

from .alignment import QUERY_WORKERS
from .errors import InputError

#: Up to this dimension nearest neighbours use a k-d tree, above it blocked brute force.
KD_TREE_MAX_DIMENSION = 8

#: Entries of one block of the distance matrix in the brute-force search (8 MB of float32).
BLOCK_ENTRIES = 2_000_000


def nearest_neighbours(points: np.ndarray, queries: np.ndarray) -> np.ndarray:
    """Index of the nearest row of ``points`` for each row of ``queries`` (Euclidean).

    Low dimensions use a k-d tree. Higher dimensions, where trees degrade to
    brute force anyway, evaluate ``|p|² - 2 q·p`` (the ``|q|²`` term does not
    change the argmin) block by block with single-precision matrix
    products, so memory stays ``O(BLOCK_ENTRIES)`` instead of
    ``O(n_queries · n_points)``. Ties go to the lowest index.
    """
    points = np.asarray(points, dtype=np.float64)
    queries = np.asarray(queries, dtype=np.float64)
    if points.shape[1] != queries.shape[1]:
        raise ValueError("points and queries need the same dimension")
    if points.shape[1] <= KD_TREE_MAX_DIMENSION:
        return cKDTree(points).query(queries, k=1, workers=QUERY_WORKERS)[1].astype(np.int64)
    points32, queries32, squared = single_precision(points, queries)
    return nearest_by_products(points32, squared, queries32)


def single_precision(points: np.ndarray, queries: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Both sets centred on the points' mean and in float32, and the points' squared norms.

    Centring leaves distances unchanged and keeps the float32 products accurate.
    """
    centre = points.mean(axis=0)
    points32 = np.ascontiguousarray(points - centre, dtype=np.float32)
    queries32 = np.ascontiguousarray(queries - centre, dtype=np.float32)
    return points32, queries32, np.einsum("ij,ij->i", points32, points32)


def nearest_by_products(points32: np.ndarray, squared: np.ndarray, queries32: np.ndarray) -> np.ndarray:
    """argmin over points of ``|p|² - 2 q·p`` for each query, ``BLOCK_ENTRIES`` scores at a time."""
    block = max(1, BLOCK_ENTRIES // max(1, points32.shape[0]))
    nearest = np.empty(queries32.shape[0], dtype=np.int64)
    for start in range(0, queries32.shape[0], block):
        scores = queries32[start : start + block] @ points32.T
        scores *= -2.0
        scores += squared
        nearest[start : start + block] = np.argmin(scores, axis=1)
    return nearest


#: Above this many (query, point) pairs, :func:`nearest_on_surface` searches
#: locally instead of exhaustively (5K × 5K vertices): on the bundled 13K
#: human the maps come out as good (``bench correspondence``, to the digits
#: printed) in about half the time.
EXHAUSTIVE_PAIRS = 2.5e7

#: Vertices per patch of :class:`SurfacePatches` (about).
PATCH_VERTICES = 400

#: Candidates of the cheaper searches on large surfaces (:meth:`SurfacePatches.thinned`).
THINNED_VERTICES = 30_000

#: Surfaces of more than this many vertices take the cheaper searches, and the
#: intrinsic map's rounds and operators run on ``THINNED_VERTICES`` samples.
THINNING_ABOVE_VERTICES = 2 * THINNED_VERTICES

#: Queries per block of :meth:`SurfacePatches.descend`.
DESCENT_BLOCK = 16_384

#: Vertices (drawn uniformly) that a search from a start also looks at,
#: wherever the start is (:meth:`SurfacePatches.nearest`).
JUMP_VERTICES = 1000


def partial_distances(points32: np.ndarray, squared: np.ndarray, queries32: np.ndarray, chosen: np.ndarray) -> np.ndarray:
    """``|p|² - 2 q·p`` for each query q and its chosen point p: the squared distance less ``|q|²``.

    The chosen points are gathered ``BLOCK_ENTRIES`` coordinates at a time.
    """
    out = squared[chosen]
    block = max(1, BLOCK_ENTRIES // max(1, queries32.shape[1]))
    for start in range(0, chosen.size, block):
        part = slice(start, start + block)
        out[part] -= 2.0 * np.einsum("ij,ij->i", queries32[part], points32[chosen[part]])
    return out


class SurfacePatches:
    """A surface cut into patches of about ``PATCH_VERTICES`` vertices, for nearest-point searches near a start.

    Patches are the geodesic Voronoi cells (along edges) of vertices drawn
    uniformly from a fixed seed; a patch's *neighbourhood* is the patch and
    those sharing an edge with it. Uniform centres give patches of similar
    vertex counts where the mesh is denser (a face, hands), which is what
    the search's cost depends on: ``Σ_P |P| · |neighbourhood(P)|``. On the
    human subdivided to 214K vertices centres drawn by area gave cells of up
    to 9665 vertices and 3× the cost. ``jumps`` are ``JUMP_VERTICES``
    vertices drawn uniformly from the same seed.
    """

    def __init__(self, graph: sp.spmatrix, seed: int = 0):
        n = graph.shape[0]
        count = max(1, int(round(n / PATCH_VERTICES)))
        rng = np.random.default_rng(seed)
        centres = np.unique(rng.choice(n, size=count, replace=False))
        _, _, nearest_centre = dijkstra(graph, directed=False, indices=centres, min_only=True, return_predecessors=True)
        position = np.full(n, -1, dtype=np.int64)
        position[centres] = np.arange(centres.size)
        labels = np.full(n, centres.size, dtype=np.int64)  # vertices no centre reaches: a patch of their own
        reached = nearest_centre >= 0
        labels[reached] = position[nearest_centre[reached]]
        self.labels = labels
        self.count = centres.size + 1
        edges = sp.coo_matrix(graph)
        touching = sp.coo_matrix(
            (np.ones(edges.nnz), (labels[edges.row], labels[edges.col])), shape=(self.count, self.count)
        ).tocsr() + sp.identity(self.count, format="csr")
        self.touching = touching.tocsr()
        self.graph = sp.csr_matrix(graph)
        order = np.argsort(labels, kind="stable")
        self.members = np.split(order, np.cumsum(np.bincount(labels, minlength=self.count))[:-1])
        self.jumps = np.sort(rng.choice(n, size=min(n, JUMP_VERTICES), replace=False))
        self._thinned: dict[int, SurfacePatches] = {}

    def thinned(self, count: int) -> "SurfacePatches":
        """The same patches and jumps with only ``count`` of the vertices (drawn uniformly, seeded) as candidates.

        Its searches return nearest points among those vertices: cheaper, for
        the early rounds of an iteration on a large mesh. Kept per count.
        """
        n = self.labels.size
        if count >= n:
            return self
        if count not in self._thinned:
            thin = copy.copy(self)
            keep = np.zeros(n, dtype=bool)
            keep[np.random.default_rng(count).choice(n, size=count, replace=False)] = True
            keep[self.jumps] = True
            thin.members = [members[keep[members]] for members in self.members]
            thin._thinned = {}
            self._thinned[count] = thin
        return self._thinned[count]

    def nearest(
        self, points: np.ndarray, queries: np.ndarray, start: np.ndarray, jumps: bool = False, converted=None
    ) -> np.ndarray:
        """For each query, the nearest of ``points`` within the neighbourhood of the patch of ``start[q]``.

        Exhaustive inside each neighbourhood (:func:`nearest_by_products`),
        queries grouped by patch; cost about queries × (the vertices of some 7
        patches) × dimension. With ``jumps`` the ``JUMP_VERTICES`` fixed
        vertices ``self.jumps`` are searched too and the closer answer kept,
        so a query whose start is far off can reach another part of the
        surface (which an exhaustive search can), at the cost of
        queries × ``JUMP_VERTICES`` × dimension. ``converted``: the result of
        :func:`single_precision` for these points and queries, if at hand.
        """
        points32, queries32, squared = converted or single_precision(
            np.asarray(points, dtype=np.float64), np.asarray(queries, dtype=np.float64)
        )
        result = np.empty(queries.shape[0], dtype=np.int64)
        patch_of_query = self.labels[np.asarray(start)]
        order = np.argsort(patch_of_query, kind="stable")
        bounds = np.concatenate([[0], np.cumsum(np.bincount(patch_of_query, minlength=self.count))])
        indptr, indices = self.touching.indptr, self.touching.indices
        for patch in np.flatnonzero(np.diff(bounds)):
            rows = order[bounds[patch] : bounds[patch + 1]]
            candidates = np.concatenate([self.members[p] for p in indices[indptr[patch] : indptr[patch + 1]]])
            result[rows] = candidates[nearest_by_products(points32[candidates], squared[candidates], queries32[rows])]
        if jumps:
            self.closer_jumps(points32, squared, queries32, result, partial_distances(points32, squared, queries32, result))
        return result

    def closer_jumps(self, points32, squared, queries32, current: np.ndarray, best: np.ndarray) -> None:
        """Move, in place, each query's ``current`` vertex (at partial distance ``best``, :func:`partial_distances`)
        to its nearest of the jump vertices ``self.jumps`` where that is closer, and lower ``best`` with it
        (queries × ``JUMP_VERTICES`` × dimension multiply-adds)."""
        if not self.jumps.size:
            return
        far = self.jumps[nearest_by_products(points32[self.jumps], squared[self.jumps], queries32)]
        far_distance = partial_distances(points32, squared, queries32, far)
        closer = far_distance < best
        current[closer], best[closer] = far[closer], far_distance[closer]

    def descend(
        self, points: np.ndarray, queries: np.ndarray, start: np.ndarray, converted=None, jumps: bool = False
    ) -> np.ndarray:
        """For each query, a local minimum of its distance to ``points`` along the mesh edges, reached from ``start[q]``.

        With ``jumps``, a query whose nearest of the ``JUMP_VERTICES`` fixed vertices ``self.jumps`` is closer
        than its start descends from there instead, so that a start far off can reach another part of the
        surface (at the cost of queries × ``JUMP_VERTICES`` × dimension).

        Steepest descent over the edge graph: a query moves to its nearest
        neighbour of the current vertex while that is strictly closer, all
        queries together (those still moving, ``DESCENT_BLOCK`` at a time).
        Cost: queries × degree × dimension per step. From a start near the
        answer (a search among :meth:`thinned` vertices) it mostly ends at
        the vertex :meth:`nearest` finds, and elsewhere a few edges from it
        (docs/correspondence.md, "Large meshes").
        """
        points32, queries32, squared = converted or single_precision(
            np.asarray(points, dtype=np.float64), np.asarray(queries, dtype=np.float64)
        )
        indptr, indices = self.graph.indptr, self.graph.indices
        degree = np.diff(indptr)
        current = np.array(start, dtype=np.int64)
        best = partial_distances(points32, squared, queries32, current)
        if jumps:
            self.closer_jumps(points32, squared, queries32, current, best)
        moving = np.arange(current.size)
        while moving.size:
            moved = []
            for first in range(0, moving.size, DESCENT_BLOCK):
                rows = moving[first : first + DESCENT_BLOCK]
                counts = degree[current[rows]]
                if not counts.sum():
                    continue
                owner = np.repeat(np.arange(rows.size), counts)
                ends = np.cumsum(counts)
                offsets = np.arange(ends[-1]) - np.repeat(ends - counts, counts)
                candidates = indices[np.repeat(indptr[current[rows]], counts) + offsets]
                scores = squared[candidates] - 2.0 * np.einsum("ij,ij->i", points32[candidates], queries32[rows[owner]])
                has = counts > 0
                lowest = np.full(rows.size, np.inf, dtype=scores.dtype)
                lowest[has] = np.minimum.reduceat(scores, (ends - counts)[has])
                # the first candidate reaching each row's lowest score (every row with neighbours has one)
                hit = np.flatnonzero(scores == lowest[owner])
                hit_rows, first_of_row = np.unique(owner[hit], return_index=True)
                first_hit = np.zeros(rows.size, dtype=np.int64)
                first_hit[hit_rows] = hit[first_of_row]
                better = lowest < best[rows]
                chosen = rows[better]
                current[chosen] = candidates[first_hit[better]]
                best[chosen] = lowest[better]
                moved.append(chosen)
            moving = np.concatenate(moved) if moved else np.zeros(0, dtype=np.int64)
        return current


#: :func:`surface_patches` kept per shape, for as long as the shape lives.
_PATCHES: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def surface_patches(shape) -> SurfacePatches:
    """The shape's surface in patches (:class:`SurfacePatches` of ``shape.graph``), built once per shape."""
    if shape not in _PATCHES:
        _PATCHES[shape] = SurfacePatches(shape.graph)
    return _PATCHES[shape]


def nearest_on_surface(
    points: np.ndarray,
    queries: np.ndarray,
    patches: SurfacePatches | None = None,
    start: np.ndarray | None = None,
    seeds: np.ndarray | None = None,
    query_cells: tuple[np.ndarray, np.ndarray] | None = None,
) -> np.ndarray:
    """Nearest row of ``points`` (vertices of a surface) for each query.

    Exhaustive (:func:`nearest_neighbours`) up to ``EXHAUSTIVE_PAIRS``
    query-point pairs or without ``patches``. Above, the cost of the
    exhaustive search grows with the product of the vertex counts (minutes
    at 200K): each query is matched exhaustively within the surface patches
    around a start (:meth:`SurfacePatches.nearest`). The start is ``start``
    (a previous map, as in the rounds of an iteration: one search, which
    also looks at the patches' fixed jump vertices), or the query's nearest
    among the ``seeds`` (a sub-sample of the points: a second search then
    starts from the first answer). On more than ``THINNING_ABOVE_VERTICES``
    points, the first of those two searches is among that many of them
    (:meth:`SurfacePatches.thinned`) and the second a descent along the
    edges from its answer (:meth:`SurfacePatches.descend`).
    With ``query_cells = (R, nearest)`` (the queries are a surface's
    vertices, R some of them and ``nearest[v]`` v's nearest in R), only R
    looks for its nearest seed, and every query starts from that of its
    nearest vertex in R.
    """
    if patches is None or points.shape[0] * queries.shape[0] <= EXHAUSTIVE_PAIRS:
        return nearest_neighbours(points, queries)
    if start is not None:
        return patches.nearest(points, queries, start, jumps=True)
    if seeds is None:
        return nearest_neighbours(points, queries)
    seeds = np.asarray(seeds)
    if query_cells is None:
        start = seeds[nearest_neighbours(points[seeds], queries)]
    else:
        rows, nearest = query_cells
        start = np.empty(queries.shape[0], dtype=np.int64)
        start[rows] = seeds[nearest_neighbours(points[seeds], queries[rows])]
        start = start[nearest]
    if points.shape[0] > THINNING_ABOVE_VERTICES:
        converted = single_precision(np.asarray(points, dtype=np.float64), np.asarray(queries, dtype=np.float64))
        start = patches.thinned(THINNED_VERTICES).nearest(points, queries, start, converted=converted)
        return patches.descend(points, queries, start, converted=converted)
    return patches.nearest(points, queries, patches.nearest(points, queries, start))


def functional_map_from_p2p(
    target_eigenvectors: np.ndarray, target_mass: np.ndarray, source_eigenvectors: np.ndarray, p2p: np.ndarray
) -> np.ndarray:
    """``C = Φ_Nᵀ A_N Π Φ_M`` with ``Π[y, p2p[y]] = 1`` (eq. 10 restricted to k_N × k_M)."""
    return target_eigenvectors.T @ (target_mass[:, None] * source_eigenvectors[p2p])


def barycentric_matrix(source_faces: np.ndarray, face: np.ndarray, weights: np.ndarray, source_count: int) -> sp.csr_matrix:
    """Π (n_N × n_M) of a barycentric map: row y holds ``weights[y]`` at the corners of ``face[y]``."""
    rows = np.repeat(np.arange(face.shape[0]), 3)
    corners = source_faces[face].reshape(-1)
    return sp.csr_matrix((weights.reshape(-1), (rows, corners)), shape=(face.shape[0], source_count))


def functional_map_from_matrix(
    target_eigenvectors: np.ndarray, target_mass: np.ndarray, source_eigenvectors: np.ndarray, pull_back: sp.spmatrix
) -> np.ndarray:
    """``C = Φ_Nᵀ A_N Π Φ_M`` for any pull-back matrix Π (n_N × n_M), e.g. a barycentric map."""
    return target_eigenvectors.T @ (target_mass[:, None] * (pull_back @ source_eigenvectors))


def p2p_from_functional_map(
    functional_map: np.ndarray, source_eigenvectors: np.ndarray, target_eigenvectors: np.ndarray
) -> np.ndarray:
    """Point map from C: each target vertex y goes to the source vertex x
    minimising ``||Φ_N(y) - C Φ_M(x)||`` (nearest neighbour in the spectral
    embedding, see :func:`nearest_neighbours`: memory linear in the vertex counts).
    """
    k_target, k_source = functional_map.shape
    embedded_source = source_eigenvectors[:, :k_source] @ functional_map.T
    return nearest_neighbours(embedded_source, target_eigenvectors[:, :k_target])


def validate_p2p(p2p, target_count: int, source_count: int) -> np.ndarray:
    """Check a point map: one integer source index per target vertex, in range.

    -1 means "no source vertex" and is accepted (loose target vertices,
    which carry no weight, are written so); callers that need a value
    reject it where it matters.
    """
    p2p = np.asarray(p2p)
    if p2p.ndim != 1 or p2p.shape[0] != target_count:
        raise InputError(
            f"the point map needs one source vertex per target vertex ({target_count}), got shape {p2p.shape}"
        )
    if p2p.dtype == bool or not (np.issubdtype(p2p.dtype, np.integer) or np.issubdtype(p2p.dtype, np.floating)):
        raise InputError(f"the point map must hold integer vertex indices, got {p2p.dtype}")
    if p2p.size and not np.issubdtype(p2p.dtype, np.integer):
        if not np.all(np.isfinite(p2p)) or np.any(p2p != np.round(p2p)):
            raise InputError("the point map must hold integer vertex indices")
    p2p = p2p.astype(np.int64)
    if p2p.size and (p2p.min() < -1 or p2p.max() >= source_count):
        raise InputError(f"point map indices must lie in [0, {source_count - 1}] (or -1 for a loose target vertex)")
    return p2p
