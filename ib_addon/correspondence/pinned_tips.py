"""The automatic landmarks' second estimate when the first map is settled: that map refined with its tips pinned.

The automatic landmarks (:func:`.landmarks.automatic_landmarks`) pair the
shapes' extremities through a first map; a second estimate with them as
landmarks pins the tips, which a map between bodies of other proportions
lets slide. When the first map is already settled (it keeps orientation,
and the meshes' shared axes find no side in doubt:
:func:`.symmetry.forward_settled`) there is nothing left for a new start
to find: its descriptor map, its two orientation candidates and their
ZoomOut would land where the first map is. The tips are pinned by the
steps after the start instead (:func:`pinned_tips_map`), from the first
map's own functional map at a small size. The first map is the draft of
:func:`.drafts.draft_active_map` (the selection size), and the point
map after ZoomOut is searched about its matches.

Measured on the 7K pair of ``bench bodies`` (docs/bodies.md): without a
second estimate 0.899 of the vertices in the right part, with the whole
second estimate 0.922, with this one 0.920.

Searched from the first map's matches, a part that the first map put in
the wrong place can stay there (between two random bodies, a hand on its
own forearm): :func:`.intrinsic.pinned_or_new_start` also makes the whole
estimate and takes it when it covers clearly more of the source.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..shape import Shape
from ..zoomout import fit_map
from .estimate import MapQuality, ProgressCallback
from .options import IntrinsicOptions
from .orientation import shape_outward_faces
from .quality import map_quality
from .reflections import repair_reflections
from .refinement import landmark_features, zoomed_point_map, zoomout_rows

#: The first map's functional map is taken at this size, so that ZoomOut (with the tips pinned) rebuilds every
#: frequency above it: 20 and 50 gave 0.920 and 0.919 on the 7K pair of ``bench bodies``.
PINNED_START_SIZE = 20

#: Most full-resolution rounds of the pinned map (fewer when ``IntrinsicOptions.refine_rounds`` says so): its
#: ZoomOut descends from the first map's matches, so the point map starts near where the rounds end. Two rounds
#: instead of four: on the 41 pairs of ``bench bodies --per-family 10`` and ``--families folded`` the same mean
#: score (with the repair's two rounds, :data:`.reflections.REPAIR_ROUNDS`), a quarter less nearest-neighbour
#: work (docs/measurements.md).
PINNED_ROUNDS = 2


def first_map_start(first: np.ndarray, phi_m: np.ndarray, phi_n: np.ndarray, rows: np.ndarray, weights: np.ndarray,
                    start: int) -> np.ndarray:
    """``C₀ = argmin_C Σ_y w_y |Φ_N(y)[:k₀] C − Φ_M(π₁(y))[:k₀]|²`` over ZoomOut's sample rows y (:func:`fit_map`),
    π₁ the first point map and ``k₀ = start``: the first map's C at a small size."""
    return fit_map(phi_n[rows, :start], weights, phi_m[first[rows], :start])


def pinned_tips_map(
    source: Shape, target: Shape, size: int, landmarks: np.ndarray, first: np.ndarray, first_quality: MapQuality,
    options: IntrinsicOptions, progress: ProgressCallback | None = None,
) -> tuple[np.ndarray, MapQuality]:
    """Point map over active vertices of two connected shapes: the first map ``first`` refined with ``landmarks``;
    its figures replace those of ``first_quality`` (whose orientation candidate stays).

    From :func:`first_map_start` at ``PINNED_START_SIZE``: ZoomOut to
    ``size`` on the samples with the landmark pairs fixed and the distances
    to them appended to the embeddings (:func:`.refinement.landmark_features`),
    the point map of every vertex and at most ``PINNED_ROUNDS``
    full-resolution rounds (:func:`.refinement.zoomed_point_map`), then the repair of parts mapped
    as their mirror image (:func:`.reflections.repair_reflections`): the
    steps after the start of :func:`.intrinsic.intrinsic_active_map`.
    """
    oriented = (shape_outward_faces(source), shape_outward_faces(target))
    samples = zoomout_rows(source, target, landmarks, options)
    phi_m, phi_n = source.spectrum(size).eigenvectors, target.spectrum(size).eigenvectors
    initial = first_map_start(first, phi_m, phi_n, samples[0], samples[1], min(PINNED_START_SIZE, size))
    features = landmark_features(source, target, size, landmarks, options.landmark_feature_weight)
    if progress:
        progress("zoomout", 0.3)
    p2p, rounds = zoomed_point_map(initial, source, target, size, landmarks, options, samples, features, progress,
                                   rounds=min(options.refine_rounds, PINNED_ROUNDS), start=first)
    fixed = (landmarks[:, 1], landmarks[:, 0])
    p2p, repaired = repair_reflections(source, target, p2p, size, options, oriented, fixed, features, progress)
    figures = map_quality(source, target, p2p, oriented)
    return p2p, replace(
        first_quality, coverage=figures.coverage, orientation=figures.orientation, stretch=figures.stretch,
        refine_rounds=rounds, reflections_repaired=repaired, second_estimate="pinned tips",
    )
