"""The automatic map's choice and its reason, and the test for a target lying around part of the source.

A garment, an accessory, a body part or a partial scan lies on or around
part of the source: its distance to the source surface is small over
nearly all of its area, however far the rest of the source is from it
(a shirt is far from the body's head and legs). Such a target takes the
surface transfer (:mod:`ib_addon.surface_transfer`).

Two shares within the surface transfer's distance threshold t tell it
apart from another pose or another character: the target's area *outside*
t of the source, and the source's area the target leaves *uncovered*
(farther than t from it). A garment leaves much of the source uncovered
and little of itself outside; a posed body has its moved limbs outside on
both sides alike (the arm that moved is outside on the target, and where it
was is uncovered on the source); another character at rest covers all of
the source. A smaller body standing inside the source (a child in an
adult's place) is near the source almost everywhere and leaves its limbs
uncovered, as a garment would, but it does not follow the source's
surface: its head lies in the source's chest, its arms across the
source's. So a third share tells it apart: how much of the target's area
is near *and* faces the way the source does there (``facing``, what the
surface transfer would accept). The test
(:attr:`AroundFigures.lies_around`): ``uncovered ≥ UNCOVERED_SHARE``,
``uncovered ≥ OUTSIDE_RATIO · outside`` and ``facing ≥ FACING_SHARE``.
The thresholds lie in the middle of the gaps measured by
``python -m bench map_choice`` (docs/rigging.md).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .alignment import SurfacePoints
from .surface_transfer import (
    SurfaceOptions, bounding_diagonal, closest_matches, input_points, normal_agreement, source_index,
)

#: A target lies around part of the source when it leaves at least this share of the source's area uncovered …
UNCOVERED_SHARE = 0.025
#: … and at least this many times the share of its own area that lies outside the threshold.
OUTSIDE_RATIO = 10.0
#: … and when at least this share of its area lies near the source and faces as the source does there. Garments,
#: parts and scans measure at least 0.45 (a scan with noise; loose garments 0.52 and more), children and a short
#: man standing inside the bundled body, in seven poses, at most 0.30 (``python -m bench map_choice``): 0.37 is
#: the geometric middle.
FACING_SHARE = 0.37
#: A target that auto takes for another body, but that leaves at least ``UNCOVERED_SHARE`` of the source
#: uncovered and this many times the share of its own area outside, is in doubt: it may be a loose garment.
#: Bodies measure at most 4.6 (a thin girl at rest; posed bodies at most 1.9, a posed body with a hole in the
#: back 3.05), garments at least 19.9 (``python -m bench map_choice``, ``bench bodies``' pairs).
DOUBT_RATIO = 6.5
#: Source vertices (evenly spread over the vertex order) on which the source's covered share is measured.
COVER_SAMPLES = 4000


@dataclass(frozen=True)
class MapChoice:
    """Which map the automatic mode took, and why, in words and figures."""

    mode: str
    reason: str
    figures: dict = field(default_factory=dict)
    #: Why the choice may be wrong, in words (a warning of the report), or "".
    doubt: str = ""

    def as_dict(self) -> dict:
        doubt = {"doubt": self.doubt} if self.doubt else {}
        return {"mode": self.mode, "reason": self.reason, **self.figures, **doubt}

    @property
    def message(self) -> str:
        """``mode: reason``, for a report line."""
        return f"{self.mode}: {self.reason}"


@dataclass(frozen=True)
class AroundFigures:
    """How a target lies about the source surface (input units).

    ``share``: share of the target's area within ``threshold`` of the source surface; ``distance``: the
    distance within which that share lies (the area-weighted quantile of the distances at ``share``);
    ``threshold``: the surface transfer's distance threshold, ``diagonal`` the source's bounding-box diagonal;
    ``covered``: the share of the source's area within ``threshold`` of the target surface (the other way);
    ``facing``: the share of the target's area within ``threshold`` whose normal also agrees with the
    source's at the closest point (within the surface transfer's angle): what the surface transfer would
    accept (:func:`~ib_addon.surface_transfer.normal_agreement`).
    """

    share: float
    distance: float
    threshold: float
    diagonal: float
    size_ratio: float
    covered: float = float("nan")
    facing: float = float("nan")

    @property
    def outside(self) -> float:
        """Share of the target's area farther than the threshold from the source: ``1 - share``
        (rounding below 1e-12 taken as 0)."""
        outside = 1.0 - self.share
        return outside if outside > 1e-12 else 0.0

    @property
    def uncovered(self) -> float:
        """Share of the source's area farther than the threshold from the target: ``1 - covered``
        (rounding below 1e-12 taken as 0)."""
        uncovered = 1.0 - self.covered
        return uncovered if uncovered > 1e-12 else 0.0

    @property
    def lies_around(self) -> bool:
        """``uncovered ≥ UNCOVERED_SHARE``, ``uncovered ≥ OUTSIDE_RATIO · outside`` and ``facing ≥ FACING_SHARE``
        (module docstring)."""
        return (self.uncovered >= UNCOVERED_SHARE and self.uncovered >= OUTSIDE_RATIO * self.outside
                and self.facing >= FACING_SHARE)

    @property
    def looks_worn(self) -> bool:
        """Not :attr:`lies_around`, yet ``uncovered ≥ UNCOVERED_SHARE``, ``uncovered ≥ DOUBT_RATIO · outside``
        and ``facing ≥ FACING_SHARE``: a target between a posed body and a garment, such as a garment looser
        than the distance threshold (a body standing inside the source does not face as it does)."""
        return (not self.lies_around and self.uncovered >= UNCOVERED_SHARE
                and self.uncovered >= DOUBT_RATIO * self.outside and self.facing >= FACING_SHARE)

    def worn_doubt(self) -> str:
        """The warning for a target that :attr:`looks_worn` but was taken for another body."""
        return (f"the target was taken for another body, but it leaves {100 * self.uncovered:.0f} % of the source "
                f"uncovered with only {100 * self.outside:.0f} % of its own area farther than "
                f"{self.threshold:.3g} from it, as a loose garment would: if it is worn on the source, take the "
                "surface map (--map surface with a larger --surface-distance; in Blender Map → Surface Transfer)")

    def as_dict(self) -> dict:
        return {
            "around_share": round(self.share, 4), "around_distance": round(self.distance, 6),
            "distance_threshold": round(self.threshold, 6), "source_diagonal": round(self.diagonal, 6),
            "size_ratio": round(self.size_ratio, 4), "covered_share": round(self.covered, 4),
            "facing_share": round(self.facing, 4),
        }

    def words(self, metres: bool = False) -> str:
        """``the target lies within D of the source on S % of its area and covers C % of the source``; D in cm
        when the units are metres."""
        if metres:
            distance = f"{100 * self.distance:.1f} cm"
        else:
            distance = f"{self.distance:.3g} ({100 * self.distance / max(self.diagonal, 1e-300):.1f} % of the source's size)"
        return (f"the target lies within {distance} of the source on {100 * self.share:.0f} % of its area "
                f"and covers {100 * self.covered:.0f} % of the source")


def weighted_quantile(values: np.ndarray, weights: np.ndarray, share: float) -> float:
    """The smallest value v with ``Σ_{x ≤ v} w / Σ w ≥ share``."""
    order = np.argsort(values)
    cumulative = np.cumsum(weights[order])
    total = cumulative[-1] if cumulative.size else 0.0
    if total <= 0:
        return float(values.max()) if values.size else 0.0
    return float(values[order][min(np.searchsorted(cumulative, share * total - 1e-15), values.size - 1)])


def around_figures(source, target, options: SurfaceOptions = SurfaceOptions(), hit: SurfacePoints | None = None) -> AroundFigures:
    """:class:`AroundFigures` of the target's active vertices (``hit``: their closest source points, if known).

    ``share = Σ_{y: d(y) ≤ t} A_y / Σ_y A_y`` with ``t = options.distance · diag(M)`` and A the target's
    masses; ``size_ratio = diag(N) / diag(M)``; ``covered`` the same share the other way
    (:func:`covered_share`).
    """
    if hit is None:
        hit = closest_matches(source, target)
    diagonal = bounding_diagonal(input_points(source))
    threshold = options.distance * diagonal
    mass = target.mass
    share = float(mass @ (hit.distance <= threshold) / mass.sum())
    distance = weighted_quantile(hit.distance, mass, share) if share > 0 else float(hit.distance.min())
    ratio = bounding_diagonal(input_points(target)) / max(diagonal, 1e-300)
    facing = facing_share(source, target, hit, threshold, options)
    return AroundFigures(share, distance, threshold, diagonal, ratio, covered_share(source, target, threshold), facing)


def facing_share(source, target, hit: SurfacePoints, threshold: float, options: SurfaceOptions) -> float:
    """``Σ_{y: d(y) ≤ t, cos θ(y) ≥ cos α} A_y / Σ_y A_y``: the target's area within t of the source whose
    normal makes at most the surface transfer's angle α with the source's at the closest point
    (:func:`~ib_addon.surface_transfer.normal_agreement`, a piece wound the other way turned back).

    A garment follows the body it is worn on, so nearly all of it faces the way the body does there; a
    smaller body standing inside the source is near it too, but its head lies in the source's chest and
    its limbs across the source's: little of it faces alike.
    """
    near = hit.distance <= threshold
    cosine = normal_agreement(source, target, hit, near, options.flipped_normals)
    alike = near & (cosine >= np.cos(np.radians(options.angle)))
    mass = target.mass
    return float(mass @ alike / max(float(mass.sum()), 1e-300))


def covered_share(source, target, threshold: float, samples: int = COVER_SAMPLES) -> float:
    """``Σ_{x: d(x, N) ≤ t} A_x / Σ_x A_x`` over up to ``samples`` source vertices x (evenly spread over the
    vertex order), d the distance to the target surface: how much of the source the target covers."""
    rows = np.unique(np.linspace(0, source.vertex_count - 1, min(samples, source.vertex_count)).astype(np.int64))
    distance = source_index(target).closest(input_points(source)[rows]).distance  # the target's index, kept
    mass = source.mass[rows]
    return float(mass @ (distance <= threshold) / max(float(mass.sum()), 1e-300))
