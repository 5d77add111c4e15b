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
A first map whose parts they doubt has the automatic landmarks' tips paired
again on their side (:func:`tips_on_their_side`) before the second estimate
pins them: a map that swapped both arms pairs each hand with the other.

A right map is never doubted under shared axes (``tests/test_symmetry.py``:
walking, sitting, arms up, waving and arms folded across the chest, as
placed), so it is never swapped.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.sparse.csgraph import dijkstra

from ..maps import functional_map_from_p2p, nearest_neighbours, surface_patches
from ..shape import Shape
from ..zoomout import refine_at_size
from .estimate import MapEstimate
from .known import input_p2p
from .side_warnings import reflection_map
from .symmetry import LATERAL_SHARE, SideCheck, estimate_check, shape_sides, detached_regions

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


def crossed_pairs(check: SideCheck, pairs: np.ndarray) -> np.ndarray:
    """Which landmark pairs (source, target) join tips on opposite sides of the plane: both tips clear of it
    (beyond ``LATERAL_SHARE`` of the largest side value of each mesh) in the check's lateral coordinates, which
    are the limbs' roots' where a limb has one (a hand counts on its shoulder's side)."""
    source_side, target_side = check.source_lateral[pairs[:, 0]], check.target_lateral[pairs[:, 1]]
    source_clear = np.abs(source_side) > LATERAL_SHARE * np.abs(check.source_lateral).max()
    target_clear = np.abs(target_side) > LATERAL_SHARE * np.abs(check.target_lateral).max()
    return source_clear & target_clear & (np.sign(source_side) != np.sign(target_side))


def tips_on_their_side(source: Shape, target: Shape, pairs: np.ndarray, check: SideCheck) -> np.ndarray:
    """Automatic landmark pairs (source, target tips) with the crossed ones (:func:`crossed_pairs`) paired again
    on their own side, under the meshes' shared axes.

    The crossed pairs' source tips are handed out again among their target tips: each target tip t takes a
    source tip s on its own side of the plane, the assignment minimising
    ``Σ_t Σ_k |d_N(t, t_k) / √|N| − d_M(s, s_k) / √|M||`` over the pairs (s_k, t_k) that are not crossed
    (the anchors; d the edge-graph distance, |·| the area): twins, such as the two hands, are alike in their
    distances to the head and the feet, and the side tells them apart. Without anchors, two crossed pairs
    exchange their source tips. Unchanged when a crossed tip finds no partner on its side (the tips are not
    twins swapped: leaving one out sent random:8220 → random:8221 below ``MIN_AUTOMATIC_LANDMARKS``, onto a
    map mirrored as a whole), without shared axes, for a whole mirror image (the swap of
    :func:`swap_by_placement` is for that) or when nothing is crossed.
    """
    if not check.shared_axes or check.whole_mirrored or pairs.shape[0] == 0 or check.source_lateral is None:
        return pairs
    crossed = crossed_pairs(check, pairs)
    if not crossed.any():
        return pairs
    anchors, moved = pairs[~crossed], pairs[crossed]
    source_sides = np.sign(check.source_lateral[moved[:, 0]])
    target_sides = np.sign(check.target_lateral[moved[:, 1]])
    wrong_side = target_sides[:, None] != source_sides[None, :]
    if anchors.shape[0]:
        d_m = dijkstra(source.graph, directed=False, indices=moved[:, 0])[:, anchors[:, 0]] / np.sqrt(source.mass.sum())
        d_n = dijkstra(target.graph, directed=False, indices=moved[:, 1])[:, anchors[:, 1]] / np.sqrt(target.mass.sum())
        cost = np.abs(d_n[:, None, :] - d_m[None, :, :]).sum(axis=2)
    elif moved.shape[0] == 2:
        cost = np.zeros((2, 2))
    else:
        return pairs
    from scipy.optimize import linear_sum_assignment  # here: importing scipy.optimize is a tenth of the command line's start

    finite = ~wrong_side & np.isfinite(cost)
    rows, columns = linear_sum_assignment(np.where(finite, cost, 1e12))
    if rows.size < moved.shape[0] or not finite[rows, columns].all():
        return pairs
    repaired = np.stack([moved[columns, 0], moved[rows, 1]], axis=1)
    together = np.concatenate([anchors, repaired]).astype(np.int64)
    return together[np.argsort(together[:, 1], kind="stable")]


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
