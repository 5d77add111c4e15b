"""Parts mapped as their mirror image: the source's own reflection, the regions it repairs.

A map between nearly symmetric shapes can send a part (a head, a foot) onto
its mirror image. :func:`repair_reflections` finds such regions from the
orientation field (:mod:`.orientation`) and the map's tears, and sends
their images through the source's intrinsic reflection (:func:`self_symmetry`).
"""

from __future__ import annotations

import weakref

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from ..maps import nearest_on_surface, surface_patches
from ..shape import Shape
from ..zoomout import refine_at_size, zoomout
from .descriptors_start import intrinsic_candidates
from .estimate import ProgressCallback
from .options import IntrinsicOptions
from .orientation import orientation_field, vertex_normals
from .quality import map_quality
from .refinement import search_cells, zoomout_samples
from .scene_axes import mirror_neighbours
from .target_regions import flagged_regions, nearest_gap, region_ring


def self_symmetry(shape: Shape, size: int, options: IntrinsicOptions, faces: np.ndarray) -> np.ndarray:
    """The shape's intrinsic reflection as a point map onto itself (active vertices).

    The orientation-reversing descriptor map C₀ from the shape to itself,
    its point map ``NN(Φ, Φ C₀ᵀ)`` at the initial size, then ZoomOut to
    ``size`` with each step's point map found by descent along the edges
    from the step before (:func:`~ib_addon.zoomout.zoomout` with patches and
    a start), and one point map at full resolution searched about the last:
    on a left-right symmetric body it sends each point to its mirror image
    (on girl_thin of ``bench bodies`` at rest, 13K vertices, the images lie
    0.0009 of √area on average from the mirror points' nearest vertices,
    against 0.0015 when each step searched among the samples, in about
    three quarters of the time, the descriptor map included).
    Rounds of full-resolution refinement (as for the map itself) left the
    reflection as it was (on the bundled body, every vertex within 0.02 of
    its mirror image either way) at the cost of four more searches.
    """
    none = np.zeros((0, 2), dtype=np.int64)
    _, (_, reversing) = intrinsic_candidates(shape, shape, size, none, options, faces, faces)
    phi = shape.spectrum(size).eigenvectors
    rows = zoomout_samples(shape, options.zoomout_samples, options.seed, none[:, 0])
    candidates = zoomout_samples(shape, options.zoomout_candidates, options.seed + 1, none[:, 0])
    weights = np.ones(rows.size) if rows.size < shape.vertex_count else shape.mass
    patches = surface_patches(shape)
    k0 = reversing.shape[0]
    start = nearest_on_surface(phi[:, :k0] @ reversing.T, phi[:, :k0], patches, seeds=candidates,
                               query_cells=search_cells(shape))
    refined, last = zoomout(reversing, phi, phi, size, options.zoomout_step, rows, weights, None, candidates,
                            None, patches, start[rows])
    if rows.size == shape.vertex_count:
        start = last
    return nearest_on_surface(phi @ refined.T, phi, patches, start=start)


#: A shape's mirror image across its plane of symmetry stands for its intrinsic reflection when the mirrored
#: vertices lie on average within this many median edge lengths of a vertex (a body placed symmetric, as at rest).
PLACED_SYMMETRY_EDGES = 1.0


def placed_reflection(shape: Shape) -> np.ndarray | None:
    """The shape's reflection as placed, when it is symmetric as placed: each vertex's nearest vertex to its
    mirror point ``x − 2 ((x − c)·n) n`` across the plane of symmetry (:func:`.scene_axes.symmetry_normal`, through
    the centroid c), if the mean distance of the mirror points to those vertices is at most
    ``PLACED_SYMMETRY_EDGES`` median edge lengths; else None (a posed body, whose limbs are not each other's
    mirror image in space). A KD-tree query instead of :func:`self_symmetry`'s estimate: on the 7K body of
    ``bench bodies``, 2.6 s of CPU less."""
    points = shape.mesh.vertices
    distance, nearest = mirror_neighbours(points, shape.mass)
    edges = shape.edges
    edge = float(np.median(np.linalg.norm(points[edges[:, 0]] - points[edges[:, 1]], axis=1)))
    return nearest if distance.mean() <= PLACED_SYMMETRY_EDGES * edge else None


#: Most full-resolution rounds after a repair (fewer when ``IntrinsicOptions.refine_rounds`` says so): the
#: repaired regions sit among matches already refined, so two rounds settle them; four measured the same on the
#: 41 pairs of ``bench bodies --per-family 10`` and ``--families folded`` (docs/measurements.md).
REPAIR_ROUNDS = 2

#: :func:`source_reflection` kept per shape.
_REFLECTIONS: "weakref.WeakKeyDictionary[Shape, dict]" = weakref.WeakKeyDictionary()


def source_reflection(shape: Shape, size: int, options: IntrinsicOptions, faces: np.ndarray) -> np.ndarray:
    """The shape's reflection onto itself: :func:`placed_reflection` when the shape is symmetric as placed, else
    :func:`self_symmetry`; kept per shape, size and options for as long as the shape lives."""
    kept = _REFLECTIONS.setdefault(shape, {})
    if (size, options) not in kept:
        placed = placed_reflection(shape)
        kept[size, options] = placed if placed is not None else self_symmetry(shape, size, options, faces)
    return kept[size, options]


def mirrored_regions(field: np.ndarray, target: Shape, threshold: float, min_area: float) -> list[np.ndarray]:
    """Connected regions of target vertices where ``field < -threshold``, each covering at least ``min_area``
    (:func:`.target_regions.flagged_regions`)."""
    return flagged_regions(field < -threshold, target.mesh.faces, target.mass, min_area)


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
    ring = region_ring(region, target.mesh.faces, target.vertex_count)
    if ring.size == 0:
        return False
    anchors = positions[p2p[ring]]
    return nearest_gap(positions[mirror[p2p[region]]], anchors) < 0.5 * nearest_gap(positions[p2p[region]], anchors)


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
    resolution (at most ``REPAIR_ROUNDS`` rounds). A pass is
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
    score = map_quality(source, target, p2p, oriented).orientation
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
            candidate, phi_m, phi_n, target.mass, min(options.refine_rounds, REPAIR_ROUNDS), fixed=fixed, features=features,
            patches=surface_patches(source), target_cells=search_cells(target),
        )
        candidate_score = map_quality(source, target, candidate, oriented).orientation
        if candidate_score <= score:
            break
        p2p, score, kept = candidate, candidate_score, kept + 1
    return p2p, kept
