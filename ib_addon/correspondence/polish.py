"""A final polish of the intrinsic point map: full-resolution rounds at a size above ZoomOut's.

Between bodies of other proportions nearly all the map's wrong vertices
lie within a centimetre of a part boundary: the boundaries are shifted,
no region is sent astray (docs/bodies.md, "Precision"). ZoomOut ends at
the transfer's size k; the spectral embedding of size k cannot place a
boundary finer than its shortest wavelength. This step runs a few more
rounds of ZoomOut's two steps on every vertex at a size K > k:

    C = Φ_Nᵀ A_N Π Φ_M        (K × K, the map of the point map Π)
    p2p(y) = argmin_x |Φ_N(y) − (Φ_M Cᵀ)(x)|   (with the landmarks' features)

(:func:`~ib_addon.zoomout.refine_at_size`), from the estimated point map,
landmarks fixed. It costs the K eigenpairs of both shapes (computed once,
the size-k spectra are their first k) and the rounds.

Beyond the paper, and off by default (``IntrinsicOptions.polish_size = 0``):
measured at K = 150 on six pairs of unseen bodies it moves the
strongest-part score by −0.005 to +0.008 (+0.003 on average without
landmarks, +0.001 with five) for 1.4–4.9 s more CPU at 13K vertices, and
by +0.006 for 0.8 s at 7K (docs/bodies.md, "Precision").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..maps import surface_patches
from ..shape import Shape
from ..zoomout import refine_at_size
from .estimate import _present
from .options import IntrinsicOptions
from .refinement import landmark_features, search_cells


@dataclass(frozen=True)
class PolishFigures:
    """What the polish did: the size K it ran at, its rounds, and the share of target vertices whose match moved."""

    size: int
    rounds: int
    moved_share: float

    def as_dict(self) -> dict:
        return _present(self)


def polish_size(source: Shape, target: Shape, size: int, options: IntrinsicOptions) -> int:
    """The size K of the polish: ``options.polish_size`` below both shapes' vertex counts, or 0 (no polish)
    when that is not above the size ``size`` the map was estimated at. (A negative size is refused by :class:`IntrinsicOptions`.)"""
    wanted = min(options.polish_size, source.vertex_count - 1, target.vertex_count - 1)
    return wanted if wanted > size else 0


def polish_point_map(
    source: Shape, target: Shape, p2p: np.ndarray, size: int, landmarks: np.ndarray, options: IntrinsicOptions
) -> tuple[np.ndarray, PolishFigures | None]:
    """The point map ``p2p`` (target → source, connected shapes) after ``options.refine_rounds`` rounds at
    :func:`polish_size` (module docstring); unchanged, with no figures, when there is no polish to run.

    ``landmarks`` are (source, target) pairs of the shapes' vertices: they stay fixed and their biharmonic
    distances join the embeddings (:func:`.refinement.landmark_features`) as in the rounds before.
    """
    big = polish_size(source, target, size, options)
    if not big:
        return p2p, None
    phi_m, phi_n = source.spectrum(big).eigenvectors, target.spectrum(big).eigenvectors
    fixed = (landmarks[:, 1], landmarks[:, 0]) if landmarks.size else None
    features = landmark_features(source, target, big, landmarks, options.landmark_feature_weight)
    polished, _, rounds = refine_at_size(
        p2p, phi_m, phi_n, target.mass, options.refine_rounds, fixed=fixed, features=features,
        patches=surface_patches(source), target_cells=search_cells(target),
    )
    moved = float(target.mass[polished != p2p].sum() / target.mass.sum())
    return polished, PolishFigures(int(big), int(rounds), round(moved, 4))
