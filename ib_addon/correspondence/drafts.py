"""The draft of an intrinsic estimate: the map up to the selection size, and the checks that let it pair the tips.

Steps 1–3 of the estimate (:func:`draft_active_map`): the descriptor maps
of both orientations, each refined by ZoomOut to the selection size, the
one that keeps orientation kept. Without landmarks, the draft's
extremities give the automatic landmarks (:func:`landmark_draft`), on
proxies of large shapes (:mod:`.draft_proxy`); only a draft the meshes'
placement settles pairs them (:func:`settled_draft`), after its doubted
parts are matched again on their side (:func:`side_mended_draft`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..shape import Shape
from ..zoomout import zoomout
from .descriptors_start import intrinsic_candidates
from .draft_proxy import draft_proxy, lifted_draft, uses_draft_proxy
from .estimate import MapQuality, PointMapFigures, ProgressCallback
from .landmarks import MIN_AUTOMATIC_LANDMARKS, automatic_landmarks
from .options import IntrinsicOptions
from .orientation import shape_outward_faces
from .placed_sides import rematched_sides
from .quality import map_quality
from .reflections import repair_reflections
from .refinement import full_rounds, landmark_features, sample_point_map, zoomout_rows
from .symmetry import SideCheck, detached_regions, forward_settled, shape_sides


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


def settled_draft(source: Shape, target: Shape, draft: DraftMap, check: SideCheck | None = None,
                  ) -> tuple[MapQuality, bool, np.ndarray]:
    """A draft's figures, whether it is settled (:func:`.symmetry.forward_settled`, from ``check``, the draft's
    :func:`.symmetry.shape_sides`, when given) and the automatic landmarks it pairs (none unless settled)."""
    quality = draft_quality(draft)
    settled = forward_settled(source, target, draft.p2p, quality, check)
    automatic = automatic_landmarks(source, target, draft.p2p) if settled else np.zeros((0, 2), dtype=np.int64)
    return quality, settled, automatic


def side_mended_draft(source: Shape, target: Shape, size: int, options: IntrinsicOptions, draft: DraftMap,
                      check: SideCheck | None = None) -> DraftMap | None:
    """The draft with the parts the meshes' shared axes doubt (:func:`.symmetry.shape_sides`) matched again on
    their own side of the plane (:func:`.placed_sides.rematched_sides`, in the draft's embedding
    ``Φ_M[:, :s] Cᵀ``, ``Φ_N[:, :s]`` at its selection size s), then ``DRAFT_ROUNDS`` full-resolution rounds
    at that size (:func:`.refinement.full_rounds`); None when the axes are not shared, nothing is in doubt,
    the whole map is mirrored, or a doubted region is not torn from its surroundings
    (:func:`.symmetry.detached_regions`: a limb crossing the plane, which the check would still doubt).

    A draft whose functional map is right can still send a small part onto its twin (on the posed 7K pair of
    ``bench bodies``, the draft between proxies sent each hand onto the other: 646 vertices), which
    made the draft run again on the shapes; matched again on their side, every vertex of both hands lands in
    the right hand (docs/measurements.md). ``check``: the draft's :func:`.symmetry.shape_sides` when at hand.
    """
    if check is None:
        check = shape_sides(source, target, draft.p2p)
    if not check.shared_axes or check.whole_mirrored or not check.regions:
        return None
    torn = detached_regions(check, draft.p2p, source.mesh.vertices, target.mesh.faces)
    if len(torn) < len(check.regions):  # a limb crossing the plane: the check would still doubt it
        return None
    selection = draft.functional_map.shape[0]
    phi_m = source.spectrum(size).eigenvectors[:, :selection]
    phi_n = target.spectrum(size).eigenvectors[:, :selection]
    p2p = rematched_sides(draft.p2p, check, torn, phi_m @ draft.functional_map.T, phi_n)
    none = np.zeros((0, 2), dtype=np.int64)
    p2p, _ = full_rounds(p2p, source, target, selection, none, options, draft.features, DRAFT_ROUNDS)
    return replace(draft, p2p=p2p, figures=map_quality(source, target, p2p, draft.oriented),
                   sides_rematched=round(check.mirrored_share, 4))


def checked_draft(source: Shape, target: Shape, size: int, options: IntrinsicOptions, draft: DraftMap,
                  ) -> tuple[DraftMap, MapQuality, bool, np.ndarray]:
    """:func:`settled_draft` of a draft, or, when it is not settled, of :func:`side_mended_draft` when that one
    is (else the draft's own figures)."""
    check = shape_sides(source, target, draft.p2p)  # read by both tests
    quality, settled, automatic = settled_draft(source, target, draft, check)
    if not settled:
        mended = side_mended_draft(source, target, size, options, draft, check)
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
