"""ZoomOut refinement of a functional map (Melzi, Ren, Rodolà, Sharma, Wonka, Ovsjanikov 2019).

Starting from a small map C_k, alternate

    p2p   = NN(Φ_N[:, :k], Φ_M[:, :k] C_kᵀ)           (a point map from the spectral embedding)
    C_k'  = Φ_N[:, :k']⁺ Π Φ_M[:, :k']                 (the map of that point map, one size up)

with k' = k + step, up to the final size. Each step keeps the map close to
a point map and lets higher frequencies in gradually, which removes noise
and makes C nearly orthogonal.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from .maps import SurfacePatches, functional_map_from_p2p, nearest_neighbours, nearest_on_surface


def sizes(start: int, stop: int, step: int) -> list[int]:
    """The sizes visited: start, start + step, …, ending exactly at stop."""
    if stop <= start:
        return [stop]
    values = list(range(start, stop, max(1, step)))
    return values + [stop]


#: Least-squares fits on more rows than this use the normal equations (:func:`fit_map`): ZoomOut's 3000 sample
#: rows included, where a Cholesky solve takes a fraction of the SVD's time for the same maps.
NORMAL_EQUATIONS_ROWS = 2_000


def fit_map(
    target_basis: np.ndarray, target_weights: np.ndarray, source_values: np.ndarray
) -> np.ndarray:
    """The map C with ``Φ_N C ≈ Π Φ_M`` on the rows given, weighted least squares.

    With every target vertex and its lumped mass as weights this is exactly
    ``Φ_Nᵀ A_N Π Φ_M`` (Φ_N is A-orthonormal); on a subset of vertices the
    weighted least-squares fit ``argmin Σ_y w_y |Φ_N(y) C - (ΠΦ_M)(y)|²`` is
    used instead, as orthonormality no longer holds there. On more than
    ``NORMAL_EQUATIONS_ROWS`` rows (and 4 per unknown column) it is solved
    by the normal equations ``(Φ_Nᵀ W Φ_N) C = Φ_Nᵀ W ΠΦ_M``: there the basis
    is nearly W-orthonormal, so squaring its condition number costs no
    accuracy, and a Cholesky solve is a fraction of the SVD's cost.
    """
    rows, size = target_basis.shape
    if rows > max(NORMAL_EQUATIONS_ROWS, 4 * size):
        weighted = target_basis * np.asarray(target_weights)[:, None]
        return scipy.linalg.solve(weighted.T @ target_basis, weighted.T @ source_values, assume_a="pos")
    root = np.sqrt(target_weights)[:, None]
    solution, *_ = np.linalg.lstsq(root * target_basis, root * source_values, rcond=None)
    return solution


def zoomout(
    functional_map: np.ndarray,
    source_eigenvectors: np.ndarray,
    target_eigenvectors: np.ndarray,
    final_size: int,
    step: int = 5,
    target_rows: np.ndarray | None = None,
    target_weights: np.ndarray | None = None,
    fixed: tuple[np.ndarray, np.ndarray] | None = None,
    source_rows: np.ndarray | None = None,
    features: tuple[np.ndarray, np.ndarray] | None = None,
    patches: SurfacePatches | None = None,
    start: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Refine a square map C (k × k) to ``final_size`` by ZoomOut (module docstring).

    ``target_rows`` restricts the point maps to some target vertices (for
    speed) with ``target_weights`` the area each stands for; by default all
    target vertices, weighted by ``target_weights`` (pass the lumped mass).
    ``source_rows`` likewise restricts the candidates on the source (default
    all). ``features = (F_M, F_N)`` are per-vertex values that should agree
    across the map (e.g. distances to landmarks); they are appended to both
    embeddings of the nearest-neighbour step. ``fixed = (target_vertices, source_vertices)``
    forces known pairs (landmarks) into every point map; the pairs must be
    among ``target_rows``' positions, given as row positions.

    With ``patches`` (the source's :class:`~ib_addon.maps.SurfacePatches`)
    and ``start`` (a source vertex for each row: a map at hand), the point
    maps are found among every source vertex by descent along the edges from
    the step before (:meth:`~ib_addon.maps.SurfacePatches.descend`), at the
    first step from ``start`` or from the nearest jump vertex where that is
    closer, instead of exhaustively among ``source_rows``: from one size to
    the next the matches move little, and a descent costs a fraction of the
    search. Only the first step looks at the jump vertices (rows × 1000 ×
    size multiply-adds a step, most of a descent's cost): on the 20 pairs of
    ``bench bodies`` the scores of every later step with them, to 0.002.

    Returns the final C (final_size × final_size) and the last point map over
    the rows used.
    """
    k = functional_map.shape[0]
    rows = np.arange(target_eigenvectors.shape[0]) if target_rows is None else np.asarray(target_rows)
    weights = np.ones(rows.size) if target_weights is None else np.asarray(target_weights, dtype=np.float64)
    candidates = np.arange(source_eigenvectors.shape[0]) if source_rows is None else np.asarray(source_rows)
    k = min(k, final_size)
    current = functional_map[:k, :k]
    descending = patches is not None and start is not None
    if descending:
        candidates = np.arange(source_eigenvectors.shape[0])
    p2p = None if not descending else np.asarray(start)
    # the rows each step reads, gathered once (all source rows when descending: a view)
    source_basis = source_eigenvectors[:, :final_size] if descending else source_eigenvectors[candidates, :final_size]
    target_basis = target_eigenvectors[rows, :final_size]
    if features is not None:
        source_features, target_features = features[0][candidates], features[1][rows]
    for number, size in enumerate(sizes(k, final_size, step)[1:] + [None]):
        points = source_basis[:, :k] @ current.T
        queries = target_basis[:, :k]
        if features is not None:
            points = np.hstack([points, source_features])
            queries = np.hstack([queries, target_features])
        if descending:
            p2p = patches.descend(points, queries, p2p, jumps=number == 0)
        else:
            p2p = candidates[nearest_neighbours(points, queries)]
        if fixed is not None:
            p2p[fixed[0]] = fixed[1]
        if size is None:
            break
        current = fit_map(target_basis[:, :size], weights, source_eigenvectors[p2p, :size])
        k = size
    return current, p2p


def refine_at_size(
    p2p: np.ndarray,
    source_eigenvectors: np.ndarray,
    target_eigenvectors: np.ndarray,
    target_mass: np.ndarray,
    iterations: int = 8,
    tolerance: float = 0.002,
    fixed: tuple[np.ndarray, np.ndarray] | None = None,
    features: tuple[np.ndarray, np.ndarray] | None = None,
    patches: SurfacePatches | None = None,
    target_cells: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray, int]:
    """ZoomOut's two steps at the final size on *every* vertex, until the point map settles.

    ``C = Φ_Nᵀ A_N Π Φ_M`` and ``p2p = NN(Φ_N, Φ_M Cᵀ)`` alternate until at
    most ``tolerance`` of the target vertices change (or ``iterations``
    rounds). Sub-sampled ZoomOut sees few vertices of small, densely meshed
    parts (fingers, toes, a face); these rounds restore them.

    ``features`` as in :func:`zoomout`. ``patches`` (the source's
    :class:`~ib_addon.maps.SurfacePatches`) lets large meshes search the
    first round's point map near the previous one
    (:func:`~ib_addon.maps.nearest_on_surface`), and every later round
    moves each match by descent along the source's edges from the round
    before, or from the nearest jump vertex where that is closer
    (:meth:`~ib_addon.maps.SurfacePatches.descend`): after the first
    round most matches move between neighbours (15–25 % of the vertices a
    round), which a descent follows for a fraction of a search's cost (``bench bodies``' 20 pairs: the same mean accuracy to 0.001, the
    nearest-neighbour work of the 7K pair from 33 to 25 G multiply-adds,
    docs/measurements.md). With ``target_cells =
    (R, nearest)`` (:meth:`~ib_addon.shape.Shape.cells`: target vertices
    drawn uniformly, and each vertex's nearest of them), all rounds but the
    last run on R only (:func:`_refine_on_rows`), and the last moves every
    vertex's match by descent along the source's edges
    (:meth:`~ib_addon.maps.SurfacePatches.descend`) from the new match of
    its nearest vertex of R. A round's cost grows with the vertex count,
    while the k × k map it fits is as well determined by 30K vertices as by
    all of a 100K, 200K or 1M mesh (docs/correspondence.md, "Large
    meshes"). Returns the point map, its C and the number of rounds run.
    """
    if target_cells is not None and patches is not None and iterations > 1:
        rows, nearest_row = target_cells
        p2p, rounds = _refine_on_rows(
            p2p, source_eigenvectors, target_eigenvectors, target_mass, iterations - 1, tolerance, fixed, features, patches, rows
        )
        functional_map = fit_map(target_eigenvectors[rows], target_mass[rows], source_eigenvectors[p2p[rows]])
        start = p2p[nearest_row]
        p2p = _search(functional_map, source_eigenvectors, target_eigenvectors, features, patches, start, fixed, descend=True)
        functional_map = functional_map_from_p2p(target_eigenvectors, target_mass, source_eigenvectors, p2p)
        return p2p, functional_map, rounds + 1
    rounds = 0
    for rounds in range(1, iterations + 1):
        functional_map = functional_map_from_p2p(target_eigenvectors, target_mass, source_eigenvectors, p2p)
        updated = _search(functional_map, source_eigenvectors, target_eigenvectors, features, patches, p2p, fixed,
                          descend=patches is not None and rounds > 1, jumps=True)
        changed = np.mean(updated != p2p)
        p2p = updated
        if changed <= tolerance:
            break
    functional_map = functional_map_from_p2p(target_eigenvectors, target_mass, source_eigenvectors, p2p)
    return p2p, functional_map, rounds


def _refine_on_rows(p2p, source_eigenvectors, target_eigenvectors, target_mass, iterations, tolerance, fixed, features, patches, rows):
    """The rounds of :func:`refine_at_size` on the target ``rows`` only; the other vertices keep their match.

    Their matches are searched among as many source vertices
    (:meth:`~ib_addon.maps.SurfacePatches.thinned`).
    C is fitted on the rows (:func:`fit_map`, weighted by their masses): on
    a subset, ``Φ_Nᵀ A_N Π Φ_M`` would need Φ_N orthonormal there.
    """
    p2p = p2p.copy()
    thin = patches.thinned(rows.size)
    weights = target_mass[rows]
    basis = target_eigenvectors[rows]
    rounds = 0
    for rounds in range(1, iterations + 1):
        functional_map = fit_map(basis, weights, source_eigenvectors[p2p[rows]])
        updated = _search(functional_map, source_eigenvectors, target_eigenvectors, features, thin, p2p[rows], fixed, rows)
        changed = np.mean(updated != p2p[rows])
        p2p[rows] = updated
        if changed <= tolerance:
            break
    return p2p, rounds


def _search(functional_map, source_eigenvectors, target_eigenvectors, features, patches, start, fixed, rows=None,
            descend=False, jumps=False):
    """One nearest-neighbour step from ``start``: ``NN(Φ_N, Φ_M Cᵀ)`` on the target ``rows`` (all by default).

    ``descend``: a descent along the source's edges (:meth:`~ib_addon.maps.SurfacePatches.descend`, from the
    nearest jump vertex where that is closer when ``jumps``) instead of a search of the patches around the start.
    """
    points = source_eigenvectors @ functional_map.T
    queries = target_eigenvectors if rows is None else target_eigenvectors[rows]
    if features is not None:
        points = np.hstack([points, features[0]])
        queries = np.hstack([queries, features[1] if rows is None else features[1][rows]])
    if descend:
        updated = patches.descend(points, queries, start, jumps=jumps)
    else:
        updated = nearest_on_surface(points, queries, patches, start=start)
    if fixed is not None:
        if rows is None:
            updated[fixed[0]] = fixed[1]
        else:  # the landmarks among the rows
            position = np.minimum(np.searchsorted(rows, fixed[0]), rows.size - 1)
            among = rows[position] == fixed[0]
            updated[position[among]] = fixed[1][among]
    return updated
