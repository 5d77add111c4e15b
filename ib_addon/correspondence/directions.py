"""A point map estimated both ways: the forward map or the inverse of the reverse one, by geodesic distortion.

An intrinsic estimate is not symmetric: mapping a character of other
proportions onto the rest body can swap the arms or the legs where the
estimate the other way round does not (``bench correspondence``, reverse
cases). So the map is also estimated from the target to the source,
inverted (:func:`inverted_map`), and the one of the two that keeps
geodesic distances better (:func:`geodesic_distortion`) is used, the
forward one unless the other distorts clearly less (``DIRECTION_MARGIN``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.sparse.csgraph import dijkstra

from ..sampling import farthest_point_samples
from ..shape import Shape

#: Geodesic distortion is measured from this many farthest-point samples of the target.
DISTORTION_SOURCES = 32

#: The inverse of the reverse map replaces the forward map only when its distortion is lower by this share.
#: Measured (``bench correspondence``): the inverse was right at distortion ratios 0.41–0.84 (swapped limbs),
#: and wrong at 0.93 (a good forward map, 0.014 of label accuracy lost at a margin of 0.05).
DIRECTION_MARGIN = 0.10


def inverted_map(target: Shape, images: np.ndarray) -> np.ndarray:
    """Target → source point map from a source → target one, ``images[u]`` = target vertex of source vertex u.

    Each target vertex v takes the source vertex whose image is nearest to
    it along the target's edges, ``p2p(v) = u`` with
    ``images[u] = argmin_{w ∈ images} d_N(v, w)`` (one multi-source
    Dijkstra from the image vertices); of several source vertices with the
    same image, the lowest index. A target vertex no image reaches (another
    piece) gets -1.
    """
    images = np.asarray(images, dtype=np.int64)
    reached, first = np.unique(images, return_index=True)
    _, _, nearest = dijkstra(target.graph, directed=False, indices=reached, min_only=True, return_predecessors=True)
    preimage = np.full(target.vertex_count, -1, dtype=np.int64)
    preimage[reached] = first
    return np.where(nearest >= 0, preimage[np.maximum(nearest, 0)], -1)


def geodesic_distortions(source: Shape, target: Shape, maps, count: int = DISTORTION_SOURCES, seed: int = 0) -> list[float]:
    """Mean change of geodesic distances under each target → source point map, both shapes at unit area.

    ``D = (1/|S|) Σ_{s ∈ S} Σ_v a_v |d_N(s, v) / √|N| − d_M(p2p(s), p2p(v)) / √|M||  /  Σ_v a_v``

    over ``count`` farthest-point samples S of the target (the same for
    every map, so the target's distances are computed once), with d the
    shortest-path distances along edges and a the target's vertex areas. An
    isometry that the map follows gives 0; a map that swaps two limbs sends
    nearby points far apart and scores much higher. A pair no path joins
    counts as 1 (the size of the unit-area shape).
    """
    samples = farthest_point_samples(target.graph, count, seed)
    near = dijkstra(target.graph, directed=False, indices=samples) / np.sqrt(target.mass.sum())
    scores = []
    for p2p in maps:
        p2p = np.asarray(p2p, dtype=np.int64)
        far = dijkstra(source.graph, directed=False, indices=p2p[samples])[:, p2p] / np.sqrt(source.mass.sum())
        change = np.abs(near - far)
        change[~np.isfinite(change)] = 1.0
        scores.append(float(np.mean(change @ target.mass) / target.mass.sum()))
    return scores


def geodesic_distortion(source: Shape, target: Shape, p2p: np.ndarray, count: int = DISTORTION_SOURCES, seed: int = 0) -> float:
    """:func:`geodesic_distortions` of one map."""
    return geodesic_distortions(source, target, [p2p], count, seed)[0]


@dataclass(frozen=True)
class DirectionChoice:
    """Which direction's map was kept (``"forward"`` or ``"reverse"``) and the two maps' distortions;
    or, with ``skipped``, why the reverse estimate did not run (the forward map kept)."""

    chosen: str
    distortion: dict[str, float] = field(default_factory=dict)
    skipped: str | None = None

    def as_dict(self) -> dict:
        if self.skipped is not None:
            return {"chosen": self.chosen, "reverse": f"skipped: {self.skipped}"}
        return {"chosen": self.chosen, "distortion": dict(self.distortion)}


def better_direction(
    source: Shape, target: Shape, forward: np.ndarray, reverse: np.ndarray, fixed=None
) -> tuple[np.ndarray, DirectionChoice]:
    """The forward map (target → source) or the inverse of the reverse one (source → target), by distortion.

    ``fixed`` (target vertices, source vertices), if given, are landmark
    pairs the inverse keeps as well. The inverse is chosen when its
    :func:`geodesic_distortions` is below ``(1 - DIRECTION_MARGIN)`` times the
    forward map's; target vertices it leaves unreached keep the forward
    map. Returns the point map and the figures that decided.
    """
    inverse = inverted_map(target, reverse)
    inverse = np.where(inverse >= 0, inverse, forward)
    if fixed is not None:
        inverse[fixed[0]] = fixed[1]
    scores = dict(zip(("forward", "reverse"), geodesic_distortions(source, target, [forward, inverse])))
    chosen = "reverse" if scores["reverse"] < (1.0 - DIRECTION_MARGIN) * scores["forward"] else "forward"
    figures = DirectionChoice(chosen, {name: round(value, 5) for name, value in scores.items()})
    return (inverse if chosen == "reverse" else forward), figures
