"""The spatial map: closest points between surfaces that overlap in space, as placed or once placed together.

A retopologised, remeshed or decimated copy lies on the original: each
target vertex goes to the closest point of the source surface. The
automatic mode takes this map when the surfaces overlap as placed
(:func:`surfaces_overlap`) or at unit area about their centroids under an
axis rotation (:func:`common_placement`, :mod:`.placement`).
"""

from __future__ import annotations

import weakref

import numpy as np

from ..alignment import Alignment, SurfaceIndex, icp_align
from ..errors import InputError
from ..maps import barycentric_matrix, functional_map_from_matrix, functional_map_from_p2p, surface_patches
from ..shape import Shape
from ..surface_transfer import source_index as surface_index
from ..zoomout import refine_at_size
from .estimate import AlignmentFigures, GapFigures, MapEstimate, MapQuality
from .options import ALIGNMENTS
from .placement import best_axis_rotation, centred, gap_figures, sampled_rows
from .quality import map_quality
from .refinement import search_cells

#: Auto picks spatial when the mean gap between the surfaces is below this share of √area
#: and the largest gap below ``AUTO_SPATIAL_MAX_GAP``: the surfaces coincide. Remeshed, decimated and
#: scan-noisy copies of the body reach 0.0013 at most (``python -m bench map_choice``), a coarse UV sphere
#: (24 × 12) against an icosphere of 642 vertices 0.0026, other characters at rest 0.0052 and more; 0.0036
#: lies in the middle (the geometric mean of 0.0026 and 0.0052).
AUTO_SPATIAL_MEAN_GAP = 0.0036
AUTO_SPATIAL_MAX_GAP = 0.1
#: The same for surfaces brought together by :func:`common_placement` (unit area, centred, turned).
PLACED_MEAN_GAP = 0.003
PLACED_MAX_GAP = 0.05
#: ICP steps (similarity, on ``placement.GAP_SAMPLES`` target vertices) from such a placement, unless an
#: alignment is asked for.
PLACEMENT_ICP_STEPS = 5


def input_coordinates(shape: Shape) -> np.ndarray:
    """Active vertices in the input's own placement and units."""
    return shape.mesh.vertices / shape.mesh.scale


def largest_surface(shape: Shape, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``points`` (per active vertex) of the largest piece, with that piece's faces and masses (:attr:`Shape.main_piece`)."""
    piece, keep = shape.main_piece
    return points[keep], piece.mesh.faces, shape.mass[keep]


def surfaces_overlap(source: Shape, target: Shape) -> tuple[bool, GapFigures]:
    """Whether the two surfaces lie on each other in space, with the figures that decided.

    Measured on each mesh's largest piece (other pieces, such as eyes or a
    helper the other mesh lacks, do not decide), both ways (target vertices
    to the source surface and back), relative to √area of the larger
    piece: mean gap below ``AUTO_SPATIAL_MEAN_GAP`` and largest gap below
    ``AUTO_SPATIAL_MAX_GAP`` (:func:`placement.gap_figures`).
    """
    kept = _OVERLAPS.setdefault(target, weakref.WeakKeyDictionary())
    if source not in kept:
        source_points, source_faces, source_mass = largest_surface(source, input_coordinates(source))
        target_points, target_faces, target_mass = largest_surface(target, input_coordinates(target))
        size = np.sqrt(max(source_mass.sum() * source.mesh.total_area, target_mass.sum() * target.mesh.total_area))
        # a connected shape's surface is its largest piece: its index, kept with the shape, serves the later tests too
        source_index, target_index = (surface_index(shape) if shape.pieces.count == 1 else None for shape in (source, target))
        figures = gap_figures(
            source_points, source_faces, source_mass, target_points, target_faces, target_mass, size, AUTO_SPATIAL_MAX_GAP,
            source_index, target_index,
        )
        kept[source] = (overlapping(figures), figures)
    return kept[source]


#: :func:`surfaces_overlap` per (target, source), for as long as both live: the command line asks it before
#: choosing whether to compute spectra, then the automatic mode asks it again.
_OVERLAPS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def overlapping(figures: GapFigures, mean_gap: float = AUTO_SPATIAL_MEAN_GAP, max_gap: float = AUTO_SPATIAL_MAX_GAP) -> bool:
    """The automatic mode's test: mean gap below ``mean_gap``, largest gap below ``max_gap``."""
    return figures.mean_gap < mean_gap and figures.max_gap < max_gap


def placed_coordinates(shape: Shape, rotation: np.ndarray | None = None) -> np.ndarray:
    """Active vertices scaled so the largest piece has unit area, about its centroid
    (:func:`placement.centred`), rotated by ``rotation``."""
    _, keep = shape.main_piece
    on_piece = np.zeros(shape.vertex_count)
    on_piece[keep] = shape.mass[keep]
    points = centred(shape.mesh.vertices, on_piece) / np.sqrt(on_piece.sum())
    return points if rotation is None else points @ rotation.T


def common_placement(source: Shape, target: Shape) -> tuple[np.ndarray | None, GapFigures]:
    """The axis rotation under which the surfaces overlap at unit area about their centroids, else None.

    Both shapes are taken with their largest pieces at unit area about
    those pieces' area-weighted centroids (:func:`placed_coordinates`; the
    gaps are measured on the largest pieces), and the target under each of the 24 rotations that permute the axes
    (:func:`placement.best_axis_rotation`, on a sample of its vertices).
    When the best one's sampled mean gap is below ``PLACED_MEAN_GAP``
    it is checked like :func:`surfaces_overlap` (both ways, on up to
    ``placement.GAP_SAMPLES`` vertices a side), against
    ``PLACED_MEAN_GAP`` and ``PLACED_MAX_GAP``: tighter than for
    surfaces as placed, since a placement found by search (centred, scaled,
    turned) brings other shapes closer too (a gently bent copy came within
    0.97 % on average). So a copy in other units, moved, or with another up
    axis is still recognised as the same surface (``notoes.obj`` in
    centimetres: 0.08 % and 1.1 %); a mirror image is not.
    """
    source_points, source_faces, source_mass = largest_surface(source, placed_coordinates(source))
    target_points, target_faces, target_mass = largest_surface(target, placed_coordinates(target))
    index = SurfaceIndex(source_points, source_faces)
    rotation, score = best_axis_rotation(source_points, source_faces, target_points, target_mass, source_index=index)
    if score >= PLACED_MEAN_GAP:
        return None, GapFigures(sampled_mean_gap=round(score, 5))
    figures = gap_figures(
        source_points, source_faces, source_mass, target_points @ rotation.T, target_faces, target_mass, 1.0, PLACED_MAX_GAP,
        source_index=index,
    )
    return (rotation if overlapping(figures, PLACED_MEAN_GAP, PLACED_MAX_GAP) else None), figures


def spatial_map(
    source: Shape,
    target: Shape,
    k_source: int,
    k_target: int,
    align: str = "none",
    refine: bool = False,
    placement: np.ndarray | None = None,
) -> MapEstimate:
    """Closest points on the source surface, as placed in space (module docstring).

    With ``placement`` (a rotation, :func:`common_placement`) both surfaces
    are taken at unit area about their centroids and the target rotated by
    it instead; unless an alignment is asked for, ``PLACEMENT_ICP_STEPS``
    similarity ICP steps from there (on a sample of the target's vertices)
    remove what the centroids and areas leave. The gaps are then relative
    to that unit area.

    With ``align`` ``rigid`` or ``similarity`` the target is first moved
    onto the source by ICP (:func:`alignment.icp_align`). Each target vertex
    goes to its closest source surface point, a barycentric point; C is the
    map of that barycentric Π, and the point map takes the nearest corner.
    Quality adds the mean and largest gap between the surfaces, relative
    to the source's √area.

    With ``refine``, ZoomOut's two steps at the working size,
    ``C = Φ_Nᵀ A_N Π Φ_M`` and ``Π = NN(Φ_N, Φ_M Cᵀ)``, alternate from the
    closest-point map until it settles (:func:`zoomout.refine_at_size`),
    and C is taken from the refined point map. For surfaces that truly
    overlap the closest points are already right and refinement only
    smooths them, so it is off by default; it helps when the placement is
    only roughly aligned.
    """
    if align not in ALIGNMENTS:
        raise InputError(f"unknown alignment {align!r}; choose one of {', '.join(ALIGNMENTS)}")
    if placement is None:
        source_points, target_points = input_coordinates(source), input_coordinates(target)
        size = np.sqrt(source.mesh.total_area)
    else:
        source_points, target_points, size = placed_coordinates(source), placed_coordinates(target, placement), 1.0
    index = SurfaceIndex(source_points, source.mesh.faces)
    alignment = None
    if align != "none":
        alignment = icp_align(target_points, index, scale=(align == "similarity"))
        target_points = alignment.apply(target_points)
    elif placement is not None:  # what centroids and areas leave (a copy without some part): ICP steps from there
        unmoved = Alignment(1.0, np.eye(3), np.zeros(3), np.inf)
        rows = sampled_rows(target_points.shape[0])
        alignment = icp_align(target_points[rows], index, scale=True, iterations=PLACEMENT_ICP_STEPS, start=unmoved)
        target_points = alignment.apply(target_points)

    hit = index.closest(target_points)
    pull_back = barycentric_matrix(source.mesh.faces, hit.face, hit.weights, source.vertex_count)
    functional_map = functional_map_from_matrix(
        target.spectrum(k_target).eigenvectors, target.mass, source.spectrum(k_source).eigenvectors, pull_back
    )
    p2p = hit.nearest_corner(source.mesh.faces)
    rounds = 0
    if refine:
        size = min(k_source, k_target)
        phi_m, phi_n = source.spectrum(k_source).eigenvectors, target.spectrum(k_target).eigenvectors
        p2p, _, rounds = refine_at_size(
            p2p, phi_m[:, :size], phi_n[:, :size], target.mass, patches=surface_patches(source), target_cells=search_cells(target)
        )
        functional_map = functional_map_from_p2p(phi_n, target.mass, phi_m, p2p)
    quality = MapQuality.of(
        map_quality(source, target, p2p),
        mean_gap=round(float(target.mass @ hit.distance) / size, 5),
        max_gap=round(float(hit.distance.max()) / size, 5),
        zoomout_rounds=rounds if refine else None,
        alignment=None if alignment is None else AlignmentFigures(
            align if align != "none" else "similarity from the placement",
            round(alignment.scale, 6), round(alignment.residual / size, 6),
        ),
    )
    return MapEstimate(
        functional_map, "spatial", point_map=p2p, quality=quality,
        pull_back=None if refine else pull_back,
    )
