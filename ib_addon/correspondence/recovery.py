"""A failed intrinsic estimate restarted from the meshes' placement, the better of the two kept by their own figures.

The descriptor start (wave kernel signatures, :mod:`.descriptors_start`)
can fail as a whole between two bodies in very different poses (a sitting
body and a waving one): neither orientation candidate keeps orientation,
ZoomOut settles on a scattered map, and nothing downstream (automatic
landmarks, the reverse direction, the reflection repair) starts from
anything sound. The finished map says so by its own figures, which need no
ground truth (:func:`.quality.map_quality`): it keeps orientation on little
of the target and stretches its edges far (:func:`estimate_failed`).

Characters in one scene usually share the scene's up and forward axes
(:func:`.scene_axes.coordinate_frame` finds them on the source). Their
torsos and heads overlap once both are centred and scaled to the same
height, even when the limbs are posed differently. :func:`placement_start`
turns that overlap into a coarse point map (each target vertex's nearest
source vertex) and a small functional map, which the intrinsic estimate
refines as it refines its own candidates (ZoomOut, the reflection repair).
:func:`recovered_map` keeps whichever map its figures rank higher
(:func:`figures_rank`). A map whose figures are sound never gets here, so
it costs nothing where the estimate works.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Callable

import numpy as np
from scipy.spatial import cKDTree

from ..maps import functional_map_from_p2p
from ..shape import Shape
from .estimate import PointMapFigures, _present
from .scene_axes import coordinate_frame, weighted_centre

#: A finished map keeping orientation on less of the target's area than this has failed …
FAILED_ORIENTATION = 0.8
#: … and so has one whose median edge stretch ``|log(mapped / length)|`` exceeds this.
FAILED_STRETCH = 1.5
#: The source's extent along its up axis must exceed its forward extent by this factor for an up axis to exist
#: (a standing or sitting body; a round shape has none, and no height to scale by).
UP_ELONGATION = 1.1
#: Size of the placement's start (the first eigenfunctions only: the limbs may be posed differently).
PLACEMENT_START_SIZE = 20


@dataclass(frozen=True)
class RecoveryFigures:
    """What :func:`recovered_map` did: the ``start`` it tried, the figures of the failed map (``failed``) and of
    the restarted one (``restarted``), and whether the restarted map was ``kept``."""

    start: str
    failed: PointMapFigures
    restarted: PointMapFigures
    kept: bool

    def as_dict(self) -> dict:
        return _present(self)


def estimate_failed(figures: PointMapFigures) -> bool:
    """Whether a finished map failed as a whole: ``orientation < FAILED_ORIENTATION`` or ``stretch > FAILED_STRETCH``.

    Maps that work between two bodies (other subjects, other poses, remeshed,
    partial) keep orientation on 0.89–0.99 of the target with a stretch of
    0.002–0.73; the failed sitting → waving estimate keeps 0.64 with 3.98.
    """
    return figures.orientation < FAILED_ORIENTATION or figures.stretch > FAILED_STRETCH


def figures_rank(figures: PointMapFigures) -> tuple:
    """The order of two maps of one pair: sound before failed, then orientation (to 0.05), then less stretch."""
    return (not estimate_failed(figures), round(figures.orientation * 20), -figures.stretch)


def placed_points(points: np.ndarray, mass: np.ndarray, up: np.ndarray) -> np.ndarray:
    """``(x − c) / h``: the points centred on their mass centre c and divided by their height h along ``up``."""
    centred = points - weighted_centre(points, mass)
    height = np.ptp(centred @ up)
    return centred / height if height > 0 else centred


def placement_point_map(source: Shape, target: Shape) -> np.ndarray | None:
    """Each target vertex's nearest source vertex with both placed (:func:`placed_points`) along the source's up
    axis; None when the source's plane of symmetry is not near a coordinate plane (no shared axes to trust) or the
    source is not longer along up than forward by ``UP_ELONGATION`` (a round shape: no up axis, no height)."""
    frame = coordinate_frame(source.mesh.vertices, source.mass)
    if frame is None:
        return None
    up = frame[1]
    if np.ptp(source.mesh.vertices @ up) < UP_ELONGATION * np.ptp(source.mesh.vertices @ frame[2]):
        return None
    source_points = placed_points(source.mesh.vertices, source.mass, up)
    target_points = placed_points(target.mesh.vertices, target.mass, up)
    return cKDTree(source_points).query(target_points, k=1)[1]


def placement_start(source: Shape, target: Shape, size: int, k0: int) -> np.ndarray | None:
    """The placement's start: ``C₀ = Φ_Nᵀ A_N Π Φ_M`` (eq. 10) of :func:`placement_point_map`, over the first
    ``min(PLACEMENT_START_SIZE, k₀)`` eigenfunctions of each shape; None without shared axes."""
    p2p = placement_point_map(source, target)
    if p2p is None:
        return None
    k = min(PLACEMENT_START_SIZE, k0, size)
    phi_m, phi_n = source.spectrum(size).eigenvectors[:, :k], target.spectrum(size).eigenvectors[:, :k]
    return functional_map_from_p2p(phi_n, target.mass, phi_m, p2p)


#: ``estimate(starts)``: the intrinsic estimate (:func:`.intrinsic.intrinsic_active_map`) from the given starts.
Estimate = Callable[[list], tuple]


def recovered_map(source: Shape, target: Shape, size: int, k0: int, p2p: np.ndarray, quality, estimate: Estimate):
    """The estimate ``(p2p, quality)`` itself when its figures are sound (:func:`estimate_failed`), else the
    better by :func:`figures_rank` of it and ``estimate([("placement", placement_start(…))])``; the returned
    quality's ``recovery`` (:class:`RecoveryFigures`) says what was tried."""
    failed = PointMapFigures(quality.coverage, quality.orientation, quality.stretch)
    if not estimate_failed(failed):
        return p2p, quality
    start = placement_start(source, target, size, k0)
    if start is None:
        return p2p, quality
    p2p_new, quality_new = estimate([("placement", start)])
    restarted = PointMapFigures(quality_new.coverage, quality_new.orientation, quality_new.stretch)
    kept = figures_rank(restarted) > figures_rank(failed)
    record = RecoveryFigures("placement", failed, restarted, kept)
    if kept:
        return p2p_new, replace(quality_new, recovery=record)
    return p2p, replace(quality, recovery=record)
