"""The automatic map's choice and its reason, and the test for a target lying around part of the source.

A garment, an accessory, a body part or a partial scan lies on or around
part of the source: its distance to the source surface is small over
nearly all of its area, however far the rest of the source is from it
(a shirt is far from the body's head and legs). Such a target takes the
surface transfer (:mod:`ib_addon.surface_transfer`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .alignment import SurfacePoints
from .surface_transfer import SurfaceOptions, bounding_diagonal, closest_matches, input_points

#: A target lies around part of the source when at least this share of its area lies within the surface
#: transfer's distance threshold of the source surface …
AROUND_SHARE = 0.97


@dataclass(frozen=True)
class MapChoice:
    """Which map the automatic mode took, and why, in words and figures."""

    mode: str
    reason: str
    figures: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        return {"mode": self.mode, "reason": self.reason, **self.figures}

    @property
    def message(self) -> str:
        """``mode: reason``, for a report line."""
        return f"{self.mode}: {self.reason}"


@dataclass(frozen=True)
class AroundFigures:
    """How a target lies about the source surface (input units).

    ``share``: share of the target's area within ``threshold`` of the source surface; ``distance``: the
    distance within which that share lies (the area-weighted quantile of the distances at ``share``);
    ``threshold``: the surface transfer's distance threshold, ``diagonal`` the source's bounding-box diagonal.
    """

    share: float
    distance: float
    threshold: float
    diagonal: float
    size_ratio: float

    @property
    def lies_around(self) -> bool:
        return self.share >= AROUND_SHARE

    def as_dict(self) -> dict:
        return {
            "around_share": round(self.share, 4), "around_distance": round(self.distance, 6),
            "distance_threshold": round(self.threshold, 6), "source_diagonal": round(self.diagonal, 6),
            "size_ratio": round(self.size_ratio, 4),
        }

    def words(self, metres: bool = False) -> str:
        """``the target lies within D of the source on S % of its area``; D in cm when the units are metres."""
        if metres:
            distance = f"{100 * self.distance:.1f} cm"
        else:
            distance = f"{self.distance:.3g} ({100 * self.distance / max(self.diagonal, 1e-300):.1f} % of the source's size)"
        return f"the target lies within {distance} of the source on {100 * self.share:.0f} % of its area"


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
    masses; ``size_ratio = diag(N) / diag(M)``.
    """
    if hit is None:
        hit = closest_matches(source, target)
    diagonal = bounding_diagonal(input_points(source))
    threshold = options.distance * diagonal
    mass = target.mass
    share = float(mass @ (hit.distance <= threshold) / mass.sum())
    distance = weighted_quantile(hit.distance, mass, share) if share > 0 else float(hit.distance.min())
    ratio = bounding_diagonal(input_points(target)) / max(diagonal, 1e-300)
    return AroundFigures(share, distance, threshold, diagonal, ratio)
