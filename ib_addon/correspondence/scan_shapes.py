"""The intrinsic estimate on partial and noisy scans: each side prepared as the whole, smooth body it samples.

A scan of a body is often partial (a hole, a missing hand) and rough (scan
noise), where the rigged source is closed and smooth; both change the
Laplacian's spectrum and the descriptors of the whole body, not only
where the scan differs. :func:`prepared_intrinsic_map` estimates the map
between prepared copies: a noisy side smoothed (:mod:`.rough_surfaces`),
then a side with holes where the other has none
closed (:mod:`.hole_caps`). The copies keep every original vertex at its
index; the map is read back onto the shapes as given. Pairs that need
neither (both closed and clean, or both open and clean: garments) run
the intrinsic map as it is.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Callable

import numpy as np
import scipy.sparse as sp

from ..errors import InputError
from ..maps import functional_map_from_p2p
from ..shape import Shape
from .estimate import MapEstimate, ProgressCallback
from .hole_caps import caps_needed
from .intrinsic import intrinsic_map, triangle_pull_back
from .landmarks import validate_landmarks
from .options import IntrinsicOptions
from .rough_surfaces import smoothed_sides


@dataclass(frozen=True)
class ScanPreparation:
    """What :func:`prepared_intrinsic_map` did to each side: ``smoothed`` (``"source"``, ``"target"``, ``"both"``
    or None),
    and the boundary loops closed and cap vertices added on each side."""

    smoothed: str | None = None
    source_loops: int = 0
    source_cap_vertices: int = 0
    target_loops: int = 0
    target_cap_vertices: int = 0

    def as_dict(self) -> dict:
        figures = {"smoothed": self.smoothed} if self.smoothed else {}
        for side in ("source", "target"):
            if getattr(self, f"{side}_loops"):
                figures[f"{side}_loops_closed"] = getattr(self, f"{side}_loops")
                figures[f"{side}_cap_vertices"] = getattr(self, f"{side}_cap_vertices")
        return figures


def active_landmarks(source: Shape, target: Shape, landmarks) -> np.ndarray | None:
    """Landmark pairs of input vertices as pairs of active vertices (the prepared shapes' input vertices);
    None without landmarks. Checked first (:func:`.landmarks.validate_landmarks`); a landmark on a loose vertex
    is an :class:`InputError`, as in :func:`.landmarks.local_landmarks`."""
    if landmarks is None or not np.size(landmarks):
        return None
    pairs = validate_landmarks(landmarks, source.input_vertex_count, target.input_vertex_count)
    active = np.stack([source.mesh.active_of_input[pairs[:, 0]], target.mesh.active_of_input[pairs[:, 1]]], axis=1)
    for column, side in ((0, "source"), (1, "target")):
        loose = np.flatnonzero(active[:, column] < 0)
        if loose.size:
            raise InputError(f"landmark {side} vertex {int(pairs[loose[0], column])} is not on the mesh's largest "
                             "connected piece")
    return active


def prepared_intrinsic_map(
    source: Shape, target: Shape, k_source: int, k_target: int, landmarks: np.ndarray | None = None,
    options: IntrinsicOptions = IntrinsicOptions(), progress: ProgressCallback | None = None,
    estimator: Callable[..., MapEstimate] = intrinsic_map,
) -> MapEstimate:
    """``estimator`` (:func:`.intrinsic.intrinsic_map`, the one the package names) between the prepared sides
    (module docstring).

    With a side prepared, the map ``π'`` is estimated between the prepared
    copies, and the shapes' own map is ``π(t) = near(π'(t))`` for every
    original target vertex t, ``near`` sending a source cap vertex to the
    nearest original vertex; C is rebuilt from π, ``C = Φ_Nᵀ A_N Π Φ_M``, on
    the shapes' own spectra (and so the pull-back into the triangles).
    """
    smooth_source, smooth_target = smoothed_sides(source, target)
    prepared_source = source if smooth_source is None else smooth_source
    prepared_target = target if smooth_target is None else smooth_target
    source_capped, target_capped = caps_needed(prepared_source, prepared_target)
    if smooth_source is None and smooth_target is None and source_capped is None and target_capped is None:
        return estimator(source, target, k_source, k_target, landmarks, options, progress)
    if source_capped is not None:
        prepared_source = source_capped.shape
    if target_capped is not None:
        prepared_target = target_capped.shape
    pairs = active_landmarks(source, target, landmarks)
    estimate = estimator(prepared_source, prepared_target, k_source, k_target, pairs, options, progress)
    near = np.arange(source.vertex_count) if source_capped is None else source_capped.nearest_original
    p2p = near[estimate.point_map[: target.vertex_count]]
    phi_m, phi_n = source.spectrum(k_source).eigenvectors, target.spectrum(k_target).eigenvectors
    functional_map = functional_map_from_p2p(phi_n, target.mass, phi_m, p2p)
    pull_back = None
    if options.pull_back_in_triangles and estimate.pull_back is not None and getattr(estimate.quality.extrinsic, "refined", False):
        # found in the extrinsic refinement's product space: the original target rows, cap columns sent to originals
        to_original = sp.csr_matrix((np.ones(near.size), (np.arange(near.size), near)), shape=(near.size, source.vertex_count))
        pull_back = (estimate.pull_back[: target.vertex_count] @ to_original).tocsr()
    elif options.pull_back_in_triangles:
        pull_back = triangle_pull_back(source, target, p2p, k_source, k_target, functional_map)
    preparation = ScanPreparation(
        {(True, False): "source", (False, True): "target", (True, True): "both"}.get(
            (smooth_source is not None, smooth_target is not None)),
        0 if source_capped is None else source_capped.loops, 0 if source_capped is None else source_capped.cap_count,
        0 if target_capped is None else target_capped.loops, 0 if target_capped is None else target_capped.cap_count,
    )
    quality = replace(estimate.quality, scan=preparation)
    return MapEstimate(functional_map, estimate.mode, point_map=p2p, quality=quality, pull_back=pull_back)
