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

from .alignment import SurfaceIndex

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


def gap_figures(source_points, source_faces, source_mass, target_points, target_faces, target_mass, size: float) -> dict:
    """Mean and largest gap between two surfaces, both ways, relative to ``size``.

    ``mean_gap = max(Σ_y A_y d(y, M), Σ_x A_x d(x, N)) / size`` with A the
    masses (normalised to sum 1) and d the distance to the other surface;
    ``max_gap`` the largest such distance over both vertex sets, / size.
    """
    to_source = SurfaceIndex(source_points, source_faces).closest(target_points).distance
    to_target = SurfaceIndex(target_points, target_faces).closest(source_points).distance
    mean_gap = max(float(target_mass @ to_source) / target_mass.sum(), float(source_mass @ to_target) / source_mass.sum())
    max_gap = max(float(to_source.max()), float(to_target.max()))
    return {"mean_gap": round(mean_gap / size, 5), "max_gap": round(max_gap / size, 5)}


def best_axis_rotation(source_points, source_faces, target_points, target_mass, seed: int = 0) -> tuple[np.ndarray, float]:
    """The rotation R of :func:`axis_rotations` that brings ``target_points @ Rᵀ`` nearest the source surface.

    Each R is scored by the mass-weighted mean distance of
    ``ROTATION_SAMPLES`` target vertices (drawn with ``seed``; all when
    fewer) to their nearest source vertex; ties go to the earlier rotation.
    Returns R and, for it, the samples' mean distance to the source
    *surface* (closest points on its triangles).
    """
    rows = np.arange(target_points.shape[0])
    if rows.size > ROTATION_SAMPLES:
        rows = np.sort(np.random.default_rng(seed).choice(rows.size, ROTATION_SAMPLES, replace=False))
    weights = target_mass[rows] / target_mass[rows].sum()
    tree = cKDTree(source_points)
    rotations = axis_rotations()
    scores = [float(weights @ tree.query(target_points[rows] @ r.T, k=1)[0]) for r in rotations]
    best = rotations[int(np.argmin(scores))]
    gap = SurfaceIndex(source_points, source_faces).closest(target_points[rows] @ best.T).distance
    return best, float(weights @ gap)
