"""What the side check tells the user, and the swap they may ask for: the warning naming the groups in doubt,
the report's figures, and ``--swap-sides`` (Blender: *Map → Swap Sides*).

The check itself is :mod:`.symmetry`; the automatic mode's own swap is :mod:`.placed_sides`.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .known import input_p2p, map_from_p2p
from .scene_axes import mirror_neighbours
from .symmetry import SideCheck, estimate_check


def involved_groups(names: list[str], weights: np.ndarray, vertices: np.ndarray, count: int = 6) -> list[str]:
    """The groups with the most weight on ``vertices`` (target input rows of ``weights``), at most ``count``."""
    if vertices.size == 0 or not names:
        return []
    totals = weights[vertices].sum(axis=0)
    order = [j for j in np.argsort(-totals) if totals[j] > 0.05 * totals.max()]
    return [names[j] for j in order[:count]]


def side_warning(check: SideCheck, group_names: list[str]) -> str | None:
    """The warning of a suspect check, naming the groups involved, else None."""
    if not check.suspect:
        return None
    parts = ", ".join(group_names) if group_names else "the whole target"
    if check.whole_mirrored:
        where = "the whole map looks mirrored (left and right swapped) against the meshes' placement"
    else:
        where = (f"left and right look swapped against the meshes' placement on {100 * check.mirrored_share:.0f} % of "
                 "the target")
    return (f"{where}: {parts}. Check these groups; to fix it in one step run again with the sides swapped "
            "(--swap-sides; in Blender, Map > Swap Sides), or give landmarks (head, hands, feet)")


def reflection_map(points: np.ndarray, mass: np.ndarray) -> np.ndarray:
    """Each vertex's mirror image across the plane of symmetry: the vertex nearest ``x − 2 ((x − c)·n) n``
    (:func:`.scene_axes.mirror_neighbours`)."""
    return mirror_neighbours(points, mass)[1]


def swapped_estimate(source, target, estimate, k_source: int, k_target: int):
    """The estimate with left and right swapped where :func:`estimate_check` doubts them (everywhere for a
    whole mirror image, else its regions): ``π'(t) = r(π(t))`` with r the source's :func:`reflection_map`,
    C rebuilt from π'. Returned unchanged (with ``sides_swapped: 0``) when nothing is in doubt."""
    check = estimate_check(source, target, estimate)
    if check is None or not check.suspect:
        estimate.quality = replace(estimate.quality, sides_swapped=0.0)
        return estimate
    p2p = estimate.point_map.copy()
    rows = check.suspect_vertices(target.vertex_count)
    p2p[rows] = reflection_map(source.mesh.vertices, source.mass)[p2p[rows]]
    swapped = map_from_p2p(source, target, input_p2p(source, target, p2p), k_source, k_target, "intrinsic")
    swapped.quality = replace(estimate.quality, sides_swapped=round(float(target.mass[rows].sum() / target.mass.sum()), 4))
    swapped.choice = estimate.choice
    return swapped


def side_report(source, target, estimate, names: list[str], weights: np.ndarray) -> tuple[dict | None, str | None]:
    """The figures of :func:`estimate_check` for a transfer's report and its warning (naming the groups with
    most weight where the sides are in doubt, ``weights`` over the target's input vertices), or Nones. When
    the automatic map swapped the sides itself (:mod:`.placed_sides`) and nothing is in doubt after it, the
    warning is the sentence saying so."""
    check = estimate_check(source, target, estimate)
    if check is None:
        return None, None
    figures = {
        "handedness": round(check.handedness, 4), "shared_axes": check.shared_axes, "decided": check.decided,
        "mirrored": check.whole_mirrored, "mirrored_share": round(check.mirrored_share, 4),
    }
    decision = estimate.quality.sides_by_placement  # auto's own swap (.placed_sides)
    if decision is not None:
        figures["by_placement"] = decision.as_dict()
    if not check.suspect:
        return figures, None if decision is None else decision.note
    doubted = check.suspect_vertices(target.vertex_count)
    rows = np.flatnonzero(np.isin(target.mesh.active_of_input, doubted))
    return figures, side_warning(check, involved_groups(names, weights, rows))
