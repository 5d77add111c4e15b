"""Estimating the functional map C between two shapes.

Modes:

- ``identity``: same vertex count and order (shape keys, posed copies).
- ``p2p``: a given point map, ``p2p[target_vertex] = source_vertex``.
- ``spatial``: the surfaces overlap in space (retopology, LODs, remesh,
  decimation): each target vertex goes to the closest point of the source
  surface, optionally after a rigid or similarity alignment (ICP).
- ``intrinsic``: other pose and/or other character: a descriptor-based map
  (wave kernel signatures, Laplacian and descriptor commutativity, an
  orientation term) solved at a small size, refined by ZoomOut, with
  optional landmark pairs; the orientation-preserving and -reversing
  solutions are both refined and the one that keeps orientation wins, so
  left and right are not swapped on symmetric shapes.
- ``auto``: identity when the topology matches, spatial when the surfaces
  overlap closely (as placed, or at unit area about their centroids under
  an axis rotation: :func:`common_placement`), intrinsic otherwise.

Every mode ends with a point map over the target's input vertices and the
functional map ``C = Φ_Nᵀ A_N Π Φ_M`` (k_N × k_M) of that point map (for
spatial, Π is the barycentric map), plus figures describing its quality.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Callable

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from .alignment import Alignment, SurfaceIndex, icp_align
from .descriptor_map import multiplication_operators, orientation_operators, solve_descriptor_maps
from .directions import better_direction
from .descriptors import biharmonic_distances, landmark_wave_kernels, log_energies, normalise_columns, wave_kernel_signature
from .errors import InputError
from .extremities import extremities, paired_extremities
from .landmarks import validate_landmarks
from .mesh import median_edge_length, triangle_areas
from . import maps
from .maps import (
    barycentric_matrix,
    functional_map_from_matrix,
    functional_map_from_p2p,
    nearest_on_surface,
    validate_p2p,
)
from .orientation import orientation_field, orientation_score, outward_faces, vertex_normals
from .other_pieces import map_other_pieces
from .placement import best_axis_rotation, centred, gap_figures, sampled_rows
from .proxy import lift_point_map, proxy_mesh
from .shape import Shape
from .spectral_projection import refine_to_triangles
from .symmetry import forward_settled
from .zoomout import fit_map, refine_at_size, zoomout

MAP_MODES = ("auto", "identity", "spatial", "intrinsic", "p2p")
ALIGNMENTS = ("none", "rigid", "similarity")

#: ``progress(stage, fraction)`` within the map estimation.
ProgressCallback = Callable[[str, float], None]


@dataclass
class MapEstimate:
    """A functional map C (k_N × k_M) and how it was obtained.

    ``p2p`` is the point map over *input* vertices when one is known,
    ``mode`` the method that ran and ``quality`` figures describing it.
    ``pull_back``, when the map is finer than vertex to vertex (a spatial
    map's barycentric Π), is that Π over active vertices (n_N × n_M).

    C is given as the array or as a function that builds it
    (``map_or_builder``) and is read as :attr:`functional_map`: a map known
    as a point map (identity, a given p2p) builds C, and so the target's
    spectrum, only when something reads it. A transfer that only pulls the
    groups back through the point map never does.
    """

    map_or_builder: np.ndarray | Callable[[], np.ndarray]
    mode: str
    p2p: np.ndarray | None = None
    quality: dict = field(default_factory=dict)
    pull_back: sp.csr_matrix | None = None

    @property
    def functional_map(self) -> np.ndarray:
        """C (k_N × k_M), built on first use when it was given as a function."""
        if callable(self.map_or_builder):
            self.map_or_builder = np.asarray(self.map_or_builder())
        return self.map_or_builder


@dataclass(frozen=True)
class IntrinsicOptions:
    """Parameters of the intrinsic estimate (see :func:`intrinsic_map`).

    Attributes:
        initial_size: size k₀ of the descriptor-based map before ZoomOut.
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
            ``AUTOMATIC_LANDMARK_VERTICES`` vertices. Measured in ``bench
            correspondence``, it rescues maps between bodies of very
            different proportions or with missing parts and costs at most
            half a percent where the map was already good
            (docs/correspondence.md).
        both_directions: also estimate the map from the target to the
            source and use its inverse where it keeps geodesic distances
            clearly better (:mod:`directions`; about twice the time again):
            ``"on"``, ``"off"``, or ``"auto"`` (the default), on while both
            largest pieces have at most ``BOTH_DIRECTIONS_VERTICES``
            vertices. Measured in ``bench correspondence``: an estimate onto
            the rest body from a character of other proportions swapped its
            arms or legs in 4 of 12 cases, and the inverse of the other
            direction's map did not.
        proxy: estimate the map on coarse proxies of the two largest pieces
            (:func:`proxy_map`, about ``proxy_vertices`` vertices each, with
            the automatic landmarks and both directions that apply at that
            size) and refine it on the full meshes: ``"on"``, ``"off"``, or
            ``"auto"`` (the default), on while either largest piece has more
            than twice ``proxy_vertices`` (``PROXY_ABOVE_VERTICES``, 30K by
            default), the smallest size a proxy coarsens. Measured in
            ``bench speed`` and ``bench correspondence``
            (docs/correspondence.md, "Proxies for large meshes").
        proxy_vertices: vertices of each proxy.
    """

    initial_size: int = 40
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


#: Values of the auto/on/off options: ``automatic_landmarks``, ``both_directions`` and ``proxy``.
SWITCH_CHOICES = ("auto", "on", "off")

#: ``automatic_landmarks="auto"`` estimates twice up to this many vertices on both largest pieces: while the
#: map runs at full resolution (the second estimate doubles the map's time; above, one estimate on samples
#: keeps a pair of 100K–200K vertices within a minute, docs/correspondence.md, "Large meshes").
AUTOMATIC_LANDMARK_VERTICES = maps.THINNING_ABOVE_VERTICES

#: ``both_directions="auto"`` also estimates the reverse map up to this many vertices on both largest pieces
#: (it doubles the map's time again).
BOTH_DIRECTIONS_VERTICES = AUTOMATIC_LANDMARK_VERTICES

#: A piece of at most this many times ``IntrinsicOptions.proxy_vertices`` vertices is its own proxy.
PROXY_KEEP_FACTOR = 2

#: ``proxy="auto"`` estimates the map on proxies when either largest piece has more vertices than this: the
#: smallest size a default proxy coarsens (:func:`proxy_map`). Measured at 35K and 53K in ``bench
#: correspondence`` against four estimates at full resolution: label accuracy within 0.006 (at 53K within 0.0004
#: or better) in 0.6 of the map's time, and the two maps of a strong variant that had gone wrong at 53K came out
#: right (docs/correspondence.md, "From 30K").
PROXY_ABOVE_VERTICES = PROXY_KEEP_FACTOR * IntrinsicOptions.proxy_vertices

#: Fewer paired extremities than this do not make a second estimate.
MIN_AUTOMATIC_LANDMARKS = 3


# --------------------------------------------------------------------------
# shared helpers
# --------------------------------------------------------------------------


def active_p2p(
    source: Shape, target: Shape, p2p_input: np.ndarray, name: str = "the point map", hint: str = ""
) -> np.ndarray:
    """A point map over input vertices restricted to active vertices of both shapes.

    Target vertices that are loose are dropped by the restriction; a target
    vertex mapped to a loose source vertex is an error. ``name`` names the
    map in messages, ``hint`` ends the one about loose source vertices.
    """
    p2p_input = validate_p2p(p2p_input, target.input_vertex_count, source.input_vertex_count)
    chosen = target.from_input(p2p_input)
    if np.any(chosen < 0):
        raise InputError(f"{name} leaves some target vertices that lie on faces unmapped (-1)")
    mapped = source.mesh.active_of_input[chosen]
    if np.any(mapped < 0):
        count = int(np.count_nonzero(mapped < 0))
        raise InputError(f"{name} sends {count} target vertices on faces to loose source vertices{hint}")
    return mapped


def input_p2p(source: Shape, target: Shape, active: np.ndarray) -> np.ndarray:
    """A point map over active vertices spread to the target's *input* vertices.

    Values are source *input* vertex indices (the first input vertex of each
    active source vertex); a loose target vertex (no face, no weight in any
    output) gets -1.
    """
    first_input = np.full(source.vertex_count, -1, dtype=np.int64)
    used = np.flatnonzero(source.mesh.active_of_input >= 0)
    first_input[source.mesh.active_of_input[used[::-1]]] = used[::-1]
    return target.to_input(first_input[active], fill=-1)


def map_from_p2p(source: Shape, target: Shape, p2p_input: np.ndarray, k_source: int, k_target: int, mode: str = "p2p") -> MapEstimate:
    """C from a known point map: ``C = Φ_Nᵀ A_N Π Φ_M``, built when first read (:class:`MapEstimate`).

    The point map is checked at once.
    """
    if mode == "identity":
        mapped = active_p2p(
            source, target, p2p_input, "the identity map", " (the meshes' loose vertices differ: use map mode spatial or intrinsic)"
        )
    else:
        mapped = active_p2p(source, target, p2p_input)

    def build() -> np.ndarray:
        phi_m = source.spectrum(k_source).eigenvectors
        phi_n = target.spectrum(k_target).eigenvectors
        return functional_map_from_p2p(phi_n, target.mass, phi_m, mapped)

    return MapEstimate(build, mode, p2p=np.asarray(p2p_input, dtype=np.int64))


def same_topology(source: Shape, target: Shape) -> bool:
    """Same input vertex count, same welding and the same triangles: the identity applies."""
    return (
        source.input_vertex_count == target.input_vertex_count
        and np.array_equal(source.mesh.active_of_input, target.mesh.active_of_input)
        and np.array_equal(source.mesh.faces, target.mesh.faces)
    )


def coverage(p2p: np.ndarray, source_mass: np.ndarray) -> float:
    """Share of the source's area hit by the point map (1 for a bijection)."""
    return float(source_mass[np.unique(p2p)].sum() / source_mass.sum())


#: A point map reaching less than this share of the source area it could
#: reach (:func:`map_warning`) is reported as collapsed …
COLLAPSED_COVERAGE = 0.1

#: … a point map that tears more than this share of the target's edges
#: (:func:`torn_share`) as scattered …
TORN_WARNING = 0.25

#: … where an edge is torn when its ends land farther apart than this (both
#: shapes at unit area), or five median edge lengths of either mesh if more …
TORN_DISTANCE = 0.1

#: … and a spatial map whose target lies farther than this from the source
#: surface, on average and relative to √area, as a map between surfaces apart.
SPATIAL_GAP_WARNING = 0.1


def torn_share(source: Shape, target: Shape, p2p: np.ndarray) -> float:
    """Share of target edges (a, b) whose images land far apart: ``|x_M(π(a)) - x_M(π(b))| > d``.

    ``p2p`` gives each active target vertex its active source vertex; both
    shapes are at unit area, and ``d = max(TORN_DISTANCE, 5 ℓ_M, 5 ℓ_N)`` with
    ℓ the median edge length, so a coarser or denser mesh on either side
    tears nothing. A continuous map tears only the edges along its seams
    (0.000 on the bundled human's posed pairs); a map with a tenth of its
    vertices sent at random tears about 0.17 of the edges, a random map 0.88.
    """
    edges = target.edges
    if edges.size == 0:
        return 0.0
    xs, xt = source.mesh.vertices, target.mesh.vertices
    mapped = np.linalg.norm(xs[p2p[edges[:, 0]]] - xs[p2p[edges[:, 1]]], axis=1)
    longest = max(median_edge_length(xt, edges), median_edge_length(xs, source.edges))
    distance = max(TORN_DISTANCE, 5.0 * longest)
    return float(np.mean(mapped > distance))


def map_warning(estimate: MapEstimate, source: Shape, target: Shape) -> str | None:
    """A warning when the estimate's map is likely wrong, else None.

    A spatial map is judged by how far the target lies from the source
    surface (``mean_gap`` in its quality figures): beyond
    ``SPATIAL_GAP_WARNING`` the surfaces do not overlap, and closest points
    mean little. Its coverage is no guide: a target whose vertices crowd on
    one part of the surface reaches little of the source and is still right.
    Any other point map is judged by its coverage (:func:`coverage`, over
    all active vertices) against what a map could reach with the target's
    vertex count, ``min(1, n_N / n_M)`` (a decimated target reaches fewer
    source vertices): below ``COLLAPSED_COVERAGE`` of that, every target
    vertex sees much the same few atoms, and the groups come out nearly
    constant. It is also judged by the share of target edges it tears
    (:func:`torn_share`): above ``TORN_WARNING`` the map is torn or
    scattered, and the groups are likely wrong where it tears.
    """
    if estimate.mode == "spatial":
        gap = estimate.quality.get("mean_gap")
        if gap is None or gap <= SPATIAL_GAP_WARNING:
            return None
        return (
            f"the target lies on average {gap:.3g} × √(source area) from the source surface: "
            "the spatial map is likely wrong (try the intrinsic map, or an alignment)"
        )
    if estimate.p2p is None or estimate.mode == "identity":
        return None
    p2p = np.asarray(estimate.p2p, dtype=np.int64)
    active = p2p[target.mesh.active_of_input >= 0]
    active = source.mesh.active_of_input[active[active >= 0]]
    active = active[active >= 0]
    if active.size == 0:
        return None
    reached = coverage(active, source.mass)
    possible = min(1.0, target.vertex_count / source.vertex_count)
    if reached < COLLAPSED_COVERAGE * possible:
        return (
            f"the {estimate.mode} map reaches only {100 * reached:.1f} % of the source surface: "
            "the transferred groups are likely wrong (try another map mode, or landmarks)"
        )
    chosen = target.from_input(p2p)
    mapped = source.mesh.active_of_input[np.maximum(chosen, 0)]
    if np.all(chosen >= 0) and np.all(mapped >= 0):
        torn = torn_share(source, target, mapped)
        if torn > TORN_WARNING:
            return (
                f"the {estimate.mode} map sends neighbouring vertices far apart on {100 * torn:.0f} % of the target's edges: "
                "it is torn, and the groups are likely wrong where it tears (check the point map, or add landmarks)"
            )
    return None


def map_quality(source: Shape, target: Shape, p2p: np.ndarray, oriented: tuple[np.ndarray, np.ndarray] | None = None) -> dict:
    """Figures of a point map over active vertices that need no ground truth.

    ``coverage``: share of source area reached (a map folding onto one half
    of a symmetric shape reaches about half); ``orientation``: share of the
    target area whose image keeps orientation (see
    :func:`orientation.orientation_score`); ``stretch``: median over target
    edges of ``|log(mapped length / length)|`` with both shapes at unit
    area (0 for an isometry, large for a scattered map).
    """
    source_faces, target_faces = oriented if oriented is not None else (
        outward_faces(source.mesh.vertices, source.mesh.faces),
        outward_faces(target.mesh.vertices, target.mesh.faces),
    )
    xs, xt = source.mesh.vertices, target.mesh.vertices
    areas = 0.5 * np.linalg.norm(np.cross(xt[target_faces[:, 1]] - xt[target_faces[:, 0]], xt[target_faces[:, 2]] - xt[target_faces[:, 0]]), axis=1)
    edges = target.edges
    length = np.linalg.norm(xt[edges[:, 0]] - xt[edges[:, 1]], axis=1)
    mapped = np.linalg.norm(xs[p2p[edges[:, 0]]] - xs[p2p[edges[:, 1]]], axis=1)
    # an edge collapsed onto one source vertex counts as stretched by the source's edge length
    floor = np.median(length) * 1e-3
    stretch = np.abs(np.log(np.maximum(mapped, floor) / np.maximum(length, floor)))
    return {
        "coverage": round(coverage(p2p, source.mass), 4),
        "orientation": round(orientation_score(xs, vertex_normals(xs, source_faces), target_faces, areas, p2p), 4),
        "stretch": round(float(np.median(stretch)), 4),
    }


# --------------------------------------------------------------------------
# spatial
# --------------------------------------------------------------------------


def input_coordinates(shape: Shape) -> np.ndarray:
    """Active vertices in the input's own placement and units."""
    return shape.mesh.vertices / shape.mesh.scale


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
            p2p, phi_m[:, :size], phi_n[:, :size], target.mass, patches=source.patches, target_cells=search_cells(target)
        )
        functional_map = functional_map_from_p2p(phi_n, target.mass, phi_m, p2p)
    quality = {
        "mean_gap": round(float(target.mass @ hit.distance) / size, 5),
        "max_gap": round(float(hit.distance.max()) / size, 5),
        **map_quality(source, target, p2p),
    }
    if refine:
        quality["zoomout_rounds"] = rounds
    if alignment is not None:
        quality["alignment"] = {
            "type": align if align != "none" else "similarity from the placement",
            "scale": round(alignment.scale, 6), "residual": round(alignment.residual / size, 6),
        }
    return MapEstimate(
        functional_map, "spatial", p2p=input_p2p(source, target, p2p), quality=quality,
        pull_back=None if refine else pull_back,
    )


# --------------------------------------------------------------------------
# intrinsic
# --------------------------------------------------------------------------


def main_component(shape: Shape) -> tuple[Shape, np.ndarray]:
    """The connected piece with the largest area as its own shape, and its vertices' indices in ``shape``.

    Returns ``(shape, all active vertices)`` when the shape is connected.
    The piece is kept with the shape (:meth:`Shape.derive`), so its
    spectrum (and reflection) are computed once per shape, not once per map.
    """
    piece = shape.derive("main component", lambda: largest_piece(shape))
    return (shape, np.arange(shape.vertex_count)) if piece is None else piece


def connected_pieces(shape: Shape) -> tuple[int, np.ndarray]:
    """``(count, label)``: the shape's connected pieces (across shared vertices), kept with the shape."""

    def labels():
        n, faces = shape.vertex_count, shape.mesh.faces
        adjacency = sp.coo_matrix((np.ones(faces.size), (faces.reshape(-1), np.roll(faces, 1, axis=1).reshape(-1))), shape=(n, n))
        return connected_components(adjacency, directed=False)

    return shape.derive("pieces", labels)


def largest_piece(shape: Shape) -> tuple[Shape, np.ndarray] | None:
    """:func:`main_component` of a shape in several pieces; None when it is connected."""
    n = shape.vertex_count
    faces = shape.mesh.faces
    count, label = connected_pieces(shape)
    if count == 1:
        return None
    area = np.bincount(label, weights=shape.mass, minlength=count)
    keep = np.flatnonzero(label == int(np.argmax(area)))
    renumber = np.full(n, -1, dtype=np.int64)
    renumber[keep] = np.arange(keep.size)
    kept_faces = renumber[faces[label[faces[:, 0]] == int(np.argmax(area))]]
    return Shape(shape.mesh.vertices[keep], kept_faces, weld=False), keep


def spectral_descriptors(shape: Shape, k: int, landmarks: np.ndarray, options: IntrinsicOptions, energies: tuple) -> np.ndarray:
    """Wave kernel signatures and, per landmark, wave kernels centred there; columns mass-normalised.

    ``energies`` = (signature energies, landmark energies, σ of each), shared by both shapes.
    """
    spectrum = shape.spectrum(k)
    signature_energies, signature_sigma, landmark_energies, landmark_sigma = energies
    columns = [wave_kernel_signature(spectrum.eigenvalues, spectrum.eigenvectors, signature_energies, signature_sigma)]
    if landmarks.size:
        columns.append(
            landmark_wave_kernels(spectrum.eigenvalues, spectrum.eigenvectors, landmarks, landmark_energies, landmark_sigma)
        )
    return normalise_columns(np.concatenate(columns, axis=1), shape.mass)


def operator_columns(options: IntrinsicOptions, landmark_count: int) -> np.ndarray:
    """Descriptor columns that also give commutativity and orientation operators."""
    signature = np.arange(0, options.descriptor_count, options.operator_stride)
    per_landmark = np.arange(0, options.landmark_energies, options.operator_stride)
    landmark = (options.descriptor_count + np.arange(landmark_count)[:, None] * options.landmark_energies + per_landmark[None, :]).reshape(-1)
    return np.concatenate([signature, landmark])


def descriptor_terms(
    shape: Shape, landmarks: np.ndarray, faces: np.ndarray, size: int, k0: int, ops: np.ndarray,
    options: IntrinsicOptions, energies: tuple,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One side of the descriptor map's energy: the descriptors' coefficients ``Φᵀ A F`` (k₀ × descriptors),
    and the multiplication and orientation operators of the columns ``ops``.

    The operators are sums over vertices and triangles; on a shape of more
    than ``maps.THINNING_ABOVE_VERTICES`` vertices they are summed over a
    sample (:func:`operator_quadrature`), since the k₀ × k₀ operators of
    smooth functions need no more (the descriptor map only starts ZoomOut).
    """
    descriptors = spectral_descriptors(shape, size, landmarks, options, energies)
    phi = shape.spectrum(k0).eigenvectors
    rows, weights, chosen, face_scale = operator_quadrature(shape, faces)
    return (
        phi.T @ (shape.mass[:, None] * descriptors),
        multiplication_operators(phi[rows], weights, descriptors[rows][:, ops]),
        face_scale * orientation_operators(shape.mesh.vertices, chosen, phi, descriptors[:, ops]),
    )


def operator_quadrature(shape: Shape, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Vertices with weights, and triangles with a scale, over which :func:`descriptor_terms` sums its operators.

    Every vertex with its mass and every triangle (scale 1), up to
    ``maps.THINNING_ABOVE_VERTICES`` vertices. Above, a quadrature: the vertices of
    :func:`search_cells`, each weighted by the mass of its geodesic Voronoi
    cell, ``w_r = Σ_{v: nearest(v) = r} A_v`` (so the weights still sum to
    the area), and as many triangles as twice those vertices, drawn
    uniformly (seeded), their sum scaled by ``area(all) / area(drawn)``.
    """
    cells = search_cells(shape)
    if cells is None:
        return np.arange(shape.vertex_count), shape.mass, faces, 1.0
    rows, nearest = cells
    weights = np.bincount(np.searchsorted(rows, nearest), weights=shape.mass, minlength=rows.size)
    count = min(faces.shape[0], 2 * rows.size)
    chosen = faces[np.sort(np.random.default_rng(0).choice(faces.shape[0], size=count, replace=False))]
    # the lumped masses sum to the area of all triangles
    scale = float(shape.mass.sum() / triangle_areas(shape.mesh.vertices, chosen).sum())
    return rows, weights, chosen, scale


def intrinsic_candidates(
    source: Shape,
    target: Shape,
    size: int,
    landmarks: np.ndarray,
    options: IntrinsicOptions,
    source_faces: np.ndarray,
    target_faces: np.ndarray,
) -> list[tuple[str, np.ndarray]]:
    """The orientation-preserving and -reversing descriptor maps (k₀ × k₀), both solved.

    A shape mapped to itself (:func:`self_symmetry`) has the same
    descriptors and operators on both sides; they are computed once.
    """
    k0 = min(options.initial_size, size)
    values = (source.spectrum(size).eigenvalues, target.spectrum(size).eigenvalues)
    energies = (*log_energies(values, options.descriptor_count), *log_energies(values, options.landmark_energies))
    terms = (size, k0, operator_columns(options, landmarks.shape[0]), options, energies)
    a, dm, om = descriptor_terms(source, landmarks[:, 0], source_faces, *terms)
    itself = target is source and target_faces is source_faces and np.array_equal(landmarks[:, 0], landmarks[:, 1])
    b, dn, on = (a, dm, om) if itself else descriptor_terms(target, landmarks[:, 1], target_faces, *terms)
    lam_m, lam_n = source.spectrum(k0).eigenvalues, target.spectrum(k0).eigenvalues
    preserving, reversing = solve_descriptor_maps(a, b, lam_m, lam_n, dm, dn, om, on, options.weights)
    return [("preserving", preserving), ("reversing", reversing)]


def landmark_features(source: Shape, target: Shape, size: int, landmarks: np.ndarray, weight: float):
    """Biharmonic distances to the landmarks on both shapes, scaled for the nearest-neighbour steps.

    Each column is normalised by its mass-weighted norm on its own shape
    (so a shape meshed or scaled differently compares) and multiplied by
    ``weight · sqrt(size / L)``: a spectral embedding row of size k has
    length about √k on a unit-area shape, so ``weight = 1`` gives the L
    distances about the same say as the spectral part. None without
    landmarks or weight.
    """
    if landmarks.size == 0 or weight <= 0:
        return None
    scale = weight * np.sqrt(size / landmarks.shape[0])
    pair = []
    for shape, column in ((source, 0), (target, 1)):
        spectrum = shape.spectrum(size)
        distances = biharmonic_distances(spectrum.eigenvalues, spectrum.eigenvectors, landmarks[:, column])
        pair.append(scale * normalise_columns(distances, shape.mass))
    return tuple(pair)


def zoomout_samples(shape: Shape, count: int, seed: int, keep: np.ndarray) -> np.ndarray:
    """Vertices used inside ZoomOut: all, or ``count`` drawn in proportion to area (seeded), plus ``keep``."""
    n = shape.vertex_count
    if n <= count:
        return np.arange(n)
    rng = np.random.default_rng(seed)
    rows = rng.choice(n, size=count, replace=False, p=shape.mass / shape.mass.sum())
    return np.union1d(rows, keep)


def self_symmetry(shape: Shape, size: int, options: IntrinsicOptions, faces: np.ndarray) -> np.ndarray:
    """The shape's intrinsic reflection as a point map onto itself (active vertices).

    The orientation-reversing descriptor map from the shape to itself,
    refined by ZoomOut to ``size``, then one point map at full resolution:
    on a left-right symmetric body it sends each point to its mirror image.
    Rounds of full-resolution refinement (as for the map itself) left the
    reflection as it was (on the bundled body, every vertex within 0.02 of
    its mirror image either way) at the cost of four more searches.
    """
    none = np.zeros((0, 2), dtype=np.int64)
    _, reversing = intrinsic_candidates(shape, shape, size, none, options, faces, faces)
    phi = shape.spectrum(size).eigenvectors
    rows = zoomout_samples(shape, options.zoomout_samples, options.seed, none[:, 0])
    candidates = zoomout_samples(shape, options.zoomout_candidates, options.seed + 1, none[:, 0])
    weights = np.ones(rows.size) if rows.size < shape.vertex_count else shape.mass
    refined, _ = zoomout(reversing[1], phi, phi, size, options.zoomout_step, rows, weights, None, candidates)
    return nearest_on_surface(phi @ refined.T, phi, shape.patches, seeds=candidates, query_cells=search_cells(shape))


def search_cells(shape: Shape) -> tuple[np.ndarray, np.ndarray] | None:
    """On a shape of more than ``maps.THINNING_ABOVE_VERTICES`` vertices, ``maps.THINNED_VERTICES``
    drawn uniformly and each vertex's nearest of them (:meth:`Shape.cells`):
    point-map searches and refinement rounds start from them
    (:func:`~ib_addon.maps.nearest_on_surface`, :func:`~ib_addon.zoomout.refine_at_size`). None below."""
    return shape.cells(maps.THINNED_VERTICES) if shape.vertex_count > maps.THINNING_ABOVE_VERTICES else None


def source_reflection(shape: Shape, size: int, options: IntrinsicOptions, faces: np.ndarray) -> np.ndarray:
    """:func:`self_symmetry`, kept with the shape per size and options (:meth:`Shape.derive`)."""
    return shape.derive(("reflection", size, options), lambda: self_symmetry(shape, size, options, faces))


def mirrored_regions(field: np.ndarray, target: Shape, threshold: float, min_area: float) -> list[np.ndarray]:
    """Connected regions of target vertices where ``field < -threshold``, each covering at least ``min_area``."""
    inside = np.flatnonzero(field < -threshold)
    if inside.size == 0:
        return []
    faces = target.mesh.faces
    n = target.vertex_count
    keep = np.zeros(n, dtype=bool)
    keep[inside] = True
    edges = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    edges = edges[keep[edges[:, 0]] & keep[edges[:, 1]]]
    graph = sp.coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(n, n))
    _, label = connected_components(graph, directed=False)
    area = np.bincount(label[inside], weights=target.mass[inside], minlength=label.max() + 1)
    big = np.flatnonzero(area >= min_area * target.mass.sum())
    return [inside[label[inside] == region] for region in big]


def torn_regions(p2p: np.ndarray, source: Shape, target: Shape, min_area: float) -> list[np.ndarray]:
    """Pieces of the target cut off by tears of the map, each covering at least ``min_area`` (and under a third).

    A target edge is torn when its image is longer than ten times the
    median target edge (both shapes at unit area): its ends went to places
    far apart. Cutting the torn edges leaves the bulk of the shape and
    pieces whose images were taken from elsewhere (a foot mapped onto the
    other foot).
    """
    xs, xt = source.mesh.vertices, target.mesh.vertices
    edges = target.edges
    length = np.linalg.norm(xt[edges[:, 0]] - xt[edges[:, 1]], axis=1)
    mapped = np.linalg.norm(xs[p2p[edges[:, 0]]] - xs[p2p[edges[:, 1]]], axis=1)
    whole = edges[mapped <= 10.0 * np.median(length)]
    n = target.vertex_count
    graph = sp.coo_matrix((np.ones(len(whole)), (whole[:, 0], whole[:, 1])), shape=(n, n))
    count, label = connected_components(graph, directed=False)
    area = np.bincount(label, weights=target.mass, minlength=count) / target.mass.sum()
    pieces = np.flatnonzero((area >= min_area) & (area < 1.0 / 3.0))
    return [np.flatnonzero(label == piece) for piece in pieces]


def maps_onto_itself(images: np.ndarray, mirror: np.ndarray, positions: np.ndarray, mass: np.ndarray) -> bool:
    """Whether the reflection keeps a set of source points in place as a whole.

    True when the (area-weighted) centroid of the reflected points lies
    within half the set's RMS radius of the original centroid: a part on
    the plane of symmetry (a head) maps onto itself, a part off it (a hand)
    onto its twin on the other side, which must not be taken.
    """
    w = mass[images] / mass[images].sum()
    centre = w @ positions[images]
    radius = np.sqrt(w @ np.sum((positions[images] - centre) ** 2, axis=1))
    return bool(np.linalg.norm(w @ positions[mirror[images]] - centre) < 0.5 * radius)


def attaches_better(region: np.ndarray, p2p: np.ndarray, mirror: np.ndarray, target: Shape, positions: np.ndarray) -> bool:
    """Whether reflecting a region's images joins them to the images of the ring around it.

    The ring is the target vertices next to the region; its images are
    where the region should continue. A part mapped onto its twin (the left
    foot onto the right one) lies far from them and its reflection close.
    True when the mean distance from the ring's images to the nearest
    reflected image is under half of that to the nearest current image.
    """
    inside = np.zeros(target.vertex_count, dtype=bool)
    inside[region] = True
    edges = target.mesh.faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    ring = np.unique(edges[inside[edges[:, 0]] & ~inside[edges[:, 1]], 1])
    if ring.size == 0:
        return False
    anchors = positions[p2p[ring]]
    current = cKDTree(positions[p2p[region]]).query(anchors, k=1)[0].mean()
    reflected = cKDTree(positions[mirror[p2p[region]]]).query(anchors, k=1)[0].mean()
    return bool(reflected < 0.5 * current)


def repair_reflections(
    source: Shape,
    target: Shape,
    p2p: np.ndarray,
    size: int,
    options: IntrinsicOptions,
    oriented: tuple[np.ndarray, np.ndarray],
    fixed: tuple[np.ndarray, np.ndarray] | None,
    features: tuple[np.ndarray, np.ndarray] | None = None,
    progress: ProgressCallback | None = None,
) -> tuple[np.ndarray, int]:
    """Undo parts mapped as their mirror image (a reflected head or hand).

    ZoomOut settles each part's orientation from low frequencies, which on
    a nearly symmetric part (a head) cannot tell left from right; the
    global orientation term does not reach there. Where the orientation
    field is clearly negative over a region of some size
    (:func:`mirrored_regions`) and the source's own reflection
    (:func:`self_symmetry`, computed only when needed and once per source
    shape, :func:`source_reflection`) maps the region's
    images onto themselves (:func:`maps_onto_itself`: a part on the plane
    of symmetry) or joins them to their surroundings
    (:func:`attaches_better`: a part mapped onto its twin), the images are
    sent through the reflection, then the map is refined again at full
    resolution. A pass is
    kept only when it raises the orientation score of the whole map, so a
    shape without a symmetry is left alone. Returns the map and the number
    of passes kept.
    """
    source_faces, target_faces = oriented
    xs = source.mesh.vertices
    normals = vertex_normals(xs, source_faces)
    phi_m = source.spectrum(size).eigenvectors
    phi_n = target.spectrum(size).eigenvectors
    mirror = None
    kept = 0
    score = map_quality(source, target, p2p, oriented)["orientation"]
    for _ in range(options.reflection_passes):
        field = orientation_field(xs, normals, target.mesh.vertices, target_faces, target.mass, target.stiffness, p2p)
        regions = mirrored_regions(field, target, options.reflection_threshold, options.reflection_min_area)
        torn = torn_regions(p2p, source, target, options.reflection_min_area)
        if not regions and not torn:
            break
        if mirror is None:
            if progress:
                progress("symmetry", 0.85)
            mirror = source_reflection(source, size, options, source_faces)
        regions = [
            r for r in regions
            if maps_onto_itself(p2p[r], mirror, xs, source.mass) or attaches_better(r, p2p, mirror, target, xs)
        ] + [r for r in torn if attaches_better(r, p2p, mirror, target, xs)]
        if not regions:
            break
        candidate = p2p.copy()
        for region in regions:
            candidate[region] = mirror[candidate[region]]
        candidate, _, _ = refine_at_size(
            candidate, phi_m, phi_n, target.mass, options.refine_rounds, fixed=fixed, features=features,
            patches=source.patches, target_cells=search_cells(target),
        )
        candidate_score = map_quality(source, target, candidate, oriented)["orientation"]
        if candidate_score <= score:
            break
        p2p, score, kept = candidate, candidate_score, kept + 1
    return p2p, kept


def zoomout_rows(
    source: Shape, target: Shape, landmarks: np.ndarray, options: IntrinsicOptions
) -> tuple[np.ndarray, np.ndarray, tuple[np.ndarray, np.ndarray] | None, np.ndarray]:
    """ZoomOut's samples: target rows (:func:`zoomout_samples`, landmarks among them), their weights, the
    landmark pairs as (row position, source vertex), and the source candidates."""
    rows = zoomout_samples(target, options.zoomout_samples, options.seed, landmarks[:, 1])
    source_rows = zoomout_samples(source, options.zoomout_candidates, options.seed + 1, landmarks[:, 0])
    # rows are drawn in proportion to area, so each stands for the same area
    weights = np.ones(rows.size) if rows.size < target.vertex_count else target.mass
    fixed = (np.searchsorted(rows, landmarks[:, 1]), landmarks[:, 0]) if landmarks.size else None
    return rows, weights, fixed, source_rows


def zoomed_point_map(
    functional_map: np.ndarray, source: Shape, target: Shape, size: int, landmarks: np.ndarray,
    options: IntrinsicOptions, samples: tuple, features: tuple[np.ndarray, np.ndarray] | None,
    progress: ProgressCallback | None = None,
) -> tuple[np.ndarray, int]:
    """Steps 4 and 5 of the estimate (docs/correspondence.md) from a square map C.

    ZoomOut from C to ``size`` on the samples (:func:`zoomout_rows`), the
    point map of every target vertex (:func:`~ib_addon.maps.nearest_on_surface`,
    landmarks fixed), then rounds of full-resolution refinement
    (:func:`~ib_addon.zoomout.refine_at_size`). Returns the point map and
    the number of refinement rounds.
    """
    rows, weights, fixed, source_rows = samples
    phi_m, phi_n = source.spectrum(size).eigenvectors, target.spectrum(size).eigenvectors
    refined, _ = zoomout(functional_map, phi_m, phi_n, size, options.zoomout_step, rows, weights, fixed, source_rows, features)
    p2p = nearest_on_surface(phi_m @ refined.T, phi_n, source.patches, seeds=source_rows, query_cells=search_cells(target))
    full_fixed = (landmarks[:, 1], landmarks[:, 0]) if landmarks.size else None
    if full_fixed is not None:
        p2p[full_fixed[0]] = full_fixed[1]
    if progress:
        progress("refinement", 0.8)
    p2p, _, rounds = refine_at_size(
        p2p, phi_m, phi_n, target.mass, options.refine_rounds, fixed=full_fixed, features=features,
        patches=source.patches, target_cells=search_cells(target),
    )
    return p2p, rounds


def intrinsic_active_map(
    source: Shape, target: Shape, size: int, landmarks: np.ndarray, options: IntrinsicOptions, progress: ProgressCallback | None = None
) -> tuple[np.ndarray, dict]:
    """Point map over active vertices of two connected shapes, and figures of the run."""
    source_faces = outward_faces(source.mesh.vertices, source.mesh.faces)
    target_faces = outward_faces(target.mesh.vertices, target.mesh.faces)
    oriented = (source_faces, target_faces)
    if progress:
        progress("descriptors", 0.1)
    candidates = intrinsic_candidates(source, target, size, landmarks, options, source_faces, target_faces)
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
            phi_m[:, :selection] @ refined.T, phi_n[:, :selection], source.patches, seeds=source_rows, query_cells=cells
        )
        if landmarks.size:
            p2p[landmarks[:, 1]] = landmarks[:, 0]
        results.append((name, refined, map_quality(source, target, p2p, oriented)))
    # the candidate that keeps orientation; near ties go to the larger coverage
    name, refined, _ = max(results, key=lambda r: (round(r[2]["orientation"], 1), r[2]["coverage"]))
    if progress:
        progress("zoomout", 0.6)
    p2p, rounds = zoomed_point_map(refined, source, target, size, landmarks, options, samples, features, progress)
    full_fixed = (landmarks[:, 1], landmarks[:, 0]) if landmarks.size else None
    p2p, repaired = repair_reflections(source, target, p2p, size, options, oriented, full_fixed, features, progress)
    quality = {**map_quality(source, target, p2p, oriented), "orientation_candidate": name,
               "refine_rounds": rounds, "reflections_repaired": repaired,
               "candidates": {n: q for n, _, q in results}}
    return p2p, quality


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
    main_source, source_keep = main_component(source)
    main_target, target_keep = main_component(target)
    local = local_landmarks(source, target, pairs, source_keep, target_keep)
    size = min(k_source, k_target, main_source.vertex_count - 1, main_target.vertex_count - 1)
    if uses_proxy(options, main_source, main_target):
        p2p_main, quality = proxy_map(main_source, main_target, size, local, options, progress)
        both = False
    else:
        p2p_main, quality = None, {}
        both = switched_on(options.both_directions, main_source, main_target, BOTH_DIRECTIONS_VERTICES)
    forward_progress = progress if progress is None or not both else (lambda stage, f: progress(stage, 0.5 * f))
    if p2p_main is None:
        p2p_main, quality = one_way_map(main_source, main_target, size, local, options, forward_progress)
        # --- the reverse estimate is skipped when the meshes' placement settles the forward one (ib_addon.symmetry)
        if both and options.both_directions == "auto" and forward_settled(main_source, main_target, p2p_main, quality):
            both = False
            quality["direction"] = {"chosen": "forward", "reverse": "skipped: the placement settles the forward map"}
        # ---
    if both:
        reverse_progress = None if progress is None else (lambda stage, f: progress(f"{stage} (reverse)", 0.5 + 0.5 * f))
        reverse, reverse_quality = one_way_map(main_target, main_source, size, local[:, ::-1], options, reverse_progress)
        fixed = (local[:, 1], local[:, 0]) if local.size else None
        p2p_main, direction = better_direction(main_source, main_target, p2p_main, reverse, fixed)
        if direction["chosen"] == "reverse":
            quality = {**reverse_quality, **map_quality(main_source, main_target, p2p_main)}
            quality.pop("candidates", None)
        quality["direction"] = direction
    p2p = map_other_pieces(
        source.mesh.vertices, target.mesh.vertices, connected_pieces(source)[1], connected_pieces(target)[1],
        source_keep, target_keep, p2p_main, source.mass, target.mass,
    )
    phi_m, phi_n = source.spectrum(k_source).eigenvectors, target.spectrum(k_target).eigenvectors
    functional_map = functional_map_from_p2p(phi_n, target.mass, phi_m, p2p)
    quality = {**quality, "landmarks": int(pairs.shape[0]), "zoomout_size": int(size)}
    pull_back = None
    if options.pull_back_in_triangles:
        pull_back = triangle_pull_back(source, target, p2p, k_source, k_target, functional_map)
    return MapEstimate(functional_map, "intrinsic", p2p=input_p2p(source, target, p2p), quality=quality, pull_back=pull_back)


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
    (main_source, source_keep), (main_target, target_keep) = main_component(source), main_component(target)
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


def one_way_map(
    source: Shape, target: Shape, size: int, landmarks: np.ndarray, options: IntrinsicOptions, progress: ProgressCallback | None = None
) -> tuple[np.ndarray, dict]:
    """Point map (target → source) of two connected shapes, estimated twice when automatic landmarks apply.

    Without ``landmarks``, when ``options.automatic_landmarks`` asks for it
    (``AUTOMATIC_LANDMARK_VERTICES`` for ``auto``), the first map pairs the shapes'
    extremities (:func:`automatic_landmarks`) and with at least
    ``MIN_AUTOMATIC_LANDMARKS`` pairs a second estimate uses them as
    landmarks (:func:`intrinsic_active_map` both times).
    """
    twice = not landmarks.size and switched_on(options.automatic_landmarks, source, target, AUTOMATIC_LANDMARK_VERTICES)
    first = progress if progress is None or not twice else (lambda stage, f: progress(stage, 0.5 * f))
    p2p, quality = intrinsic_active_map(source, target, size, landmarks, options, first)
    automatic = automatic_landmarks(source, target, p2p) if twice else np.zeros((0, 2), dtype=np.int64)
    if automatic.shape[0] >= MIN_AUTOMATIC_LANDMARKS:
        second = None if progress is None else (lambda stage, f: progress(f"{stage} (landmarks)", 0.5 + 0.5 * f))
        p2p, quality = intrinsic_active_map(source, target, size, automatic, options, second)
    else:
        automatic = automatic[:0]
    quality["automatic_landmarks"] = int(automatic.shape[0])
    return p2p, quality


def switched_on(choice: str, source: Shape, target: Shape, limit: int) -> bool:
    """Whether an auto/on/off option applies to these (connected) pieces: ``auto`` while both have at most ``limit`` vertices."""
    if choice == "auto":
        return max(source.vertex_count, target.vertex_count) <= limit
    return choice == "on"


def uses_proxy(options: IntrinsicOptions, source: Shape, target: Shape) -> bool:
    """Whether :func:`proxy_map` runs: ``options.proxy`` is ``"on"``, or ``"auto"`` and a proxy coarsens the larger
    piece (more than ``PROXY_KEEP_FACTOR · options.proxy_vertices`` vertices: ``PROXY_ABOVE_VERTICES`` by
    default); never when neither piece has more vertices than a proxy would."""
    larger = max(source.vertex_count, target.vertex_count)
    if larger <= options.proxy_vertices:
        return False
    return options.proxy == "on" or (options.proxy == "auto" and larger > PROXY_KEEP_FACTOR * options.proxy_vertices)


def shape_proxy(shape: Shape, count: int) -> tuple[Shape, np.ndarray, np.ndarray]:
    """The shape's proxy (:func:`proxy.proxy_mesh`, in the shape's unit-area coordinates) as a Shape, each
    vertex's proxy vertex and the proxy's vertices; kept with the shape, so a source mapped onto several
    targets builds its proxy (and the proxy's spectrum) once. A shape of at most ``PROXY_KEEP_FACTOR · count``
    vertices is its own proxy (a 13K mesh mapped onto a 200K one is not coarsened): a copy over its active
    vertices, so that the proxy's input vertices are the shape's active ones, with the spectrum it has."""

    def build():
        if shape.vertex_count <= PROXY_KEEP_FACTOR * count:
            copy = Shape(shape.mesh.vertices, shape.mesh.faces, weld=False)
            if shape.spectrum_k and copy.vertex_count == shape.vertex_count:
                copy.set_spectrum(shape.spectrum(shape.spectrum_k))
            return copy, np.arange(shape.vertex_count), shape.mesh.vertices
        vertices, faces, cluster = proxy_mesh(shape.mesh.vertices, shape.mesh.faces, shape.graph, count)
        return Shape(vertices, faces, weld=False), cluster, vertices

    return shape.derive(("proxy", count), build)


def proxy_landmarks(landmarks: np.ndarray, source_cluster: np.ndarray, target_cluster: np.ndarray) -> np.ndarray:
    """Landmark pairs (active vertices) as pairs of proxy vertices; of pairs sharing a target proxy vertex the first is kept."""
    if landmarks.size == 0:
        return landmarks
    pairs = np.stack([source_cluster[landmarks[:, 0]], target_cluster[landmarks[:, 1]]], axis=1)
    _, first = np.unique(pairs[:, 1], return_index=True)
    return pairs[np.sort(first)]


def proxy_map(
    source: Shape, target: Shape, size: int, landmarks: np.ndarray, options: IntrinsicOptions,
    progress: ProgressCallback | None = None,
) -> tuple[np.ndarray, dict]:
    """Point map over active vertices of two connected shapes, estimated on proxies and refined on the shapes.

    1. Both shapes are cut into about ``options.proxy_vertices`` cells along
       the surface (:func:`shape_proxy`, :func:`proxy.proxy_mesh`); the
       proxies get their own spectra (k = size).
    2. :func:`intrinsic_map` runs between the proxies, with the automatic
       landmarks and both directions as ``options`` sets them for that size,
       and the landmarks carried to the proxies (:func:`proxy_landmarks`).
    3. Each target vertex takes its cell's match
       (:func:`proxy.lift_point_map`); given landmarks are fixed.
    4. That point map's C at ``options.selection_size`` (:func:`~ib_addon.zoomout.fit_map`
       on ZoomOut's samples) goes on as a candidate of the estimate on the
       shapes would: ZoomOut to ``size`` on the full shapes' spectra, the
       point map of every vertex and the refinement rounds
       (:func:`zoomed_point_map`).

    On the stretched 214K pair of ``bench speed`` one estimate at full
    resolution swapped parts of the hands (14 % of the vertices more than
    5 % of the diagonal off), the proxies none (docs/correspondence.md).
    Refining the lifted map directly, without step 4's ZoomOut, left it
    coarser in the hands (mean error 0.0136 of the diagonal there, 0.0055
    with it).
    The figures of the proxies' estimate are under ``quality["proxy"]``.
    """
    source_proxy, source_cluster, source_proxy_vertices = shape_proxy(source, options.proxy_vertices)
    target_proxy, target_cluster, target_proxy_vertices = shape_proxy(target, options.proxy_vertices)
    proxy_size = min(size, source_proxy.vertex_count - 1, target_proxy.vertex_count - 1)
    inner = None if progress is None else (lambda stage, f: progress(f"{stage} (proxy)", 0.8 * f))
    estimate = intrinsic_map(
        source_proxy, target_proxy, proxy_size, proxy_size, proxy_landmarks(landmarks, source_cluster, target_cluster),
        replace(options, proxy="off", pull_back_in_triangles=False), inner,
    )
    lifted = lift_point_map(estimate.p2p, target_cluster, target_proxy_vertices, source.mesh.vertices, source_proxy_vertices)
    if landmarks.size:
        lifted[landmarks[:, 1]] = landmarks[:, 0]
    if progress:
        progress("zoomout", 0.82)
    samples = zoomout_rows(source, target, landmarks, options)
    rows, weights = samples[0], samples[1]
    start = min(options.selection_size, size)
    phi_m, phi_n = source.spectrum(size).eigenvectors, target.spectrum(size).eigenvectors
    initial = fit_map(phi_n[rows, :start], weights, phi_m[lifted[rows], :start])
    features = landmark_features(source, target, size, landmarks, options.landmark_feature_weight)
    p2p, rounds = zoomed_point_map(initial, source, target, size, landmarks, options, samples, features)
    inner_quality = {key: value for key, value in estimate.quality.items() if key != "candidates"}
    quality = {
        **map_quality(source, target, p2p), "refine_rounds": rounds,
        "automatic_landmarks": inner_quality.get("automatic_landmarks", 0),
        "proxy": {"vertices": [source_proxy.vertex_count, target_proxy.vertex_count], **inner_quality},
    }
    if "direction" in inner_quality:  # decided on the proxies
        quality["direction"] = inner_quality["direction"]
    return p2p, quality


def automatic_landmarks(source: Shape, target: Shape, p2p: np.ndarray) -> np.ndarray:
    """Landmark pairs (source, target) of two connected shapes: their extremities that ``p2p`` puts together.

    Each shape's extremities (:func:`extremities.extremities`: the local
    maxima of the average geodesic distance, a body's head top, hands and
    feet) are found from its own geometry; a first point map pairs them
    (:func:`extremities.paired_extremities`), and only pairs it agrees
    with are kept. With them as landmarks a second estimate pins the
    tips, which a map between bodies of different proportions lets slide.
    Measured in ``bench correspondence`` (docs/correspondence.md).
    """
    source_tips, radius = source.derive(("extremities",), lambda: extremities(source.graph))
    target_tips, _ = target.derive(("extremities",), lambda: extremities(target.graph))
    return paired_extremities(source.graph, source_tips, target_tips, p2p, radius)


def local_landmarks(source: Shape, target: Shape, pairs: np.ndarray, source_keep: np.ndarray, target_keep: np.ndarray) -> np.ndarray:
    """Landmark pairs as vertex indices of the main pieces; pairs on loose vertices or other pieces are an error."""
    if pairs.size == 0:
        return pairs
    result = []
    for side, shape, keep, column in (("source", source, source_keep, 0), ("target", target, target_keep, 1)):
        active = shape.mesh.active_of_input[pairs[:, column]]
        renumber = np.full(shape.vertex_count, -1, dtype=np.int64)
        renumber[keep] = np.arange(keep.size)
        local = np.where(active >= 0, renumber[np.maximum(active, 0)], -1)
        if np.any(local < 0):
            bad = int(pairs[np.flatnonzero(local < 0)[0], column])
            raise InputError(f"landmark {side} vertex {bad} is not on the mesh's largest connected piece")
        result.append(local)
    return np.stack(result, axis=1)


# --------------------------------------------------------------------------
# dispatch
# --------------------------------------------------------------------------

#: Auto picks spatial when the mean gap between the surfaces is below this share of √area
#: and the largest gap below ``AUTO_SPATIAL_MAX_GAP``.
AUTO_SPATIAL_MEAN_GAP = 0.01
AUTO_SPATIAL_MAX_GAP = 0.1
#: The same for surfaces brought together by :func:`common_placement` (unit area, centred, turned).
PLACED_MEAN_GAP = 0.003
PLACED_MAX_GAP = 0.05
#: ICP steps (similarity, on ``placement.GAP_SAMPLES`` target vertices) from such a placement, unless an
#: alignment is asked for.
PLACEMENT_ICP_STEPS = 5


def largest_surface(shape: Shape, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``points`` (per active vertex) of the largest piece, with that piece's faces and masses (:func:`main_component`)."""
    piece, keep = main_component(shape)
    return points[keep], piece.mesh.faces, shape.mass[keep]


def surfaces_overlap(source: Shape, target: Shape) -> tuple[bool, dict]:
    """Whether the two surfaces lie on each other in space, with the figures that decided.

    Measured on each mesh's largest piece (other pieces, such as eyes or a
    helper the other mesh lacks, do not decide), both ways (target vertices
    to the source surface and back), relative to √area of the larger
    piece: mean gap below ``AUTO_SPATIAL_MEAN_GAP`` and largest gap below
    ``AUTO_SPATIAL_MAX_GAP`` (:func:`placement.gap_figures`).
    """
    source_points, source_faces, source_mass = largest_surface(source, input_coordinates(source))
    target_points, target_faces, target_mass = largest_surface(target, input_coordinates(target))
    size = np.sqrt(max(source_mass.sum() * source.mesh.total_area, target_mass.sum() * target.mesh.total_area))
    figures = gap_figures(
        source_points, source_faces, source_mass, target_points, target_faces, target_mass, size, AUTO_SPATIAL_MAX_GAP
    )
    return overlapping(figures), figures


def overlapping(figures: dict, mean_gap: float = AUTO_SPATIAL_MEAN_GAP, max_gap: float = AUTO_SPATIAL_MAX_GAP) -> bool:
    """The automatic mode's test: mean gap below ``mean_gap``, largest gap below ``max_gap``."""
    return figures["mean_gap"] < mean_gap and figures["max_gap"] < max_gap


def placed_coordinates(shape: Shape, rotation: np.ndarray | None = None) -> np.ndarray:
    """Active vertices scaled so the largest piece has unit area, about its centroid
    (:func:`placement.centred`), rotated by ``rotation``."""
    _, keep = main_component(shape)
    on_piece = np.zeros(shape.vertex_count)
    on_piece[keep] = shape.mass[keep]
    points = centred(shape.mesh.vertices, on_piece) / np.sqrt(on_piece.sum())
    return points if rotation is None else points @ rotation.T


def common_placement(source: Shape, target: Shape) -> tuple[np.ndarray | None, dict]:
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
        return None, {"sampled_mean_gap": round(score, 5)}
    figures = gap_figures(
        source_points, source_faces, source_mass, target_points @ rotation.T, target_faces, target_mass, 1.0, PLACED_MAX_GAP,
        source_index=index,
    )
    return (rotation if overlapping(figures, PLACED_MEAN_GAP, PLACED_MAX_GAP) else None), figures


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
) -> MapEstimate:
    """The functional map for a transfer, by ``mode`` (see module docstring).

    ``landmarks``: (source, target) input vertex pairs for the intrinsic
    mode (in auto they make an intrinsic run use them); ``align``: ICP
    before the spatial mode; ``refine``: ZoomOut iterations after it.
    """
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
        return intrinsic_map(source, target, k_source, k_target, landmarks, options, progress)
    # auto
    if same_topology(source, target):
        estimate = map_from_p2p(source, target, np.arange(target.input_vertex_count), k_source, k_target, "identity")
        estimate.quality["auto"] = "same topology"
        return estimate
    overlap, figures = surfaces_overlap(source, target)
    if overlap:
        estimate = spatial_map(source, target, k_source, k_target, align, refine)
        estimate.quality["auto"] = {"reason": "surfaces overlap", **figures}
        return estimate
    rotation, placed = common_placement(source, target)
    if rotation is not None:
        estimate = spatial_map(source, target, k_source, k_target, align, refine, placement=rotation)
        estimate.quality["auto"] = {
            "reason": "surfaces overlap at unit area about their centroids", "rotation": rotation.astype(int).tolist(),
            **placed, "as_placed": figures,
        }
        return estimate
    estimate = intrinsic_map(source, target, k_source, k_target, landmarks, options, progress)
    estimate.quality["auto"] = {"reason": "surfaces apart", **figures, "placed": placed}
    return estimate
