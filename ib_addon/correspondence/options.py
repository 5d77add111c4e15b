"""The choices a map estimate takes: map modes, alignments, and the intrinsic estimate's options."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import maps
from ..errors import InputError
from ..shape import Shape

MAP_MODES = ("auto", "identity", "spatial", "surface", "intrinsic", "p2p")
ALIGNMENTS = ("none", "rigid", "similarity")


@dataclass(frozen=True)
class IntrinsicOptions:
    """Parameters of the intrinsic estimate (see :func:`intrinsic_map`).

    Attributes:
        initial_size: size k₀ of the descriptor-based map before ZoomOut (35: on
            the 20 pairs of ``bench bodies`` every pair within 0.002 of 40,
            with half the descriptor solve's time, docs/measurements.md).
        descriptor_count: wave kernel energies per shape.
        operator_stride: every ``operator_stride``-th descriptor also gives a
            commutativity and an orientation operator.
        landmark_energies: wave kernel energies per landmark.
        weights: (descriptors, Laplacian, commutativity, orientation) of the energy.
        zoomout_step: growth of the map's size per ZoomOut iteration.
        zoomout_samples: target vertices used inside ZoomOut (all when fewer).
        zoomout_candidates: source vertices they may match inside ZoomOut.
        selection_size: both orientation candidates are refined up to this
            size, then only the one that keeps orientation goes on.
        refine_rounds: most rounds of full-resolution refinement at the final size.
        landmark_feature_weight: weight of the distances to the landmarks
            appended to the spectral embeddings in every nearest-neighbour
            step (relative to the embeddings' typical length).
        reflection_threshold: a target region whose smoothed orientation
            field (:func:`orientation.orientation_field`) is below minus this
            value counts as mirrored.
        reflection_min_area: smallest share of the area such a region needs
            before it is repaired.
        reflection_passes: most repair passes (:func:`repair_reflections`).
        seed: seeds the choice of those vertices.
        pull_back_in_triangles: give the estimate a pull-back that moves each
            target vertex from its matched source vertex to the nearest point,
            in the spectral embedding, of the triangles around it
            (:mod:`spectral_projection`), for the output rules; the point
            map itself stays vertex to vertex.
        automatic_landmarks: without given landmarks, pair the two shapes'
            extremities through a first estimate and estimate again with
            those pairs as landmarks (:func:`automatic_landmarks`; about
            twice the time): ``"on"``, ``"off"``, or ``"auto"`` (the
            default), on while both largest pieces have at most
            ``automatic_landmark_vertices`` vertices. Measured in ``bench
            correspondence``, it rescues maps between bodies of very
            different proportions or with missing parts and costs at most
            half a percent where the map was already good
            (docs/correspondence.md).
        both_directions: also estimate the map from the target to the
            source and use its inverse where it keeps geodesic distances
            clearly better (:mod:`directions`; about twice the time again):
            ``"on"``, ``"off"``, or ``"auto"`` (the default), on while both
            largest pieces have at most ``both_directions_vertices``
            vertices. Measured in ``bench correspondence``: an estimate onto
            the rest body from a character of other proportions swapped its
            arms or legs in 4 of 12 cases, and the inverse of the other
            direction's map did not.
        proxy: estimate the map on coarse proxies of the two largest pieces
            (:func:`proxy_map`, about ``proxy_vertices`` vertices each, with
            the automatic landmarks and both directions that apply at that
            size) and refine it on the full meshes: ``"on"``, ``"off"``, or
            ``"auto"`` (the default), on while either largest piece has more
            than twice ``proxy_vertices`` (:attr:`proxy_above_vertices`, 30K by
            default), the smallest size a proxy coarsens. Measured in
            ``bench speed`` and ``bench correspondence``
            (docs/correspondence.md, "Proxies for large meshes").
        proxy_vertices: vertices of each proxy.
        automatic_landmark_vertices: ``automatic_landmarks="auto"``
            estimates twice up to this many vertices on both largest
            pieces: while the map runs at full resolution (the second
            estimate doubles the map's time; above, one estimate on samples
            keeps a pair of 100K–200K vertices within a minute,
            docs/correspondence.md, "Large meshes").
        both_directions_vertices: ``both_directions="auto"`` also estimates
            the reverse map up to this many vertices on both largest pieces
            (it doubles the map's time again).
        polish_size: after the estimate, a few full-resolution rounds at this
            size K when it is above ZoomOut's final size (:mod:`.polish`;
            0, the default: none). It costs both shapes' K eigenpairs.
        draft_proxy_vertices: the automatic landmarks' draft runs on proxies
            of about this many vertices when both largest pieces have more
            than ``proxy_keep_factor`` times as many (:mod:`.draft_proxy`;
            0: on the shapes themselves).
        extrinsic_refinement: after the estimate (and any polish), deform the
            source onto the target and match again in spectral and 3-D
            coordinates together (:mod:`.extrinsic_refinement`): ``"off"``,
            ``"on"``, or ``"auto"`` (the default: on while both largest pieces
            have at most ``extrinsic_refinement_vertices`` vertices, unless the
            map is near an isometry: one body in two poses). Measured on the 20
            pairs of ``bench bodies``: 0.961 → 0.970 of the vertices in the
            right part, with and without five landmarks (docs/bodies.md).
        extrinsic_refinement_vertices: ``extrinsic_refinement="auto"`` refines
            up to this many vertices on both largest pieces (above, the
            source's 200 eigenpairs and the fits cost more than the map: the
            53K pair of ``bench bodies`` took 44.5 s instead of 28.2 s).
        proxy_keep_factor: a piece of at most this many times
            ``proxy_vertices`` vertices is its own proxy, and
            ``proxy="auto"`` uses proxies above that size
            (:attr:`proxy_above_vertices`).
    """

    initial_size: int = 35
    descriptor_count: int = 100
    operator_stride: int = 5
    landmark_energies: int = 20
    weights: tuple[float, float, float, float] = (1e-1, 1e-3, 1.0, 1.0)
    zoomout_step: int = 5
    zoomout_samples: int = 3000
    zoomout_candidates: int = 5000
    selection_size: int = 50
    refine_rounds: int = 4
    landmark_feature_weight: float = 1.0
    reflection_threshold: float = 0.15
    reflection_min_area: float = 0.005
    reflection_passes: int = 2
    seed: int = 0
    pull_back_in_triangles: bool = True
    automatic_landmarks: str = "auto"
    both_directions: str = "auto"
    proxy: str = "auto"
    proxy_vertices: int = 15_000
    automatic_landmark_vertices: int = maps.THINNING_ABOVE_VERTICES
    both_directions_vertices: int = maps.THINNING_ABOVE_VERTICES
    proxy_keep_factor: int = 2
    polish_size: int = 0
    draft_proxy_vertices: int = 2500
    extrinsic_refinement: str = "auto"
    extrinsic_refinement_vertices: int = 30_000

    def __post_init__(self):
        if self.polish_size < 0:
            raise InputError(f"the polish size must be 0 (none) or a number of eigenfunctions, got {self.polish_size}")

    @property
    def proxy_above_vertices(self) -> int:
        """``proxy="auto"`` estimates the map on proxies when either largest piece has more vertices than this:
        the smallest size a proxy coarsens (:func:`.proxies.proxy_map`). Measured at 35K and 53K in ``bench
        correspondence`` against four estimates at full resolution: label accuracy within 0.006 (at 53K within
        0.0004 or better) in 0.6 of the map's time, and the two maps of a strong variant that had gone wrong at
        53K came out right (docs/correspondence.md, "From 30K")."""
        return self.proxy_keep_factor * self.proxy_vertices


#: Values of the auto/on/off options: ``automatic_landmarks``, ``both_directions``, ``proxy`` and ``extrinsic_refinement``.
SWITCH_CHOICES = ("auto", "on", "off")

#: The defaults' thresholds (:class:`IntrinsicOptions`), named for the documentation.
AUTOMATIC_LANDMARK_VERTICES = IntrinsicOptions.automatic_landmark_vertices
BOTH_DIRECTIONS_VERTICES = IntrinsicOptions.both_directions_vertices
PROXY_KEEP_FACTOR = IntrinsicOptions.proxy_keep_factor
PROXY_ABOVE_VERTICES = IntrinsicOptions().proxy_above_vertices
EXTRINSIC_REFINEMENT_VERTICES = IntrinsicOptions.extrinsic_refinement_vertices

@dataclass(frozen=True, eq=False)
class MapOptions:
    """What a caller asks of the map estimate; each face (the command line, the Blender operators) fills one.

    ``mode``: one of ``MAP_MODES``; ``landmarks``: (source, target) input
    vertex pairs, for the intrinsic map (in ``auto`` too); ``p2p``: the
    given point map of mode ``p2p``; ``align`` and ``refine``: ICP before a
    spatial map and ZoomOut after it; ``intrinsic``: the intrinsic
    estimate's options, whose defaults hold the size thresholds the faces
    show (:class:`IntrinsicOptions`); ``surface``: the surface transfer's
    options (:class:`~ib_addon.surface_transfer.SurfaceOptions`, None for
    its defaults); ``swap_sides``: left and right swapped where the meshes'
    placement doubts an intrinsic map's sides.
    """

    mode: str = "auto"
    landmarks: np.ndarray | None = None
    p2p: np.ndarray | None = None
    align: str = "none"
    refine: bool = False
    intrinsic: IntrinsicOptions = IntrinsicOptions()
    surface: object | None = None
    swap_sides: bool = False


def switched_on(choice: str, source: Shape, target: Shape, limit: int) -> bool:
    """Whether an auto/on/off option applies to these (connected) pieces: ``auto`` while both have at most ``limit`` vertices."""
    if choice == "auto":
        return max(source.vertex_count, target.vertex_count) <= limit
    return choice == "on"
