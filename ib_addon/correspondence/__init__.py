"""A map between two shapes: the functional map C and the point map behind it.

Modes:

- ``identity``: same vertex count and order (shape keys, posed copies).
- ``p2p``: a given point map, ``p2p[target_vertex] = source_vertex``.
- ``spatial``: the surfaces overlap in space (retopology, LODs, remesh,
  decimation): each target vertex goes to the closest point of the source
  surface, optionally after a rigid or similarity alignment (ICP).
- ``intrinsic``: other pose and/or other character: a descriptor-based map
  refined by ZoomOut, with optional landmark pairs, on each shape's largest
  piece; the other pieces follow it.
- ``surface``: a target lying around part of the source (a garment, an
  accessory, a body part, a partial scan): closest points accepted by
  distance and normal angle, the rest inpainted
  (:mod:`ib_addon.surface_transfer`); the weights are made there, not
  through C.
- ``auto``: identity when the topology matches, spatial when the surfaces
  coincide as placed (:func:`.spatial.surfaces_overlap`: other characters
  at rest overlap but do not coincide), surface when the target lies around
  part of the source, leaving much of it uncovered and little of itself
  outside (:mod:`ib_addon.map_choice`), spatial when they overlap at unit
  area about their centroids under an axis rotation
  (:func:`.spatial.common_placement`), intrinsic otherwise (left and right
  swapped where the meshes' shared axes doubt them, :mod:`.placed_sides`). The choice and
  its reason in words are :attr:`MapEstimate.choice`.

Every mode ends with a point map over the target's input vertices and the
functional map ``C = Φ_Nᵀ A_N Π Φ_M`` (k_N × k_M) of that point map (for
spatial, Π is the barycentric map), plus typed figures describing its
quality (:class:`MapQuality`).

The modules, in the order of the pipeline:

- :mod:`.estimate`: the records handed on (:class:`MapEstimate`, :class:`MapQuality`);
- :mod:`.options`: map modes and the intrinsic estimate's options;
- :mod:`.known`: the identity and a given point map;
- :mod:`.placement`, :mod:`.spatial`: surfaces that overlap, and their closest points;
- :mod:`.surface`: a target lying around part of the source (garments);
- :mod:`.descriptors_start`, :mod:`.refinement`: the intrinsic estimate's start and its ZoomOut;
- :mod:`.orientation`, :mod:`.reflections`: orientation, and parts mapped as their mirror image;
- :mod:`.extremities`, :mod:`.landmarks`: given and automatic landmark pairs;
- :mod:`.directions`: the map estimated both ways;
- :mod:`.proxies`: coarse stand-ins for large meshes;
- :mod:`.symmetry`: left and right against the meshes' placement (the mirror warning, Swap Sides);
- :mod:`.placed_sides`: auto's own swap where the meshes share their axes;
- :mod:`.other_pieces`, :mod:`.intrinsic`: the whole intrinsic map;
- :mod:`.quality`: figures without ground truth, and the warnings.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..errors import InputError
from ..map_choice import MapChoice
from ..shape import Shape
from ..spectrum import check_k
from .estimate import (
    AlignmentFigures,
    AutoChoice,
    GapFigures,
    MapEstimate,
    MapQuality,
    PointMapFigures,
    ProgressCallback,
    ProxyFigures,
)
from .intrinsic import intrinsic_map
from .known import active_p2p, input_p2p, map_from_p2p, same_topology, with_input_indices
from .options import (
    ALIGNMENTS,
    AUTOMATIC_LANDMARK_VERTICES,
    BOTH_DIRECTIONS_VERTICES,
    EXTRINSIC_REFINEMENT_VERTICES,
    MAP_MODES,
    PROXY_ABOVE_VERTICES,
    PROXY_KEEP_FACTOR,
    SWITCH_CHOICES,
    IntrinsicOptions,
    MapOptions,
)
from .quality import COLLAPSED_COVERAGE, SPATIAL_GAP_WARNING, TORN_WARNING, map_quality, map_warning, torn_share
from .spatial import common_placement, spatial_map, surfaces_overlap
from .surface import around_choice, surface_estimate
from .scan_shapes import prepared_intrinsic_map
from .placed_sides import swap_by_placement
from .side_warnings import side_report, swapped_estimate

__all__ = [
    "ALIGNMENTS", "AUTOMATIC_LANDMARK_VERTICES", "BOTH_DIRECTIONS_VERTICES", "COLLAPSED_COVERAGE",
    "EXTRINSIC_REFINEMENT_VERTICES", "MAP_MODES",
    "PROXY_ABOVE_VERTICES", "PROXY_KEEP_FACTOR", "SPATIAL_GAP_WARNING", "SWITCH_CHOICES", "TORN_WARNING",
    "AlignmentFigures", "AutoChoice", "GapFigures", "IntrinsicOptions", "MapEstimate", "MapOptions", "MapQuality",
    "PointMapFigures", "map_for",
    "ProgressCallback", "ProxyFigures", "active_p2p", "common_placement", "estimate_map", "input_p2p", "intrinsic_map",
    "map_from_p2p", "map_quality", "map_warning", "same_topology", "side_report", "swapped_estimate", "spatial_map", "surfaces_overlap", "torn_share",
]


def estimate_map(
    source: Shape,
    target: Shape,
    k_source: int,
    k_target: int,
    mode: str = "identity",
    p2p: np.ndarray | None = None,
    *,
    landmarks: np.ndarray | None = None,
    align: str = "none",
    refine: bool = False,
    options: IntrinsicOptions = IntrinsicOptions(),
    progress: ProgressCallback | None = None,
    surface=None,
    swap_sides: bool = False,
) -> MapEstimate:
    """The functional map for a transfer, by ``mode`` (see module docstring).

    ``landmarks``: (source, target) input vertex pairs for the intrinsic
    mode (in auto they make an intrinsic run use them); ``align``: ICP
    before the spatial mode; ``refine``: ZoomOut iterations after it;
    ``surface``: the surface transfer's
    :class:`~ib_addon.surface_transfer.SurfaceOptions` (None: defaults);
    ``swap_sides``: an intrinsic map with left and right swapped where the
    meshes' placement doubts them (:func:`.side_warnings.swapped_estimate`).
    Inside, the map lives on active vertices (:attr:`MapEstimate.point_map`);
    here, where it leaves, it is also given over input vertices
    (:attr:`MapEstimate.p2p`), once.
    """
    estimate = chosen_estimate(
        source, target, k_source, k_target, mode, p2p, landmarks=landmarks, align=align, refine=refine,
        options=options, progress=progress, surface=surface,
    )
    if swap_sides:
        estimate = swapped_estimate(source, target, estimate, k_source, k_target)
    return with_input_indices(source, target, estimate)


def chosen_estimate(
    source: Shape,
    target: Shape,
    k_source: int,
    k_target: int,
    mode: str = "identity",
    p2p: np.ndarray | None = None,
    *,
    landmarks: np.ndarray | None = None,
    align: str = "none",
    refine: bool = False,
    options: IntrinsicOptions = IntrinsicOptions(),
    progress: ProgressCallback | None = None,
    surface=None,
) -> MapEstimate:
    """:func:`estimate_map` over active vertices: the method ``mode`` names, or the one ``auto`` picks."""
    if mode not in MAP_MODES:
        raise InputError(f"unknown map mode {mode!r}; choose one of {', '.join(MAP_MODES)}")
    if mode == "identity":
        if source.input_vertex_count != target.input_vertex_count:
            raise InputError(
                "the identity map needs meshes with the same vertex count "
                f"(source {source.input_vertex_count}, target {target.input_vertex_count})"
            )
        estimate = map_from_p2p(source, target, np.arange(target.input_vertex_count), k_source, k_target, "identity")
        return estimate
    if mode == "p2p":
        if p2p is None:
            raise InputError("map mode p2p needs a point map (--p2p FILE.npy)")
        return map_from_p2p(source, target, p2p, k_source, k_target, "p2p")
    if mode == "spatial":
        return spatial_map(source, target, k_source, k_target, align, refine)
    if mode == "intrinsic":
        return prepared_intrinsic_map(source, target, k_source, k_target, landmarks, options, progress, intrinsic_map)
    if mode == "surface":
        return surface_estimate(source, target, k_source, k_target, surface)
    # auto
    if same_topology(source, target):
        estimate = map_from_p2p(source, target, np.arange(target.input_vertex_count), k_source, k_target, "identity")
        estimate.quality = replace(estimate.quality, auto=AutoChoice("same topology"))
        estimate.choice = MapChoice("identity", "the meshes have the same topology")
        return estimate
    overlap, figures = surfaces_overlap(source, target)
    if overlap:
        estimate = spatial_map(source, target, k_source, k_target, align, refine)
        estimate.quality = replace(estimate.quality, auto=AutoChoice("surfaces overlap", figures))
        estimate.choice = MapChoice("spatial", "the surfaces overlap", figures.as_dict())
        return estimate
    around, around_figures = around_choice(source, target, surface)
    if around is not None:
        return surface_estimate(source, target, k_source, k_target, surface, choice=around)
    # past the surface transfer, the map needs the spectra
    check_k(source.vertex_count, k_source, "source")
    check_k(target.vertex_count, k_target, "target")
    rotation, placed = common_placement(source, target)
    if rotation is not None:
        estimate = spatial_map(source, target, k_source, k_target, align, refine, placement=rotation)
        estimate.quality = replace(estimate.quality, auto=AutoChoice(
            "surfaces overlap at unit area about their centroids", placed,
            rotation=tuple(map(tuple, rotation.astype(int).tolist())), as_placed=figures,
        ))
        estimate.choice = MapChoice("spatial", "the surfaces overlap at unit area about their centroids", placed.as_dict())
        return estimate
    estimate = prepared_intrinsic_map(source, target, k_source, k_target, landmarks, options, progress, intrinsic_map)
    if landmarks is None or not np.size(landmarks):  # the meshes' shared axes decide the side (.placed_sides)
        estimate = swap_by_placement(source, target, estimate, k_source, k_target)
    estimate.quality = replace(estimate.quality, auto=AutoChoice("surfaces apart", figures, placed=placed))
    estimate.choice = MapChoice("intrinsic", "the surfaces lie apart (another pose or another body)", figures.as_dict(),
                                doubt=around_figures.worn_doubt() if around_figures.looks_worn else "")
    return estimate


def map_for(
    source: Shape, target: Shape, k_source: int, k_target: int, options: MapOptions,
    progress: ProgressCallback | None = None,
) -> MapEstimate:
    """The map a face asked for in one :class:`MapOptions` record (:func:`estimate_map`)."""
    return estimate_map(
        source, target, k_source, k_target, options.mode, options.p2p, landmarks=options.landmarks,
        align=options.align, refine=options.refine, options=options.intrinsic, progress=progress,
        surface=options.surface, swap_sides=options.swap_sides,
    )
