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

from dataclasses import dataclass, replace

import numpy as np
import scipy.sparse as sp

from ..errors import InputError
from ..maps import functional_map_from_p2p
from ..shape import Shape
from ..spectral_projection import refine_to_triangles
from ..zoomout import zoomout
from .descriptors_start import intrinsic_candidates
from .directions import DirectionChoice, better_direction
from .draft_proxy import draft_proxy, lifted_draft, uses_draft_proxy
from .symmetry import forward_settled, shape_sides
from .extrinsic_refinement import extrinsic_refined_map, refinement_spectrum_size
from .estimate import MapEstimate, MapQuality, PointMapFigures, ProgressCallback
from .landmarks import MIN_AUTOMATIC_LANDMARKS, automatic_landmarks, local_landmarks, validate_landmarks
from .options import SWITCH_CHOICES, IntrinsicOptions, switched_on
from .orientation import shape_outward_faces
from .other_pieces import map_other_pieces
from .pinned_tips import pinned_tips_map
from .placed_sides import rematched_sides
from .polish import polish_point_map
from .proxies import proxy_map, uses_proxy
from .quality import map_quality
from .recovery import recovered_map
from .reflections import repair_reflections
from .refinement import full_rounds, landmark_features, sample_point_map, zoomed_point_map, zoomout_rows


#: Full-resolution rounds at the selection size of the draft whose extremities give the automatic landmarks.
DRAFT_ROUNDS = 2


@dataclass(frozen=True)
class DraftMap:
    """The start of an estimate, refined up to the selection size (:func:`draft_active_map`).

    ``functional_map``: the winning orientation candidate's map after ZoomOut
    to ``options.selection_size``; ``p2p``: its point map of every active
    target vertex (after any full-resolution rounds at that size) and
    ``figures`` that point map's :class:`~.estimate.PointMapFigures`;
    ``candidate``: that candidate's name; ``candidates``: the figures of
    both at the selection; ``samples``: ZoomOut's rows (:func:`.refinement.zoomout_rows`);
    ``features``: the distances to the landmarks appended to the embeddings
    (None without landmarks); ``oriented``: both shapes' faces, oriented outwards;
    ``proxy_vertices``: the vertex counts of the proxies it ran on (:mod:`.draft_proxy`), None on the shapes;
    ``sides_rematched``: the share of the target's area matched again on its own side
    (:func:`side_mended_draft`), None when nothing was.
    """

    functional_map: np.ndarray
    p2p: np.ndarray
    figures: PointMapFigures
    candidate: str
    candidates: dict
    samples: tuple
    features: tuple[np.ndarray, np.ndarray] | None
    oriented: tuple[np.ndarray, np.ndarray]
    proxy_vertices: tuple[int, int] | None = None
    sides_rematched: float | None = None


def draft_active_map(
    source: Shape, target: Shape, size: int, landmarks: np.ndarray, options: IntrinsicOptions,
    progress: ProgressCallback | None = None, draft_rounds: int = 0, starts: list | None = None,
) -> DraftMap:
    """Steps 1–3 of the estimate over active vertices of two connected shapes: the descriptor maps of both
    orientations (:func:`intrinsic_candidates`), each refined by ZoomOut to ``options.selection_size`` and
    given a point map of every target vertex; the one that keeps orientation wins (near ties: the larger
    coverage), and its point map takes ``draft_rounds`` full-resolution rounds at the selection size
    (:func:`.refinement.full_rounds`), which bring small parts (a star's arm tips) to their place, then
    the repair of parts mapped as their mirror image (:func:`repair_reflections`, its check alone when
    nothing is mirrored): the automatic landmarks must not pair a left hand with a right one (on the 53K
    pair of ``bench bodies`` the draft without it gave 0.619, mirrored). ``starts``: named small maps to
    refine instead of the descriptor maps (:func:`.recovery.placement_start`)."""
    source_faces, target_faces = shape_outward_faces(source), shape_outward_faces(target)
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
    results = []
    for number, (name, initial) in enumerate(candidates):
        if progress:
            progress(f"zoomout ({name})", 0.2 + 0.2 * number)
        refined, sample_p2p = zoomout(initial, phi_m, phi_n, selection, options.zoomout_step, rows, weights, fixed, source_rows, features)
        p2p = sample_point_map(phi_m[:, :selection] @ refined.T, phi_n[:, :selection], source, target, samples, sample_p2p)
        if landmarks.size:
            p2p[landmarks[:, 1]] = landmarks[:, 0]
        results.append((name, refined, p2p, map_quality(source, target, p2p, oriented)))
    # the candidate that keeps orientation; near ties go to the larger coverage
    name, refined, p2p, _ = max(results, key=lambda r: (round(r[3].orientation, 1), r[3].coverage))
    candidate_figures = {r[0]: r[3] for r in results}
    figures = candidate_figures[name]
    if draft_rounds:
        p2p, _ = full_rounds(p2p, source, target, selection, landmarks, options, features, draft_rounds)
        full_fixed = (landmarks[:, 1], landmarks[:, 0]) if landmarks.size else None
        p2p, _ = repair_reflections(source, target, p2p, size, options, oriented, full_fixed, features)
        figures = map_quality(source, target, p2p, oriented)
    return DraftMap(refined, p2p, figures, name, candidate_figures, samples, features, oriented)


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


def settled_draft(source: Shape, target: Shape, draft: DraftMap) -> tuple[MapQuality, bool, np.ndarray]:
    """A draft's figures, whether it is settled (:func:`.symmetry.forward_settled`) and the automatic landmarks it
    pairs (none unless settled)."""
    quality = draft_quality(draft)
    settled = forward_settled(source, target, draft.p2p, quality)
    automatic = automatic_landmarks(source, target, draft.p2p) if settled else np.zeros((0, 2), dtype=np.int64)
    return quality, settled, automatic


def side_mended_draft(source: Shape, target: Shape, size: int, options: IntrinsicOptions, draft: DraftMap,
                      ) -> DraftMap | None:
    """The draft with the parts the meshes' shared axes doubt (:func:`.symmetry.shape_sides`) matched again on
    their own side of the plane (:func:`.placed_sides.rematched_sides`, in the draft's embedding
    ``Φ_M[:, :s] Cᵀ``, ``Φ_N[:, :s]`` at its selection size s), then ``DRAFT_ROUNDS`` full-resolution rounds
    at that size (:func:`.refinement.full_rounds`); None when the axes are not shared, nothing is in doubt or
    the whole map is mirrored.

    A draft whose functional map is right can still send a small part onto its twin (on the posed 7K pair of
    ``bench bodies``, the draft between proxies sent each hand onto the other: 646 vertices), which
    made the draft run again on the shapes; matched again on their side, every vertex of both hands lands in
    the right hand (docs/measurements.md).
    """
    check = shape_sides(source, target, draft.p2p)
    if not check.shared_axes or check.whole_mirrored or not check.regions:
        return None
    selection = draft.functional_map.shape[0]
    phi_m = source.spectrum(size).eigenvectors[:, :selection]
    phi_n = target.spectrum(size).eigenvectors[:, :selection]
    p2p = rematched_sides(draft.p2p, check, phi_m @ draft.functional_map.T, phi_n)
    none = np.zeros((0, 2), dtype=np.int64)
    p2p, _ = full_rounds(p2p, source, target, selection, none, options, draft.features, DRAFT_ROUNDS)
    return replace(draft, p2p=p2p, figures=map_quality(source, target, p2p, draft.oriented),
                   sides_rematched=round(check.mirrored_share, 4))


def checked_draft(source: Shape, target: Shape, size: int, options: IntrinsicOptions, draft: DraftMap,
                  ) -> tuple[DraftMap, MapQuality, bool, np.ndarray]:
    """:func:`settled_draft` of a draft, or, when it is not settled, of :func:`side_mended_draft` when that one
    is (else the draft's own figures)."""
    quality, settled, automatic = settled_draft(source, target, draft)
    if not settled:
        mended = side_mended_draft(source, target, size, options, draft)
        if mended is not None:
            mended_quality, mended_settled, mended_automatic = settled_draft(source, target, mended)
            if mended_settled:
                return mended, mended_quality, mended_settled, mended_automatic
    return draft, quality, settled, automatic


def landmark_draft(
    source: Shape, target: Shape, size: int, options: IntrinsicOptions, progress: ProgressCallback | None = None,
    starts: list | None = None,
) -> tuple[DraftMap, MapQuality, bool, np.ndarray]:
    """The draft whose extremities give the automatic landmarks (:func:`draft_active_map` with ``DRAFT_ROUNDS``
    rounds) and :func:`checked_draft`'s figures of it (with the parts whose sides the placement doubts matched
    again on their own side, when that settles it).

    When :func:`.draft_proxy.uses_draft_proxy`, the draft runs between the shapes' proxies and is lifted onto
    the shapes (:func:`.draft_proxy.lifted_draft`); it is kept when it is settled and pairs at least
    ``MIN_AUTOMATIC_LANDMARKS`` tips, else the draft runs again on the shapes themselves, so that a map in
    doubt goes on from the same draft as without proxies (on the noisy scan of ``bench bodies``, the unsettled
    proxy draft finished as a map mirrored as a whole: 0.732 against 0.956).
    """
    none = np.zeros((0, 2), dtype=np.int64)
    if uses_draft_proxy(options, source, target):
        proxies = (draft_proxy(source, size, options), draft_proxy(target, size, options))
        if None not in proxies:
            draft = draft_active_map(proxies[0][0], proxies[1][0], size, none, options, progress, DRAFT_ROUNDS, starts)
            draft = lifted_draft(source, target, size, options, proxies, draft)
            draft, quality, settled, automatic = checked_draft(source, target, size, options, draft)
            if settled and automatic.shape[0] >= MIN_AUTOMATIC_LANDMARKS:
                return draft, quality, settled, automatic
    draft = draft_active_map(source, target, size, none, options, progress, DRAFT_ROUNDS, starts)
    return checked_draft(source, target, size, options, draft)


def draft_quality(draft: DraftMap) -> MapQuality:
    """The figures of a draft's point map, with both orientation candidates'."""
    return MapQuality.of(draft.figures, orientation_candidate=draft.candidate, refine_rounds=0, reflections_repaired=0,
                         candidates=draft.candidates, draft_proxy=draft.proxy_vertices,
                         draft_sides_rematched=draft.sides_rematched)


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
    left tips with right ones: 0.645, mirrored, against 0.956). The first map is not taken to the full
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
        automatic = automatic_landmarks(source, target, p2p)
        if automatic.shape[0] < MIN_AUTOMATIC_LANDMARKS:
            return p2p, replace(quality, automatic_landmarks=0)
        settled = forward_settled(source, target, p2p, quality)
    second = None if progress is None else (lambda stage, f: progress(f"{stage} (landmarks)", 0.5 + 0.5 * f))
    if settled:  # a new start would land where the first map is
        p2p, quality = pinned_tips_map(source, target, size, automatic, p2p, quality, options, second)
    else:
        p2p, quality = intrinsic_active_map(source, target, size, automatic, options, second)
        quality = replace(quality, second_estimate="full")
    return p2p, replace(quality, automatic_landmarks=int(automatic.shape[0]))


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
