"""Whether two surfaces lie on each other in space: as placed, or once brought to a common placement.

The automatic map mode (:func:`correspondence.estimate_map`) takes the
spatial map when the surfaces overlap. A retopologised copy often comes
back in other units (centimetres against metres), moved, or with another
up axis (Y up against Z up); at unit area about their centroids, under one
of the 24 rotations that permute the axes, it overlaps again.
"""

from __future__ import annotations

from itertools import permutations, product

import numpy as np
from scipy.spatial import cKDTree

from ..alignment import QUERY_WORKERS, SurfaceIndex
from .estimate import GapFigures

#: Target vertices (drawn with a fixed seed) that score each rotation; the best is then checked on all.
ROTATION_SAMPLES = 1000


def axis_rotations() -> np.ndarray:
    """The 24 proper rotations of the cube (24 × 3 × 3): signed permutations of the axes with determinant +1.

    The identity comes first; mirror images (determinant -1) are not among
    them, so left and right stay where they are.
    """
    rotations = []
    for order in permutations(range(3)):
        for signs in product((1.0, -1.0), repeat=3):
            matrix = np.zeros((3, 3))
            matrix[np.arange(3), order] = signs
            if np.linalg.det(matrix) > 0:
                rotations.append(matrix)
    rotations.sort(key=lambda m: -np.trace(m))  # the identity (trace 3) first
    return np.array(rotations)


def centred(vertices: np.ndarray, mass: np.ndarray) -> np.ndarray:
    """Vertices about their area-weighted centroid: ``x - Σ_i A_i x_i / Σ_i A_i``."""
    return vertices - (mass @ vertices) / mass.sum()


#: Vertices of each side (drawn with a fixed seed; all when fewer) whose gaps to the other surface are measured.
GAP_SAMPLES = 20_000


def sampled_rows(count: int, seed: int = 0) -> np.ndarray:
    """``GAP_SAMPLES`` row indices out of ``count`` (sorted, seeded), or all of them."""
    if count <= GAP_SAMPLES:
        return np.arange(count)
    return np.sort(np.random.default_rng(seed).choice(count, GAP_SAMPLES, replace=False))


#: Vertices of each side (a subset of its ``GAP_SAMPLES``) measured first when :func:`gap_figures` has a largest-gap limit.
FIRST_GAP_SAMPLES = 1000


def gap_figures(
    source_points, source_faces, source_mass, target_points, target_faces, target_mass, size: float,
    max_gap_limit: float | None = None, source_index: SurfaceIndex | None = None,
    target_index: SurfaceIndex | None = None,
) -> dict:
    """Mean and largest gap between two surfaces, both ways, relative to ``size``.

    ``mean_gap = max(Σ_y A_y d(y, M) / Σ_y A_y, Σ_x A_x d(x, N) / Σ_x A_x) / size``
    with A the masses and d the distance to the other surface; ``max_gap``
    the largest such distance, / size. Each side is measured on at most
    ``GAP_SAMPLES`` of its vertices (the 214K body: 1 s a side instead of
    16): enough to tell the same surface from another one.

    With ``max_gap_limit``, ``FIRST_GAP_SAMPLES`` of those vertices a side
    are measured first; when their largest gap already reaches the limit,
    so does that of all the samples, and these figures are returned, with
    ``rows_measured`` (surfaces far apart: the closest points of distant
    vertices are the slow ones to find); otherwise the other samples are
    measured and joined to them. ``source_index``, ``target_index``: the surfaces'
    :class:`~ib_addon.alignment.SurfaceIndex`, when the caller has built them.
    """
    if source_index is None:
        source_index = SurfaceIndex(source_points, source_faces)
    if target_index is None:
        target_index = SurfaceIndex(target_points, target_faces)
    sides = [
        (target_points, target_mass, source_index, sampled_rows(target_points.shape[0])),
        (source_points, source_mass, target_index, sampled_rows(source_points.shape[0])),
    ]

    def distances(subsets) -> list[np.ndarray]:
        return [index.closest(points[rows]).distance for (points, _, index, _), rows in zip(sides, subsets)]

    def figures(subsets, gaps) -> tuple[float, float]:
        means = [float(mass[rows] @ gap) / float(mass[rows].sum()) for (_, mass, _, _), rows, gap in zip(sides, subsets, gaps)]
        return max(means) / size, max(float(gap.max()) for gap in gaps) / size

    subsets = [rows for *_, rows in sides]
    if max_gap_limit is None:
        gaps = distances(subsets)
    else:
        first = [rows[np.linspace(0, rows.size - 1, min(rows.size, FIRST_GAP_SAMPLES)).astype(np.int64)] for rows in subsets]
        first_gaps = distances(first)
        mean_gap, max_gap = figures(first, first_gaps)
        if max_gap >= max_gap_limit:
            return GapFigures(round(mean_gap, 5), round(max_gap, 5), rows_measured=int(max(rows.size for rows in first)))
        rest = [np.setdiff1d(rows, done, assume_unique=True) for rows, done in zip(subsets, first)]
        subsets = [np.concatenate([done, others]) for done, others in zip(first, rest)]
        gaps = [np.concatenate([done, others]) for done, others in zip(first_gaps, distances(rest))]
    mean_gap, max_gap = figures(subsets, gaps)
    return GapFigures(round(mean_gap, 5), round(max_gap, 5))


def best_axis_rotation(
    source_points, source_faces, target_points, target_mass, seed: int = 0, source_index: SurfaceIndex | None = None,
) -> tuple[np.ndarray, float]:
    """The rotation R of :func:`axis_rotations` that brings ``target_points @ Rᵀ`` nearest the source surface.

    Each R is scored by the mass-weighted mean distance of
    ``ROTATION_SAMPLES`` target vertices (drawn with ``seed``; all when
    fewer) to their nearest source vertex; ties go to the earlier rotation.
    Returns R and, for it, the samples' mean distance to the source
    *surface* (closest points on its triangles; ``source_index``: that
    surface's :class:`~ib_addon.alignment.SurfaceIndex`, when built already).
    """
    rows = np.arange(target_points.shape[0])
    if rows.size > ROTATION_SAMPLES:
        rows = np.sort(np.random.default_rng(seed).choice(rows.size, ROTATION_SAMPLES, replace=False))
    weights = target_mass[rows] / target_mass[rows].sum()
    tree = cKDTree(source_points)
    rotations = axis_rotations()
    turned = np.concatenate([target_points[rows] @ r.T for r in rotations])  # one query: one start of its threads
    distance = tree.query(turned, k=1, workers=QUERY_WORKERS)[0].reshape(len(rotations), rows.size)
    scores = [float(weights @ row) for row in distance]
    best = rotations[int(np.argmin(scores))]
    index = SurfaceIndex(source_points, source_faces) if source_index is None else source_index
    gap = index.closest(target_points[rows] @ best.T).distance
    return best, float(weights @ gap)
