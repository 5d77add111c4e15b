"""The surface transfer as a map estimate: the ``surface`` map mode and auto's test for it."""

from __future__ import annotations

import hashlib
import weakref

import numpy as np

from ..alignment import SurfacePoints
from ..errors import InputError
from ..map_choice import DOUBT_RATIO, AroundFigures, MapChoice, around_figures, covered_share
from ..maps import functional_map_from_matrix
from ..surface_transfer import (
    MIN_ACCEPTED_SHARE, SurfaceMatch, SurfaceOptions, bounding_diagonal, closest_matches, input_points, match_surfaces,
    source_index,
)
from .estimate import AutoChoice, MapEstimate, MapQuality

#: :func:`closest_on` kept per target shape and source geometry, for as long as the target lives.
_CLOSEST: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()
#: :func:`around_choice`'s figures per target shape, source geometry and options: the command line asks for
#: them before choosing whether to compute spectra, then the automatic mode asks again.
_AROUND: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def geometry_key(shape) -> str:
    """A digest of a shape's active vertices (input units) and faces."""
    digest = hashlib.blake2b(digest_size=12)
    digest.update(np.ascontiguousarray(input_points(shape)).tobytes())
    digest.update(np.ascontiguousarray(shape.mesh.faces).tobytes())
    return digest.hexdigest()


def closest_on(source, target) -> SurfacePoints:
    """The closest source points of the target's active vertices, kept with the target per source geometry."""
    kept = _CLOSEST.setdefault(target, {})
    key = geometry_key(source)
    if key not in kept:
        kept[key] = closest_matches(source, target)
    return kept[key]


#: Vertices of each side (evenly spread over the vertex order) that :func:`sampled_apart` measures.
APART_SAMPLES = 1000
#: About three standard errors of an area share measured on ``APART_SAMPLES`` vertices (at most 0.016 each).
APART_MARGIN = 0.05


def sampled_apart(source, target, options: SurfaceOptions) -> AroundFigures | None:
    """:class:`~ib_addon.map_choice.AroundFigures` measured on ``APART_SAMPLES`` vertices a side when they show the
    target can neither lie around the source nor look worn, else None (the whole figures decide).

    Both tests need ``uncovered ≥ DOUBT_RATIO · outside`` at least (lying around needs ``OUTSIDE_RATIO`` times,
    more); the sample rules that out when ``outside − m > (uncovered + m) / DOUBT_RATIO`` with the margin
    ``m = APART_MARGIN``: another pose, whose moved limbs are outside on one side and uncovered on the other
    alike. The closest points of every target vertex are then not needed (at 7K vertices a side, 0.3 s).
    """
    count = target.vertex_count
    if count <= 2 * APART_SAMPLES:
        return None
    rows = np.unique(np.linspace(0, count - 1, APART_SAMPLES).astype(np.int64))
    diagonal = bounding_diagonal(input_points(source))
    threshold = options.distance * diagonal
    distance = source_index(source).closest(input_points(target)[rows]).distance
    mass = target.mass[rows]
    share = float(mass @ (distance <= threshold) / mass.sum())
    if 1.0 - share - APART_MARGIN <= APART_MARGIN / DOUBT_RATIO:
        return None
    covered = covered_share(source, target, threshold, APART_SAMPLES)
    if 1.0 - share - APART_MARGIN <= (1.0 - covered + APART_MARGIN) / DOUBT_RATIO:
        return None
    ratio = bounding_diagonal(input_points(target)) / max(diagonal, 1e-300)
    return AroundFigures(share, float("nan"), threshold, diagonal, ratio, covered)


def around_choice(source, target, options: SurfaceOptions | None = None) -> tuple[MapChoice | None, AroundFigures]:
    """``MapChoice("surface", …)`` when the target lies around part of the source
    (:attr:`map_choice.AroundFigures.lies_around`), else None; and the figures that decided it
    (:func:`sampled_apart`'s when a sample tells the target lies apart)."""
    options = options or SurfaceOptions()
    kept = _AROUND.setdefault(target, {})
    key = (geometry_key(source), options)
    if key not in kept:
        kept[key] = sampled_apart(source, target, options) or around_figures(source, target, options, closest_on(source, target))
    figures = kept[key]
    if not figures.lies_around:
        return None, figures
    return MapChoice("surface", figures.words(), figures.as_dict()), figures


def surface_estimate(source, target, k_source: int, k_target: int, options: SurfaceOptions | None = None,
                     choice: MapChoice | None = None):
    """A :class:`~ib_addon.correspondence.MapEstimate` of mode ``surface``: the matches, their pull-back Π and,
    read only when asked for, ``C = Φ_Nᵀ A_N Π Φ_M``.

    Refused (InputError) when less than ``MIN_ACCEPTED_SHARE`` of the target's area is accepted: the target
    does not lie on the source as placed (other units, moved, or another body).
    """
    options = options or SurfaceOptions()
    match: SurfaceMatch = match_surfaces(source, target, options, closest_on(source, target))
    mass = target.mass
    share = float(mass @ match.accepted / mass.sum())
    if share < MIN_ACCEPTED_SHARE:
        figures = around_figures(source, target, options, match.hit)
        raise InputError(
            f"only {100 * share:.1f} % of the target's area lies within {options.distance:g} × the source's size "
            f"with agreeing normals (the target is {figures.size_ratio:.3g} × the source's size as placed): "
            "place the target on the source in the same units, or raise the surface distance threshold"
        )
    pull_back = match.pull_back(source.vertex_count)
    p2p = match.hit.nearest_corner(source.mesh.faces)
    quality = MapQuality(
        accepted_share=round(share, 4),
        mean_gap=round(float(mass @ match.hit.distance) / max(match.diagonal, 1e-300), 5),
        distance_threshold=round(options.distance * match.diagonal, 6),
        angle_threshold=options.angle,
        auto=None if choice is None else AutoChoice(choice.reason),
    )

    def functional_map():
        return functional_map_from_matrix(
            target.spectrum(k_target).eigenvectors, target.mass, source.spectrum(k_source).eigenvectors, pull_back
        )

    return MapEstimate(functional_map, "surface", quality=quality, pull_back=pull_back, point_map=p2p,
                       surface=match, choice=choice)
