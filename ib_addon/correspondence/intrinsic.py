"""The intrinsic map: other pose and/or other character, on each shape's largest connected piece.

A descriptor-based map (wave kernel signatures, Laplacian and descriptor
commutativity, an orientation term) solved at a small size
(:mod:`.descriptors_start`), refined by ZoomOut (:mod:`.refinement`), with
optional landmark pairs; the orientation-preserving and -reversing
solutions are both refined and the one that keeps orientation wins, so
left and right are not swapped on symmetric shapes; mirrored parts are
repaired (:mod:`.reflections`). Without landmarks the shapes' extremities
give them (:mod:`.landmarks`); the map may also be estimated the other way
(:mod:`.directions`), and large meshes run on proxies (:mod:`.proxies`).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import scipy.sparse as sp

from ..errors import InputError
from ..maps import functional_map_from_p2p, nearest_on_surface, surface_patches
from ..shape import Shape
from ..spectral_projection import refine_to_triangles
from ..zoomout import zoomout
from .descriptors_start import intrinsic_candidates
from .directions import DirectionChoice, better_direction
from .symmetry import forward_settled
from .estimate import MapEstimate, MapQuality, ProgressCallback
from .landmarks import MIN_AUTOMATIC_LANDMARKS, automatic_landmarks, local_landmarks, validate_landmarks
from .options import SWITCH_CHOICES, IntrinsicOptions, switched_on
from .orientation import outward_faces
from .other_pieces import map_other_pieces
from .pinned_tips import pinned_tips_map
from .proxies import proxy_map, uses_proxy
from .quality import map_quality
from .recovery import recovered_map
from .reflections import repair_reflections
from .refinement import landmark_features, search_cells, zoomed_point_map, zoomout_rows


def intrinsic_active_map(
    source: Shape, target: Shape, size: int, landmarks: np.ndarray, options: IntrinsicOptions, progress: ProgressCallback | None = None,
    starts: list | None = None,
) -> tuple[np.ndarray, MapQuality]:
    """Point map over active vertices of two connected shapes, and figures of the run (from ``starts``, named
    small maps, instead of the descriptor start when given)."""
    source_faces = outward_faces(source.mesh.vertices, source.mesh.faces)
    target_faces = outward_faces(target.mesh.vertices, target.mesh.faces)
    oriented = (source_faces, target_faces)
    if progress:
        progress("descriptors", 0.1)
    candidates = starts or intrinsic_candidates(source, target, size, landmarks, options, source_faces, target_faces)
    samples = zoomout_rows(source, target, landmarks, options)
    rows, weights, fixed, source_rows = samples
    phi_m = source.spectrum(size).eigenvectors
    phi_n = target.spectrum(size).eigenvectors
    features = landmark_features(source, target, size, landmarks, options.landmark_feature_weight)
    selection = min(max(options.selection_size, options.initial_size), size)
    cells = search_cells(target)
    results = []
    for number, (name, initial) in enumerate(candidates):
        if progress:
            progress(f"zoomout ({name})", 0.2 + 0.2 * number)
        refined, _ = zoomout(initial, phi_m, phi_n, selection, options.zoomout_step, rows, weights, fixed, source_rows, features)
        p2p = nearest_on_surface(
            phi_m[:, :selection] @ refined.T, phi_n[:, :selection], surface_patches(source), seeds=source_rows, query_cells=cells
        )
        if landmarks.size:
            p2p[landmarks[:, 1]] = landmarks[:, 0]
        results.append((name, refined, map_quality(source, target, p2p, oriented)))
    # the candidate that keeps orientation; near ties go to the larger coverage
    name, refined, _ = max(results, key=lambda r: (round(r[2].orientation, 1), r[2].coverage))
    if progress:
        progress("zoomout", 0.6)
    p2p, rounds = zoomed_point_map(refined, source, target, size, landmarks, options, samples, features, progress)
    full_fixed = (landmarks[:, 1], landmarks[:, 0]) if landmarks.size else None
    p2p, repaired = repair_reflections(source, target, p2p, size, options, oriented, full_fixed, features, progress)
    quality = MapQuality.of(
        map_quality(source, target, p2p, oriented), orientation_candidate=name, refine_rounds=rounds,
        reflections_repaired=repaired, candidates={n: q for n, _, q in results},
    )
    return p2p, quality


def one_way_map(
    source: Shape, target: Shape, size: int, landmarks: np.ndarray, options: IntrinsicOptions, progress: ProgressCallback | None = None
) -> tuple[np.ndarray, MapQuality]:
    """Point map (target → source) of two connected shapes, estimated twice when automatic landmarks apply.

    Without ``landmarks``, when ``options.automatic_landmarks`` asks for it
    (up to ``options.automatic_landmark_vertices`` for ``auto``), the first map pairs the shapes'
    extremities (:func:`automatic_landmarks`) and with at least
    ``MIN_AUTOMATIC_LANDMARKS`` pairs a second estimate uses them as
    landmarks: when the first map is settled (:func:`.symmetry.forward_settled`)
    that map refined with the tips pinned (:func:`.pinned_tips.pinned_tips_map`),
    else a whole estimate from a new start (:func:`intrinsic_active_map`).
    """
    twice = not landmarks.size and switched_on(options.automatic_landmarks, source, target, options.automatic_landmark_vertices)
    first = progress if progress is None or not twice else (lambda stage, f: progress(stage, 0.5 * f))
    p2p, quality = intrinsic_active_map(source, target, size, landmarks, options, first)
    p2p, quality = recovered_map(source, target, size, options.initial_size, p2p, quality, lambda starts: (
        intrinsic_active_map(source, target, size, landmarks, options, first, starts)))
    recovery = quality.recovery
    automatic = automatic_landmarks(source, target, p2p) if twice else np.zeros((0, 2), dtype=np.int64)
    if automatic.shape[0] >= MIN_AUTOMATIC_LANDMARKS:
        second = None if progress is None else (lambda stage, f: progress(f"{stage} (landmarks)", 0.5 + 0.5 * f))
        if forward_settled(source, target, p2p, quality):  # a new start would land where the first map is
            p2p, quality = pinned_tips_map(source, target, size, automatic, p2p, quality, options, second)
        else:
            p2p, quality = intrinsic_active_map(source, target, size, automatic, options, second)
            quality = replace(quality, second_estimate="full")
    else:
        automatic = automatic[:0]
    return p2p, replace(quality, automatic_landmarks=int(automatic.shape[0]), recovery=recovery)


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
    ZoomOut ends at ``min(k_source, k_target)``; the returned C
    (k_target × k_source) is the map of the final point map.
    """
    pairs = np.zeros((0, 2), dtype=np.int64) if landmarks is None else validate_landmarks(
        landmarks, source.input_vertex_count, target.input_vertex_count
    )
    switches = (("automatic landmarks", options.automatic_landmarks), ("both directions", options.both_directions),
                ("proxy", options.proxy))
    for label, choice in switches:
        if choice not in SWITCH_CHOICES:
            raise InputError(f"{label} must be one of {', '.join(SWITCH_CHOICES)}, got {choice!r}")
    main_source, source_keep = source.main_piece
    main_target, target_keep = target.main_piece
    local = local_landmarks(source, target, pairs, source_keep, target_keep)
    size = min(k_source, k_target, main_source.vertex_count - 1, main_target.vertex_count - 1)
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
    p2p = map_other_pieces(
        source.mesh.vertices, target.mesh.vertices, source.pieces.label, target.pieces.label,
        source_keep, target_keep, p2p_main, source.mass, target.mass,
    )
    phi_m, phi_n = source.spectrum(k_source).eigenvectors, target.spectrum(k_target).eigenvectors
    functional_map = functional_map_from_p2p(phi_n, target.mass, phi_m, p2p)
    quality = replace(quality, landmarks=int(pairs.shape[0]), zoomout_size=int(size))
    pull_back = None
    if options.pull_back_in_triangles:
        pull_back = triangle_pull_back(source, target, p2p, k_source, k_target, functional_map)
    return MapEstimate(functional_map, "intrinsic", point_map=p2p, quality=quality, pull_back=pull_back)


def triangle_pull_back(
    source: Shape, target: Shape, p2p: np.ndarray, k_source: int, k_target: int, functional_map: np.ndarray
) -> sp.csr_matrix:
    """The point map ``p2p`` (active indices) refined into the source's triangles (:func:`refine_to_triangles`).

    On the largest pieces, which the map was estimated on, with their own
    spectra and their own ``C = Φ_Nᵀ A_N Π Φ_M``: the whole shapes' spectra
    share their eigenfunctions with the other pieces (or leave them out).
    ``functional_map`` is C of the whole shapes, the same thing when both
    are in one piece. Target vertices on other pieces keep their matched
    vertex.
    """
    (main_source, source_keep), (main_target, target_keep) = source.main_piece, target.main_piece
    phi_m = main_source.spectrum(min(k_source, main_source.vertex_count - 1)).eigenvectors
    phi_n = main_target.spectrum(min(k_target, main_target.vertex_count - 1)).eigenvectors
    renumber = np.full(source.vertex_count, -1, dtype=np.int64)
    renumber[source_keep] = np.arange(source_keep.size)
    p2p_main = renumber[p2p[target_keep]]  # the largest piece maps into the largest piece
    if main_source is not source or main_target is not target:
        functional_map = functional_map_from_p2p(phi_n, main_target.mass, phi_m, p2p_main)
    refined = refine_to_triangles(phi_m @ functional_map.T, phi_n, main_source.mesh.faces, p2p_main).tocoo()
    rest = np.setdiff1d(np.arange(target.vertex_count), target_keep)
    rows = np.concatenate([target_keep[refined.row], rest])
    columns = np.concatenate([source_keep[refined.col], p2p[rest]])
    weights = np.concatenate([refined.data, np.ones(rest.size)])
    return sp.csr_matrix((weights, (rows, columns)), shape=(target.vertex_count, source.vertex_count))
