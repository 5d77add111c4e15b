"""From a small functional map to a point map of every vertex: ZoomOut on samples, then full-resolution rounds."""

from __future__ import annotations

import numpy as np

from .. import maps
from ..descriptors import biharmonic_distances, normalise_columns
from ..maps import nearest_on_surface, surface_patches
from ..sampling import geodesic_cells
from ..shape import Shape
from ..zoomout import refine_at_size, zoomout
from .estimate import ProgressCallback
from .options import IntrinsicOptions


def search_cells(shape: Shape) -> tuple[np.ndarray, np.ndarray] | None:
    """On a shape of more than ``maps.THINNING_ABOVE_VERTICES`` vertices, ``maps.THINNED_VERTICES``
    drawn uniformly and each vertex's nearest of them (:meth:`Shape.cells`):
    point-map searches and refinement rounds start from them
    (:func:`~ib_addon.maps.nearest_on_surface`, :func:`~ib_addon.zoomout.refine_at_size`). None below."""
    return shape.cells(maps.THINNED_VERTICES) if shape.vertex_count > maps.THINNING_ABOVE_VERTICES else None


def sample_point_map(
    points: np.ndarray, queries: np.ndarray, source: Shape, target: Shape, samples: tuple, sample_p2p: np.ndarray
) -> np.ndarray:
    """The point map of every target vertex after ZoomOut on the samples (:func:`zoomout_rows`), whose last
    point map ``sample_p2p`` gives the rows' matches: ``NN(queries, points)`` searched in the source's patches
    about the match of each vertex's nearest row along the target's edges (:func:`~ib_addon.sampling.geodesic_cells`),
    and its jump vertices (:func:`~ib_addon.maps.nearest_on_surface` from a start). On a shape of more than
    ``maps.THINNING_ABOVE_VERTICES`` vertices, the two searches from the nearest source sample instead."""
    rows, _, _, source_rows = samples
    cells = search_cells(target)
    if cells is not None:
        return nearest_on_surface(points, queries, surface_patches(source), seeds=source_rows, query_cells=cells)
    if rows.size == target.vertex_count:
        start = sample_p2p
    else:
        _, nearest = geodesic_cells(target.graph, rows)
        start = sample_p2p[np.minimum(np.searchsorted(rows, nearest), rows.size - 1)]
    return nearest_on_surface(points, queries, surface_patches(source), start=start)


def zoomout_samples(shape: Shape, count: int, seed: int, keep: np.ndarray) -> np.ndarray:
    """Vertices used inside ZoomOut: all, or ``count`` drawn in proportion to area (seeded), plus ``keep``."""
    n = shape.vertex_count
    if n <= count:
        return np.arange(n)
    rng = np.random.default_rng(seed)
    rows = rng.choice(n, size=count, replace=False, p=shape.mass / shape.mass.sum())
    return np.union1d(rows, keep)


def zoomout_rows(
    source: Shape, target: Shape, landmarks: np.ndarray, options: IntrinsicOptions
) -> tuple[np.ndarray, np.ndarray, tuple[np.ndarray, np.ndarray] | None, np.ndarray]:
    """ZoomOut's samples: target rows (:func:`zoomout_samples`, landmarks among them), their weights, the
    landmark pairs as (row position, source vertex), and the source candidates."""
    rows = zoomout_samples(target, options.zoomout_samples, options.seed, landmarks[:, 1])
    source_rows = zoomout_samples(source, options.zoomout_candidates, options.seed + 1, landmarks[:, 0])
    # rows are drawn in proportion to area, so each stands for the same area
    weights = np.ones(rows.size) if rows.size < target.vertex_count else target.mass
    fixed = (np.searchsorted(rows, landmarks[:, 1]), landmarks[:, 0]) if landmarks.size else None
    return rows, weights, fixed, source_rows


def landmark_features(source: Shape, target: Shape, size: int, landmarks: np.ndarray, weight: float):
    """Biharmonic distances to the landmarks on both shapes, scaled for the nearest-neighbour steps.

    Each column is normalised by its mass-weighted norm on its own shape
    (so a shape meshed or scaled differently compares) and multiplied by
    ``weight · sqrt(size / L)``: a spectral embedding row of size k has
    length about √k on a unit-area shape, so ``weight = 1`` gives the L
    distances about the same say as the spectral part. None without
    landmarks or weight.
    """
    if landmarks.size == 0 or weight <= 0:
        return None
    scale = weight * np.sqrt(size / landmarks.shape[0])
    pair = []
    for shape, column in ((source, 0), (target, 1)):
        spectrum = shape.spectrum(size)
        distances = biharmonic_distances(spectrum.eigenvalues, spectrum.eigenvectors, landmarks[:, column])
        pair.append(scale * normalise_columns(distances, shape.mass))
    return tuple(pair)


def zoomed_point_map(
    functional_map: np.ndarray, source: Shape, target: Shape, size: int, landmarks: np.ndarray,
    options: IntrinsicOptions, samples: tuple, features: tuple[np.ndarray, np.ndarray] | None,
    progress: ProgressCallback | None = None, rounds: int | None = None, start: np.ndarray | None = None,
) -> tuple[np.ndarray, int]:
    """Steps 4 and 5 of the estimate (docs/correspondence.md) from a square map C.

    ZoomOut from C to ``size`` on the samples (:func:`zoomout_rows`), the
    point map of every target vertex (:func:`~ib_addon.maps.nearest_on_surface`,
    landmarks fixed), then at most ``rounds`` (default
    ``options.refine_rounds``) rounds of full-resolution refinement
    (:func:`full_rounds`; none with ``rounds=0``). Returns the point map and
    the number of refinement rounds.

    ``start``: a point map of every target vertex already at hand (a draft
    of the same map): ZoomOut's point maps then descend along the source's
    edges from it, step after step (:func:`~ib_addon.zoomout.zoomout` with
    patches and a start: on the 7K pair of ``bench bodies`` 16.6 G
    multiply-adds less, the scores of its 20 pairs within 0.002, one
    +0.003, docs/measurements.md), and the point map of every vertex is
    searched around it, one search of the source's patches about each start
    and its jump vertices, as in the full-resolution rounds, instead of the
    two searches from the nearest sample (4.1 and 8.2 G multiply-adds less
    at 7K and 13K).
    """
    rows, weights, fixed, source_rows = samples
    phi_m, phi_n = source.spectrum(size).eigenvectors, target.spectrum(size).eigenvectors
    descent = (surface_patches(source), start[rows]) if start is not None else (None, None)
    refined, _ = zoomout(functional_map, phi_m, phi_n, size, options.zoomout_step, rows, weights, fixed, source_rows,
                         features, *descent)
    if start is None:
        p2p = nearest_on_surface(phi_m @ refined.T, phi_n, surface_patches(source), seeds=source_rows,
                                 query_cells=search_cells(target))
    else:
        p2p = nearest_on_surface(phi_m @ refined.T, phi_n, surface_patches(source), start=start)
    if landmarks.size:
        p2p[landmarks[:, 1]] = landmarks[:, 0]
    if rounds == 0:
        return p2p, 0
    if progress:
        progress("refinement", 0.8)
    return full_rounds(p2p, source, target, size, landmarks, options, features, rounds)


def full_rounds(
    p2p: np.ndarray, source: Shape, target: Shape, size: int, landmarks: np.ndarray, options: IntrinsicOptions,
    features: tuple[np.ndarray, np.ndarray] | None, rounds: int | None = None,
) -> tuple[np.ndarray, int]:
    """Step 5 of the estimate: at most ``rounds`` (default ``options.refine_rounds``) rounds of
    ``C = Φ_Nᵀ A_N Π Φ_M``, ``Π = NN(Φ_N, Φ_M Cᵀ)`` on every vertex at ``size``
    (:func:`~ib_addon.zoomout.refine_at_size`), landmarks fixed. Returns the point map and the rounds run."""
    phi_m, phi_n = source.spectrum(size).eigenvectors, target.spectrum(size).eigenvectors
    full_fixed = (landmarks[:, 1], landmarks[:, 0]) if landmarks.size else None
    p2p, _, done = refine_at_size(
        p2p, phi_m, phi_n, target.mass, options.refine_rounds if rounds is None else rounds, fixed=full_fixed,
        features=features, patches=surface_patches(source), target_cells=search_cells(target),
    )
    return p2p, done
