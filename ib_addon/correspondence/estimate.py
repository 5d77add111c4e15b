"""What a map estimate hands on: the functional map C, its point map, and typed figures of its quality.

The records here are what the rest of the add-on reads (the transfer, the
command line, the Blender operators); the report's JSON form is built from
them at the edge (:meth:`MapQuality.as_dict`).
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Callable

import numpy as np
import scipy.sparse as sp

from .directions import DirectionChoice

#: ``progress(stage, fraction)`` within the map estimation.
ProgressCallback = Callable[[str, float], None]


def _report_value(value):
    """A record's value in the report: records by their ``as_dict``, dicts of records entry by entry."""
    if hasattr(value, "as_dict"):
        return value.as_dict()
    if isinstance(value, dict):
        return {key: _report_value(item) for key, item in value.items()}
    if isinstance(value, tuple):
        return list(value)
    return value


def _present(record) -> dict:
    """The record's fields that are set (not None), in declaration order, in their report form."""
    return {f.name: _report_value(getattr(record, f.name)) for f in fields(record) if getattr(record, f.name) is not None}


@dataclass(frozen=True)
class PointMapFigures:
    """Figures of a point map that need no ground truth (:func:`.quality.map_quality`).

    ``coverage``: share of the source area reached; ``orientation``: share
    of the target area whose image keeps orientation; ``stretch``: median
    over target edges of ``|log(mapped length / length)|`` at unit area.
    """

    coverage: float
    orientation: float
    stretch: float

    def as_dict(self) -> dict:
        return _present(self)


@dataclass(frozen=True)
class GapFigures:
    """How far two surfaces lie apart, relative to √area (:func:`.placement.gap_figures`).

    ``rows_measured`` is set when a first subset already decided;
    ``sampled_mean_gap`` alone when the best axis rotation's sampled score
    ruled a common placement out before any full check.
    """

    mean_gap: float | None = None
    max_gap: float | None = None
    rows_measured: int | None = None
    sampled_mean_gap: float | None = None

    def as_dict(self) -> dict:
        return _present(self)


@dataclass(frozen=True)
class AlignmentFigures:
    """The ICP that moved the target before the spatial map: its kind, scale and residual (relative to √area)."""

    type: str
    scale: float
    residual: float

    def as_dict(self) -> dict:
        return _present(self)


@dataclass(frozen=True)
class AutoChoice:
    """Why the automatic mode chose its method, with the figures that decided.

    ``gaps``: the surfaces as placed (or, for ``rotation``, at the common
    placement); ``as_placed`` and ``placed``: the other placement's figures
    when both were measured.
    """

    reason: str
    gaps: GapFigures | None = None
    rotation: tuple | None = None
    as_placed: GapFigures | None = None
    placed: GapFigures | None = None

    def as_dict(self) -> dict | str:
        if self.gaps is None and self.rotation is None and self.as_placed is None and self.placed is None:
            return self.reason
        result: dict = {"reason": self.reason}
        if self.rotation is not None:
            result["rotation"] = [list(row) for row in self.rotation]
        if self.gaps is not None:
            result.update(self.gaps.as_dict())
        if self.as_placed is not None:
            result["as_placed"] = self.as_placed.as_dict()
        if self.placed is not None:
            result["placed"] = self.placed.as_dict()
        return result


@dataclass(frozen=True)
class ProxyFigures:
    """The proxies a large pair was estimated on: their vertex counts and the quality of their own map."""

    vertices: tuple[int, int]
    estimate: "MapQuality"

    def as_dict(self) -> dict:
        return {"vertices": list(self.vertices), **self.estimate.as_dict()}


@dataclass(frozen=True)
class MapQuality:
    """Figures describing a map estimate; each is None where the method that ran does not measure it.

    Spatial maps: ``mean_gap``, ``max_gap`` (relative to √area),
    ``alignment``, ``zoomout_rounds`` (with refinement). Every estimated
    point map: ``coverage``, ``orientation``, ``stretch``
    (:class:`PointMapFigures`). Intrinsic maps: the orientation candidate
    kept and both candidates' figures, the refinement rounds, the
    reflections repaired, the landmarks given and found
    (``automatic_landmarks``), the direction kept, the proxies, and the
    size ZoomOut ended at. Surface transfers: the ``accepted_share`` of the
    target's area, the ``distance_threshold`` (input units) and the
    ``angle_threshold`` (degrees). ``sides_swapped``: the share of the
    target's area whose left and right were swapped on request
    (:func:`.side_warnings.swapped_estimate`). ``second_estimate``: how the automatic landmarks' second estimate ran
    (``"pinned tips"``, :mod:`.pinned_tips`, or ``"full"``). ``sides_by_placement``: left and right swapped by
    the automatic mode itself where the meshes' shared axes doubted them (:class:`.placed_sides.SideDecision`).
    ``scan``: a partial or rough side prepared before the intrinsic estimate (smoothed, its holes closed:
    :class:`.scan_shapes.ScanPreparation`). ``auto``: why the automatic mode chose. ``polish``: the final rounds
    at a larger size, when asked (:class:`.polish.PolishFigures`). ``recovery``: a failed estimate restarted
    from the placement (:class:`.recovery.RecoveryFigures`). ``draft_proxy``: the vertex counts of the proxies
    the automatic landmarks' draft ran on (:mod:`.draft_proxy`), when it did. ``draft_sides_rematched``: the
    share of the target's area that draft matched again on its own side of the plane, where the meshes' shared
    axes doubted it (:func:`.drafts.side_mended_draft`). ``extrinsic``: the extrinsic
    refinement of the final map, when asked (:class:`.extrinsic_refinement.ExtrinsicFigures`).
    """

    mean_gap: float | None = None
    max_gap: float | None = None
    coverage: float | None = None
    orientation: float | None = None
    stretch: float | None = None
    zoomout_rounds: int | None = None
    alignment: AlignmentFigures | None = None
    orientation_candidate: str | None = None
    refine_rounds: int | None = None
    reflections_repaired: int | None = None
    candidates: dict[str, PointMapFigures] | None = None
    automatic_landmarks: int | None = None
    proxy: ProxyFigures | None = None
    direction: DirectionChoice | None = None
    landmarks: int | None = None
    zoomout_size: int | None = None
    accepted_share: float | None = None
    distance_threshold: float | None = None
    angle_threshold: float | None = None
    sides_swapped: float | None = None
    second_estimate: str | None = None
    sides_by_placement: object | None = None
    scan: object | None = None
    auto: AutoChoice | None = None
    polish: object | None = None
    recovery: object | None = None
    draft_proxy: tuple[int, int] | None = None
    draft_sides_rematched: float | None = None
    extrinsic: object | None = None

    @classmethod
    def of(cls, figures: PointMapFigures, **others) -> "MapQuality":
        """A quality record from a point map's figures and any others."""
        return cls(coverage=figures.coverage, orientation=figures.orientation, stretch=figures.stretch, **others)

    @property
    def reversed(self) -> bool:
        """Whether the map is the inverse of the one estimated from the target to the source."""
        return self.direction is not None and self.direction.chosen == "reverse"

    @property
    def found_landmarks(self) -> int:
        """Automatic landmark pairs the estimate used (0 when none were looked for)."""
        return self.automatic_landmarks or 0

    def as_dict(self) -> dict:
        """The report's form: the figures that are set, as plain JSON values."""
        return _present(self)


@dataclass
class MapEstimate:
    """A functional map C (k_N × k_M) and how it was obtained.

    ``point_map`` is the point map in the map's own index space, when one
    is known: each active target vertex's active source vertex. ``p2p``
    is the same map over *input* vertices (each target input vertex's
    source input vertex, -1 for a loose one), converted once where the
    estimate leaves the map layer (:func:`~ib_addon.correspondence.estimate_map`).
    ``mode`` is the method that ran and ``quality`` figures describing it.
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
    quality: MapQuality = MapQuality()
    pull_back: sp.csr_matrix | None = None
    point_map: np.ndarray | None = None
    #: the surface transfer's matches (mode ``surface``, :class:`~ib_addon.surface_transfer.SurfaceMatch`)
    surface: object | None = None
    #: the automatic mode's choice in words (:class:`~ib_addon.map_choice.MapChoice`), None when a mode was asked for
    choice: object | None = None

    @property
    def functional_map(self) -> np.ndarray:
        """C (k_N × k_M), built on first use when it was given as a function."""
        if callable(self.map_or_builder):
            self.map_or_builder = np.asarray(self.map_or_builder())
        return self.map_or_builder
