"""The intrinsic map: other pose and/or other character, on each shape's largest connected piece.

A descriptor-based map (wave kernel signatures, Laplacian and descriptor
commutativity, an orientation term) solved at a small size
(:mod:`.descriptors_start`), refined by ZoomOut (:mod:`.refinement`), with
optional landmark pairs; the orientation-preserving and -reversing
solutions are both refined and the one that keeps orientation wins, so
left and right are not swapped on symmetric shapes (the draft,
:mod:`.drafts`); mirrored parts are
repaired (:mod:`.reflections`). Without landmarks the shapes' extremities
give them (:mod:`.landmarks`); the map may also be estimated the other way
(:mod:`.directions`), and large meshes run on proxies (:mod:`.proxies`).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

from ..errors import InputError
from ..maps import functional_map_from_p2p
from ..shape import Shape
from ..spectral_projection import refine_to_triangles
from .directions import DirectionChoice, better_direction
from .drafts import DraftMap, draft_active_map, landmark_draft
from .extrinsic_refinement import extrinsic_refined_map, refinement_spectrum_size
from .estimate import MapEstimate, MapQuality, ProgressCallback
from .landmarks import (MIN_AUTOMATIC_LANDMARKS, automatic_landmarks, local_landmarks, shape_extremities,
                        validate_landmarks)
from .options import SWITCH_CHOICES, IntrinsicOptions, switched_on
from .other_pieces import map_other_pieces
from .pinned_tips import pinned_tips_map
from .placed_sides import tips_on_their_side
from .polish import polish_point_map
from .proxies import proxy_map, uses_proxy
from .quality import coverage, map_quality
from .recovery import recovered_map
from .reflections import repair_reflections
from .refinement import zoomed_point_map
from .symmetry import forward_settled, shape_sides


def finished_map(
    source: Shape, target: Shape, size: int, landmarks: np.ndarray, options: IntrinsicOptions, draft: DraftMap,
    progress: ProgressCallback | None = None,
) -> tuple[np.ndarray, MapQuality]:
    """Steps 4 and 5 and the repair after a draft: ZoomOut from its map to ``size``, the point map of every
    vertex and the full-resolution rounds (:func:`.refinement.zoomed_point_map`), then the parts mapped as
    their mirror image mended (:func:`repair_reflections`); the point map and its figures."""
    if progress:
        progress("zoomout", 0.6)
    p2p, rounds = zoomed_point_map(
        draft.functional_map, source, target, size, landmarks, options, draft.samples, draft.features, progress
    )
    full_fixed = (landmarks[:, 1], landmarks[:, 0]) if landmarks.size else None
    p2p, repaired = repair_reflections(
        source, target, p2p, size, options, draft.oriented, full_fixed, draft.features, progress
    )
    quality = MapQuality.of(
        map_quality(source, target, p2p, draft.oriented), orientation_candidate=draft.candidate, refine_rounds=rounds,
        reflections_repaired=repaired, candidates=draft.candidates,
    )
    return p2p, quality


def intrinsic_active_map(
    source: Shape, target: Shape, size: int, landmarks: np.ndarray, options: IntrinsicOptions,
    progress: ProgressCallback | None = None, starts: list | None = None,
) -> tuple[np.ndarray, MapQuality]:
    """Point map over active vertices of two connected shapes, and figures of the run: a draft
    (:func:`draft_active_map`, from ``starts`` when given) finished (:func:`finished_map`)."""
    draft = draft_active_map(source, target, size, landmarks, options, progress, starts=starts)
    return finished_map(source, target, size, landmarks, options, draft, progress)


def one_way_map(
    source: Shape, target: Shape, size: int, landmarks: np.ndarray, options: IntrinsicOptions, progress: ProgressCallback | None = None
) -> tuple[np.ndarray, MapQuality]:
    """Point map (target → source) of two connected shapes, estimated twice when automatic landmarks apply.

    Without ``landmarks``, when ``options.automatic_landmarks`` asks for it
    (up to ``options.automatic_landmark_vertices`` for ``auto``), a draft
    (:func:`draft_active_map`: the winning orientation candidate at the
    selection size with ``DRAFT_ROUNDS`` full-resolution rounds there and
    the reflection repair) pairs
    the shapes' extremities (:func:`automatic_landmarks`), and with at
    least ``MIN_AUTOMATIC_LANDMARKS`` pairs a second estimate uses them as
    landmarks: when the draft is settled (:func:`.symmetry.forward_settled`)
    the draft refined with the tips pinned (:func:`.pinned_tips.pinned_tips_map`),
    else a whole estimate from a new start (:func:`intrinsic_active_map`).
    Only a settled draft pairs them: one that is not, or that pairs fewer,
    is finished first (:func:`finished_map`) and the finished map pairs
    them (on ``bench bodies``' base → boy_teen arms up the draft paired
    none, the finished map four: 0.829 with a quarter of the sides
    swapped, 0.964 with them; on its noisy scan the unsettled draft paired
    left tips with right ones: 0.645, mirrored, against 0.956). Tips that
    the finished map pairs across the plane are paired again on their own
    side under the meshes' shared axes (:func:`.placed_sides.tips_on_their_side`:
    on random:8208 → random:8209 it swapped both arms and paired each hand
    with the other, 0.610, warned; 0.958 with the hands paired on their
    side). The first map is not taken to the full
    size, nor given its rounds at that size: the second
    estimate starts over from a small size and replaces it
    (docs/measurements.md: on the 7K and 13K pairs of ``bench bodies``, with
    the searches below, 43 % and 51 % less nearest-neighbour work, the
    scores as they were).

    A map whose own figures say it failed as a whole is estimated again
    from the meshes' placement, and the better of the two is kept
    (:func:`.recovery.recovered_map`); a sound map never gets there.
    """
    p2p, quality = landmarked_map(source, target, size, landmarks, options, progress)
    return recovered_map(source, target, size, options.initial_size, p2p, quality, lambda starts: (
        landmarked_map(source, target, size, landmarks, options, progress, starts)))


def landmarked_map(
    source: Shape, target: Shape, size: int, landmarks: np.ndarray, options: IntrinsicOptions,
    progress: ProgressCallback | None = None, starts: list | None = None,
) -> tuple[np.ndarray, MapQuality]:
    """The estimate of :func:`one_way_map` before any recovery, from ``starts`` (named small maps) instead
    of the descriptor maps when given: a whole estimate, or a draft, its automatic landmarks and the
    second estimate."""
    twice = not landmarks.size and switched_on(options.automatic_landmarks, source, target, options.automatic_landmark_vertices)
    first = progress if progress is None or not twice else (lambda stage, f: progress(stage, 0.5 * f))
    if not twice:
        p2p, quality = intrinsic_active_map(source, target, size, landmarks, options, first, starts)
        return p2p, replace(quality, automatic_landmarks=0)
    draft, quality, settled, automatic = landmark_draft(source, target, size, options, first, starts)
    p2p = draft.p2p
    if automatic.shape[0] < MIN_AUTOMATIC_LANDMARKS:
        # a draft not settled, or pairing too few tips: the finished first map pairs them, as before the draft
        p2p, quality = finished_map(source, target, size, landmarks, options, draft, first)
        check = shape_sides(source, target, p2p)
        automatic = tips_on_their_side(source, target, automatic_landmarks(source, target, p2p), check)
        if automatic.shape[0] < MIN_AUTOMATIC_LANDMARKS:
            return p2p, replace(quality, automatic_landmarks=0)
        settled = forward_settled(source, target, p2p, quality, check)
    second = None if progress is None else (lambda stage, f: progress(f"{stage} (landmarks)", 0.5 + 0.5 * f))
    if settled:
        p2p, quality = pinned_or_new_start(source, target, size, automatic, p2p, quality, options, second)
    else:
        p2p, quality = intrinsic_active_map(source, target, size, automatic, options, second)
        quality = replace(quality, second_estimate="full")
    return p2p, replace(quality, automatic_landmarks=int(automatic.shape[0]))


#: A pinned tips' map is checked against a new start when the neighbourhood of one of the source's tips (within
#: half the tips' radius along the edges) is reached at less than this share of the map's coverage overall
#: (:func:`least_tip_coverage`). On the maps of 9 pairs: 0.13–0.30 where a hand was kept on its forearm, 0.33–0.39
#: for the weakest right ones, 0.70 and more on the 7K speed pair of ``bench bodies`` (docs/measurements.md).
SPARSE_TIP_COVERAGE = 0.4

#: The whole second estimate replaces the pinned tips' map when its coverage is higher by more than this
#: (:func:`pinned_or_new_start`). Both made on the 41 settled maps of 40 pairs of random and posed bodies (the
#: point maps' share of target vertices in the right part): the three where the pinned map slid a hand onto
#: its forearm had the whole estimate ahead by 0.013–0.029 (0.821 → 0.934, 0.829 → 0.962, 0.709 → 0.970), and a
#: fourth ahead by 0.045 (0.894 → 0.968); a lead of 0.011 or less went either way by at most 0.006
#: (docs/measurements.md).
NEW_START_COVERAGE_LEAD = 0.01


def least_tip_coverage(source: Shape, p2p: np.ndarray) -> float:
    """``min_s a(B_s ∩ π(N)) / a(B_s) / c``: the smallest share of a source tip's neighbourhood B_s (the vertices
    within half the tips' radius of the tip s along the edges, :func:`.landmarks.shape_extremities`) that the point
    map reaches, over its coverage c of the whole source (:func:`.quality.coverage`); a the lumped area. 1 without
    tips."""
    tips, radius = shape_extremities(source)
    if tips.size == 0:
        return 1.0
    reached = np.zeros(source.vertex_count, dtype=bool)
    reached[p2p] = True
    overall = coverage(p2p, source.mass)
    within = np.isfinite(dijkstra(source.graph, directed=False, indices=tips, limit=0.5 * radius))
    shares = (within * (source.mass * reached)).sum(axis=1) / (within * source.mass).sum(axis=1)
    return float(shares.min() / overall) if overall > 0 else 0.0


def pinned_or_new_start(
    source: Shape, target: Shape, size: int, automatic: np.ndarray, first: np.ndarray, first_quality: MapQuality,
    options: IntrinsicOptions, progress: ProgressCallback | None = None,
) -> tuple[np.ndarray, MapQuality]:
    """The second estimate of a settled first map: the first map refined with its tips pinned
    (:func:`.pinned_tips.pinned_tips_map`), unless it reaches little of a source tip's neighbourhood
    (:func:`least_tip_coverage` below ``SPARSE_TIP_COVERAGE``) and a whole estimate from a new start with the
    same landmarks (:func:`intrinsic_active_map`) covers clearly more of the source (``coverage`` of
    :func:`map_quality` ahead by more than ``NEW_START_COVERAGE_LEAD``).

    The pinned map's searches start from the first map's matches, so a part the first map put in the wrong
    place can stay there: a hand mapped onto its own forearm, its tip pinned right but the rest of it not.
    Such a map leaves the source's hand uncovered, which the new start covers.
    """
    pinned, pinned_quality = pinned_tips_map(source, target, size, automatic, first, first_quality, options, progress)
    if least_tip_coverage(source, pinned) >= SPARSE_TIP_COVERAGE:
        return pinned, pinned_quality
    fresh, fresh_quality = intrinsic_active_map(source, target, size, automatic, options, progress)
    if fresh_quality.coverage > pinned_quality.coverage + NEW_START_COVERAGE_LEAD:
        return fresh, replace(fresh_quality, second_estimate="full: it covers more than the pinned tips' map")
    return pinned, pinned_quality


def intrinsic_map(
    source: Shape,
    target: Shape,
    k_source: int,
    k_target: int,
    landmarks: np.ndarray | None = None,
    options: IntrinsicOptions = IntrinsicOptions(),
    progress: ProgressCallback | None = None,
) -> MapEstimate:
    """The intrinsic estimate (module docstring), on each shape's largest connected piece.

    ``landmarks`` are (source, target) pairs of *input* vertex indices.
    Without them, ``options.automatic_landmarks`` estimates twice
    (:func:`one_way_map`). With ``options.both_directions`` the map is also
    estimated from the target to the source, and its inverse replaces the
    forward map when it keeps geodesic distances clearly better
    (:func:`directions.better_direction`; the report's ``direction``).
    Target vertices outside the largest piece follow it
    (:func:`other_pieces.map_other_pieces`: onto a source piece where they
    land in one, else the map of the nearest vertex of the largest piece).
    ZoomOut ends at ``min(k_source, k_target)``; with
    ``options.polish_size`` above it, a few rounds at that size follow
    (:mod:`.polish`). The returned C (k_target × k_source) is the map of the
    final point map.
    """
    pairs = np.zeros((0, 2), dtype=np.int64) if landmarks is None else validate_landmarks(
        landmarks, source.input_vertex_count, target.input_vertex_count
    )
    switches = (("automatic landmarks", options.automatic_landmarks), ("both directions", options.both_directions),
                ("proxy", options.proxy), ("extrinsic refinement", options.extrinsic_refinement))
    for label, choice in switches:
        if choice not in SWITCH_CHOICES:
            raise InputError(f"{label} must be one of {', '.join(SWITCH_CHOICES)}, got {choice!r}")
    main_source, source_keep = source.main_piece
    main_target, target_keep = target.main_piece
    local = local_landmarks(source, target, pairs, source_keep, target_keep)
    size = min(k_source, k_target, main_source.vertex_count - 1, main_target.vertex_count - 1)
    source_k = min(k_source, main_source.vertex_count - 1)
    if main_source.spectrum_k < source_k:  # computed here: at once with the pairs the refinement reads
        main_source.spectrum(max(source_k, refinement_spectrum_size(main_source, main_target, options)))
    if uses_proxy(options, main_source, main_target):
        p2p_main, quality = proxy_map(main_source, main_target, size, local, options, progress)
        both = False
    else:
        p2p_main, quality = None, MapQuality()
        both = switched_on(options.both_directions, main_source, main_target, options.both_directions_vertices)
    forward_progress = progress if progress is None or not both else (lambda stage, f: progress(stage, 0.5 * f))
    if p2p_main is None:
        p2p_main, quality = one_way_map(main_source, main_target, size, local, options, forward_progress)
        # the reverse estimate is skipped when the meshes' placement settles the forward one (.symmetry)
        if both and options.both_directions == "auto" and forward_settled(main_source, main_target, p2p_main, quality):
            both = False
            quality = replace(quality, direction=DirectionChoice(
                "forward", skipped="the placement settles the forward map"
            ))
    if both:
        reverse_progress = None if progress is None else (lambda stage, f: progress(f"{stage} (reverse)", 0.5 + 0.5 * f))
        reverse, reverse_quality = one_way_map(main_target, main_source, size, local[:, ::-1], options, reverse_progress)
        fixed = (local[:, 1], local[:, 0]) if local.size else None
        p2p_main, direction = better_direction(main_source, main_target, p2p_main, reverse, fixed)
        if direction.chosen == "reverse":
            figures = map_quality(main_source, main_target, p2p_main)
            quality = replace(
                reverse_quality, coverage=figures.coverage, orientation=figures.orientation, stretch=figures.stretch,
                candidates=None, recovery=reverse_quality.recovery or quality.recovery,
            )
        quality = replace(quality, direction=direction)
    p2p_main, polished = polish_point_map(main_source, main_target, p2p_main, size, local, options)  # off by default
    p2p_main, extrinsic, refined = extrinsic_refined_map(main_source, main_target, p2p_main, size, local, options)
    quality = replace(quality, polish=polished, extrinsic=extrinsic)
    p2p = map_other_pieces(
        source.mesh.vertices, target.mesh.vertices, source.pieces.label, target.pieces.label,
        source_keep, target_keep, p2p_main, source.mass, target.mass,
    )
    phi_m, phi_n = source.spectrum(k_source).eigenvectors, target.spectrum(k_target).eigenvectors
    functional_map = functional_map_from_p2p(phi_n, target.mass, phi_m, p2p)
    quality = replace(quality, landmarks=int(pairs.shape[0]), zoomout_size=int(size))
    pull_back = None
    if options.pull_back_in_triangles:
        big = polished.size if polished else None  # after a polish, the triangles are found at its size
        pull_back = triangle_pull_back(source, target, p2p, big or k_source, big or k_target, None if big else functional_map,
                                       embeddings=None if refined is None else (refined.source_rows, refined.target_rows))
    return MapEstimate(functional_map, "intrinsic", point_map=p2p, quality=quality, pull_back=pull_back)


def triangle_pull_back(
    source: Shape, target: Shape, p2p: np.ndarray, k_source: int, k_target: int, functional_map: np.ndarray | None,
    embeddings: tuple[np.ndarray, np.ndarray] | None = None,
) -> sp.csr_matrix:
    """The point map ``p2p`` (active indices) refined into the source's triangles (:func:`refine_to_triangles`).

    On the largest pieces, which the map was estimated on, with their own
    spectra and their own ``C = Φ_Nᵀ A_N Π Φ_M``: the whole shapes' spectra
    share their eigenfunctions with the other pieces (or leave them out).
    ``functional_map`` is C of the whole shapes, the same thing when both
    are in one piece (None: build it here from the point map). Target
    vertices on other pieces keep their matched vertex. ``embeddings``: the
    largest pieces' (source, target) rows to compare instead of the spectral
    embeddings (after the extrinsic refinement, its product space:
    :class:`.extrinsic_refinement.ExtrinsicMap`).
    """
    (main_source, source_keep), (main_target, target_keep) = source.main_piece, target.main_piece
    renumber = np.full(source.vertex_count, -1, dtype=np.int64)
    renumber[source_keep] = np.arange(source_keep.size)
    p2p_main = renumber[p2p[target_keep]]  # the largest piece maps into the largest piece
    if embeddings is None:
        phi_m = main_source.spectrum(min(k_source, main_source.vertex_count - 1)).eigenvectors
        phi_n = main_target.spectrum(min(k_target, main_target.vertex_count - 1)).eigenvectors
        if functional_map is None or main_source is not source or main_target is not target:
            functional_map = functional_map_from_p2p(phi_n, main_target.mass, phi_m, p2p_main)
        embeddings = (phi_m @ functional_map.T, phi_n)
    refined = refine_to_triangles(*embeddings, main_source.mesh.faces, p2p_main).tocoo()
    rest = np.setdiff1d(np.arange(target.vertex_count), target_keep)
    rows = np.concatenate([target_keep[refined.row], rest])
    columns = np.concatenate([source_keep[refined.col], p2p[rest]])
    weights = np.concatenate([refined.data, np.ones(rest.size)])
    return sp.csr_matrix((weights, (rows, columns)), shape=(target.vertex_count, source.vertex_count))
