"""Figures of a point map that need no ground truth, and the warnings a likely wrong map gets."""

from __future__ import annotations

import numpy as np

from ..mesh import median_edge_length
from ..shape import Shape
from .estimate import MapEstimate, PointMapFigures
from .orientation import orientation_score, shape_outward_faces, vertex_normals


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
        gap = estimate.quality.mean_gap
        if gap is None or gap <= SPATIAL_GAP_WARNING:
            return None
        return (
            f"the target lies on average {gap:.3g} × √(source area) from the source surface: "
            "the spatial map is likely wrong (try the intrinsic map, or an alignment)"
        )
    if estimate.point_map is None or estimate.mode == "identity":
        return None
    mapped = np.asarray(estimate.point_map, dtype=np.int64)
    if mapped.size == 0:
        return None
    reached = coverage(mapped, source.mass)
    possible = min(1.0, target.vertex_count / source.vertex_count)
    if reached < COLLAPSED_COVERAGE * possible:
        return (
            f"the {estimate.mode} map reaches only {100 * reached:.1f} % of the source surface: "
            "the transferred groups are likely wrong (try another map mode, or landmarks)"
        )
    torn = torn_share(source, target, mapped)
    if torn > TORN_WARNING:
        return (
            f"the {estimate.mode} map sends neighbouring vertices far apart on {100 * torn:.0f} % of the target's edges: "
            "it is torn, and the groups are likely wrong where it tears (check the point map, or add landmarks)"
        )
    return None


def map_quality(
    source: Shape, target: Shape, p2p: np.ndarray, oriented: tuple[np.ndarray, np.ndarray] | None = None
) -> PointMapFigures:
    """Figures of a point map over active vertices that need no ground truth.

    ``coverage``: share of source area reached (a map folding onto one half
    of a symmetric shape reaches about half); ``orientation``: share of the
    target area whose image keeps orientation (see
    :func:`orientation.orientation_score`); ``stretch``: median over target
    edges of ``|log(mapped length / length)|`` with both shapes at unit
    area (0 for an isometry, large for a scattered map).
    """
    source_faces, target_faces = oriented if oriented is not None else (
        shape_outward_faces(source), shape_outward_faces(target))
    xs, xt = source.mesh.vertices, target.mesh.vertices
    areas = 0.5 * np.linalg.norm(np.cross(xt[target_faces[:, 1]] - xt[target_faces[:, 0]], xt[target_faces[:, 2]] - xt[target_faces[:, 0]]), axis=1)
    edges = target.edges
    length = np.linalg.norm(xt[edges[:, 0]] - xt[edges[:, 1]], axis=1)
    mapped = np.linalg.norm(xs[p2p[edges[:, 0]]] - xs[p2p[edges[:, 1]]], axis=1)
    # an edge collapsed onto one source vertex counts as stretched by the source's edge length
    floor = np.median(length) * 1e-3
    stretch = np.abs(np.log(np.maximum(mapped, floor) / np.maximum(length, floor)))
    return PointMapFigures(
        coverage=round(coverage(p2p, source.mass), 4),
        orientation=round(orientation_score(xs, vertex_normals(xs, source_faces), target_faces, areas, p2p), 4),
        stretch=round(float(np.median(stretch)), 4),
    )
