"""Left and right decided by the placement: the automatic map swaps the sides itself where the shared axes doubt them.

Characters in one scene usually share the scene's up and forward axes.
When they do (:func:`.scene_axes.shared_turn`: the strong case of
:func:`.symmetry.check_sides`), a target vertex whose image lies clearly on
the other side of the source's plane of symmetry is on the wrong side, and
the placement, not the intrinsic estimate, can say which side is right.
:func:`swap_by_placement` then applies the one-step fix the warning offers
(the doubted parts' images sent through the source's reflection,
:func:`.side_warnings.reflection_map`; only parts torn from their
surroundings, :func:`.symmetry.detached_regions`), refines the result at full
resolution (:func:`~ib_addon.zoomout.refine_at_size`) and checks it again:
the swap is kept only when the check then doubts nothing. Otherwise (the
fallback: axes not shared; no part torn; or unsure: the swapped map is
still doubted) the map is left as estimated and the warning of
:func:`.side_warnings.side_report` stays.

Inside the estimate, a draft whose parts the shared axes doubt has them
matched again on their own side of the plane (:func:`rematched_sides`, used
by :func:`.drafts.side_mended_draft`): its functional map is right, and
the side restricts the nearest-neighbour search, with no reflection needed.

A right map is never doubted under shared axes (``tests/test_symmetry.py``:
walking, sitting, arms up, waving and arms folded across the chest, as
placed), so it is never swapped.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..maps import functional_map_from_p2p, nearest_neighbours, surface_patches
from ..shape import Shape
from ..zoomout import refine_at_size
from .estimate import MapEstimate
from .known import input_p2p
from .side_warnings import reflection_map
from .symmetry import SideCheck, estimate_check, shape_sides, detached_regions

#: Most full-resolution rounds after the swap (:func:`~ib_addon.zoomout.refine_at_size`).
SWAP_REFINE_ROUNDS = 4


@dataclass(frozen=True)
class SideDecision:
    """What :func:`swap_by_placement` did: ``swapped`` whether the swap was kept, ``whole`` a whole mirror image
    (else parts), ``doubted_share`` the share of the target's area the placement doubted before, and
    ``after_share`` after the swap (the swap is kept only at 0)."""

    swapped: bool
    whole: bool
    doubted_share: float
    after_share: float

    def as_dict(self) -> dict:
        return {"swapped": self.swapped, "whole": self.whole, "doubted_share": round(self.doubted_share, 4),
                "after_share": round(self.after_share, 4)}

    @property
    def note(self) -> str | None:
        """The report's sentence when the sides were swapped, else None."""
        if not self.swapped:
            return None
        what = "the whole map was mirrored" if self.whole else f"{100 * self.doubted_share:.0f} % of the target"
        return (f"left and right were swapped by the meshes' placement (their shared up and forward axes): {what}; "
                "run with --map intrinsic to keep the estimate as it was")


def swapped_sides(source: Shape, target: Shape, p2p: np.ndarray, rows: np.ndarray, size: int) -> np.ndarray:
    """``π'(t) = r(π(t))`` on the target vertices ``rows``, r the source's :func:`.side_warnings.reflection_map`, then
    rounds of ``C = Φ_Nᵀ A_N Π Φ_M``, ``π = NN(Φ_N, Φ_M Cᵀ)`` near the swapped map
    (:func:`~ib_addon.zoomout.refine_at_size` at ``size``), which mend the seams."""
    swapped = p2p.copy()
    swapped[rows] = reflection_map(source.mesh.vertices, source.mass)[swapped[rows]]
    phi_m, phi_n = source.spectrum(size).eigenvectors, target.spectrum(size).eigenvectors
    refined, _, _ = refine_at_size(swapped, phi_m, phi_n, target.mass, SWAP_REFINE_ROUNDS, patches=surface_patches(source))
    return refined


def rematched_sides(p2p: np.ndarray, check: SideCheck, regions: list[np.ndarray], source_rows: np.ndarray,
                    target_rows: np.ndarray) -> np.ndarray:
    """The map with each vertex t of ``regions`` (the check's torn ones, :func:`.symmetry.detached_regions`) matched
    again on its own side of the plane:
    ``π'(t) = argmin_{s : sign l_M(s) = sign l_N(t)} |e_N(t) − e_M(s)|``, with l the lateral coordinates of
    :func:`.symmetry.check_sides` (the source's frame) and e the rows of the two embeddings (``source_rows``
    e_M, ``target_rows`` e_N: a functional map's ``Φ_M Cᵀ`` and ``Φ_N``).

    For parts (a hand mapped onto the other hand) of a map that is right elsewhere: the functional map is
    right, and only the point map took the twin. Unlike :func:`swapped_sides` it needs no reflection of
    the source, so it serves a posed source, whose hands are not each other's mirror image in space.
    Returned unchanged for a whole mirror image, without regions, or without the check's lateral coordinates.
    """
    if check.whole_mirrored or not regions or check.source_lateral is None:
        return p2p
    rematched = p2p.copy()
    rows = np.concatenate(regions)
    target_side = np.sign(check.target_lateral[rows])
    for side in (-1.0, 1.0):
        queries = rows[target_side == side]
        candidates = np.flatnonzero(np.sign(check.source_lateral) == side)
        if queries.size and candidates.size:
            rematched[queries] = candidates[nearest_neighbours(source_rows[candidates], target_rows[queries])]
    return rematched


def swap_by_placement(source: Shape, target: Shape, estimate: MapEstimate, k_source: int, k_target: int) -> MapEstimate:
    """The intrinsic estimate with left and right swapped where the shared axes doubt them (module docstring).

    Returns ``estimate`` itself when nothing is in doubt or the axes are
    not shared; else with :attr:`MapQuality.sides_by_placement` set, and,
    when the swap is kept, a new point map, its C and (when the estimate
    had one) its pull-back into the source's triangles.
    """
    check = estimate_check(source, target, estimate)
    if check is None or not check.shared_axes or not check.suspect:
        return estimate
    if check.whole_mirrored:
        rows = check.suspect_vertices(target.vertex_count)
    else:  # only parts cut from their surroundings: a limb crossing the plane is left as it is, and warned of
        torn = detached_regions(check, estimate.point_map, source.mesh.vertices, target.mesh.faces)
        if not torn:
            estimate.quality = replace(estimate.quality, sides_by_placement=SideDecision(
                False, False, check.mirrored_share, check.mirrored_share))
            return estimate
        rows = np.concatenate(torn)
    size = min(k_source, k_target)
    p2p = swapped_sides(source, target, estimate.point_map, rows, size)
    after = shape_sides(source, target, p2p)
    kept = after.shared_axes and not after.suspect
    decision = SideDecision(kept, check.whole_mirrored, check.mirrored_share, after.mirrored_share)
    if not kept:
        estimate.quality = replace(estimate.quality, sides_by_placement=decision)
        return estimate
    phi_m, phi_n = source.spectrum(k_source).eigenvectors, target.spectrum(k_target).eigenvectors
    functional_map = functional_map_from_p2p(phi_n, target.mass, phi_m, p2p)
    pull_back = None
    if estimate.pull_back is not None:
        from .intrinsic import triangle_pull_back

        pull_back = triangle_pull_back(source, target, p2p, k_source, k_target, functional_map)
    return MapEstimate(
        functional_map, estimate.mode, p2p=input_p2p(source, target, p2p), point_map=p2p, pull_back=pull_back,
        quality=replace(estimate.quality, sides_by_placement=decision), choice=estimate.choice,
    )
