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

from .maps import SurfacePatches, functional_map_from_p2p, nearest_neighbours, nearest_on_surface


def sizes(start: int, stop: int, step: int) -> list[int]:
    """The sizes visited: start, start + step, …, ending exactly at stop."""
    if stop <= start:
        return [stop]
    values = list(range(start, stop, max(1, step)))
    return values + [stop]


def fit_map(
    target_basis: np.ndarray, target_weights: np.ndarray, source_values: np.ndarray
) -> np.ndarray:
    """The map C with ``Φ_N C ≈ Π Φ_M`` on the rows given, weighted least squares.

    With every target vertex and its lumped mass as weights this is exactly
    ``Φ_Nᵀ A_N Π Φ_M`` (Φ_N is A-orthonormal); on a subset of vertices the
    weighted least-squares fit ``argmin Σ_y w_y |Φ_N(y) C - (ΠΦ_M)(y)|²`` is
    used instead, as orthonormality no longer holds there.
    """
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

    Returns the final C (final_size × final_size) and the last point map over
    the rows used.
    """
    k = functional_map.shape[0]
    rows = np.arange(target_eigenvectors.shape[0]) if target_rows is None else np.asarray(target_rows)
    weights = np.ones(rows.size) if target_weights is None else np.asarray(target_weights, dtype=np.float64)
    candidates = np.arange(source_eigenvectors.shape[0]) if source_rows is None else np.asarray(source_rows)
    k = min(k, final_size)
    current = functional_map[:k, :k]
    p2p = None
    for size in sizes(k, final_size, step)[1:] + [None]:
        points = source_eigenvectors[candidates, :k] @ current.T
        queries = target_eigenvectors[rows, :k]
        if features is not None:
            points = np.hstack([points, features[0][candidates]])
            queries = np.hstack([queries, features[1][rows]])
        p2p = candidates[nearest_neighbours(points, queries)]
        if fixed is not None:
            p2p[fixed[0]] = fixed[1]
        if size is None:
            break
        current = fit_map(target_eigenvectors[rows, :size], weights, source_eigenvectors[p2p, :size])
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
) -> tuple[np.ndarray, np.ndarray, int]:
    """ZoomOut's two steps at the final size on *every* vertex, until the point map settles.

    ``C = Φ_Nᵀ A_N Π Φ_M`` and ``p2p = NN(Φ_N, Φ_M Cᵀ)`` alternate until at
    most ``tolerance`` of the target vertices change (or ``iterations``
    rounds). Sub-sampled ZoomOut sees few vertices of small, densely meshed
    parts (fingers, toes, a face); these rounds restore them.

    ``features`` as in :func:`zoomout`. ``patches`` (the source's
    :class:`~ib_addon.maps.SurfacePatches`) lets large meshes search each
    round's point map near the previous one
    (:func:`~ib_addon.maps.nearest_on_surface`). Returns the point map, its
    C and the number of rounds run.
    """
    rounds = 0
    for rounds in range(1, iterations + 1):
        functional_map = functional_map_from_p2p(target_eigenvectors, target_mass, source_eigenvectors, p2p)
        points, queries = source_eigenvectors @ functional_map.T, target_eigenvectors
        if features is not None:
            points, queries = np.hstack([points, features[0]]), np.hstack([queries, features[1]])
        updated = nearest_on_surface(points, queries, patches, start=p2p)
        if fixed is not None:
            updated[fixed[0]] = fixed[1]
        changed = np.mean(updated != p2p)
        p2p = updated
        if changed <= tolerance:
            break
    functional_map = functional_map_from_p2p(target_eigenvectors, target_mass, source_eigenvectors, p2p)
    return p2p, functional_map, rounds
