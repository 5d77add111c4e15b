"""Landmarks: pairs of corresponding vertices, given by the user or found at the shapes' extremities.

Text format: one pair per line, ``source_index target_index`` (0-based input
vertex indices, separated by spaces, tabs or a comma); blank lines and text
after ``#`` are ignored. In Blender the pairs come from vertex groups whose
names start with a prefix and match by name (:func:`landmarks_from_groups`).
"""

from __future__ import annotations

import weakref
from pathlib import Path
from typing import Mapping

import numpy as np

from ..errors import InputError
from ..shape import Shape
from .extremities import extremities, paired_extremities, shape_average_geodesic_distance
from .hole_caps import closed_rims

#: Default prefix of the vertex groups that mark landmarks.
LANDMARK_PREFIX = "landmark"


def parse_landmarks(text: str, source_count: int | None = None, target_count: int | None = None, origin: str = "landmarks") -> np.ndarray:
    """Pairs (L, 2) of ``(source_vertex, target_vertex)`` from the text format.

    Raises :class:`InputError` naming the line for a malformed line, a
    negative or non-integer index, an index out of range, or a target vertex
    listed twice.
    """
    pairs = []
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0].replace(",", " ").strip()
        if not line:
            continue
        fields = line.split()
        if len(fields) != 2:
            raise InputError(f"{origin}, line {number}: expected 'source_index target_index', got {raw.strip()!r}")
        try:
            source, target = (int(field) for field in fields)
        except ValueError:
            raise InputError(f"{origin}, line {number}: vertex indices must be integers, got {raw.strip()!r}") from None
        for label, value, count in (("source", source, source_count), ("target", target, target_count)):
            if value < 0 or (count is not None and value >= count):
                bound = f"[0, {count - 1}]" if count is not None else "≥ 0"
                raise InputError(f"{origin}, line {number}: {label} index {value} out of range {bound}")
        pairs.append((source, target))
    result = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
    targets, counts = np.unique(result[:, 1], return_counts=True)
    if np.any(counts > 1):
        raise InputError(f"{origin}: target vertex {int(targets[counts > 1][0])} has more than one landmark")
    return result


def load_landmarks(path, source_count: int | None = None, target_count: int | None = None) -> np.ndarray:
    """Read a landmark file (see :func:`parse_landmarks`)."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"landmark file not found: {path}")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"could not read landmark file {path}: {exc}") from None
    return parse_landmarks(text, source_count, target_count, origin=str(path))


def landmarks_from_groups(
    source_groups: Mapping[str, np.ndarray], target_groups: Mapping[str, np.ndarray], prefix: str = LANDMARK_PREFIX
) -> np.ndarray:
    """Pairs from vertex groups named ``prefix…`` on both meshes, matched by name.

    Each group marks one landmark: its vertex of largest weight. Groups on
    only one side are ignored; a matched group with no positive weight, or
    two groups marking the same vertex on one side, is an error. Pairs come
    in name order.
    """
    names = sorted(n for n in source_groups if n.startswith(prefix) and n in target_groups)
    pairs = []
    for name in names:
        ends = []
        for side, groups in (("source", source_groups), ("target", target_groups)):
            weights = np.asarray(groups[name], dtype=np.float64).reshape(-1)
            if weights.size == 0 or not np.any(weights > 0):
                raise InputError(f"landmark group {name!r} on the {side} has no vertex with weight > 0")
            ends.append(int(np.argmax(weights)))
        pairs.append(ends)
    result = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
    for column, side in ((1, "target"), (0, "source")):
        vertices, first, counts = np.unique(result[:, column], return_index=True, return_counts=True)
        if np.any(counts > 1):
            vertex = vertices[counts > 1][0]
            clash = [names[i] for i in np.flatnonzero(result[:, column] == vertex)]
            raise InputError(
                f"landmark groups {clash[0]!r} and {clash[1]!r} mark the same {side} vertex {int(vertex)}; "
                "give each landmark its own vertex"
            )
    return result


def validate_landmarks(landmarks, source_count: int, target_count: int) -> np.ndarray:
    """Check pairs given as an array: shape (L, 2), integers, in range, each target vertex once."""
    pairs = np.asarray(landmarks)
    if pairs.size == 0:
        return np.zeros((0, 2), dtype=np.int64)
    if pairs.ndim != 2 or pairs.shape[1] != 2:
        raise InputError(f"landmarks must be (source, target) pairs, got shape {pairs.shape}")
    if not np.issubdtype(pairs.dtype, np.integer):
        if not np.all(np.isfinite(pairs)) or np.any(pairs != np.round(pairs)):
            raise InputError("landmark indices must be integers")
    pairs = pairs.astype(np.int64)
    if pairs[:, 0].min() < 0 or pairs[:, 0].max() >= source_count:
        raise InputError(f"landmark source indices must lie in [0, {source_count - 1}]")
    if pairs[:, 1].min() < 0 or pairs[:, 1].max() >= target_count:
        raise InputError(f"landmark target indices must lie in [0, {target_count - 1}]")
    targets, counts = np.unique(pairs[:, 1], return_counts=True)
    if np.any(counts > 1):
        raise InputError(f"target vertex {int(targets[counts > 1][0])} has more than one landmark")
    return pairs


# --------------------------------------------------------------------------
# landmarks inside the estimate
# --------------------------------------------------------------------------

#: Fewer paired extremities than this do not make a second estimate.
MIN_AUTOMATIC_LANDMARKS = 3


#: :func:`shape_extremities` kept per shape.
_EXTREMITIES: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def shape_extremities(shape) -> tuple[np.ndarray, float]:
    """The shape's extremities and their radius (:func:`.extremities.extremities` of its edge graph), found once per shape."""
    if shape not in _EXTREMITIES:
        _EXTREMITIES[shape] = extremities(shape.graph, shape_average_geodesic_distance(shape))
    return _EXTREMITIES[shape]


def automatic_landmarks(source: Shape, target: Shape, p2p: np.ndarray) -> np.ndarray:
    """Landmark pairs (source, target) of two connected shapes: their extremities that ``p2p`` puts together.

    Each shape's extremities (:func:`extremities.extremities`: the local
    maxima of the average geodesic distance, a body's head top, hands and
    feet) are found from its own geometry; a first point map pairs them
    (:func:`extremities.paired_extremities`), and only pairs it agrees
    with are kept. With them as landmarks a second estimate pins the
    tips, which a map between bodies of different proportions lets slide.
    Measured in ``bench correspondence`` (docs/correspondence.md).
    """
    source_tips, radius = shape_extremities(source)
    target_tips, _ = shape_extremities(target)
    source_tips, target_tips = tips_off_rims(source, source_tips, radius), tips_off_rims(target, target_tips, radius)
    return paired_extremities(source.graph, source_tips, target_tips, p2p, radius)


#: An extremity within this share of the extremities' radius of a closed hole's rim is the end of a cut-off limb.
RIM_TIP_SHARE = 0.25


def tips_off_rims(shape: Shape, tips: np.ndarray, radius: float) -> np.ndarray:
    """The extremities farther than ``RIM_TIP_SHARE · radius`` along the edges from every vertex of the loops
    closed on the shape and their caps (:func:`.hole_caps.closed_rims`). A forearm whose hand was cut off ends
    at its rim, and pairing that end with the other body's hand tip would pin the forearm onto the hand."""
    rims = closed_rims(shape)
    if rims.size == 0 or tips.size == 0:
        return tips
    from scipy.sparse.csgraph import dijkstra

    distance = dijkstra(shape.graph, directed=True, indices=rims, min_only=True, limit=RIM_TIP_SHARE * radius)
    return tips[~np.isfinite(distance[tips])]


def local_landmarks(source: Shape, target: Shape, pairs: np.ndarray, source_keep: np.ndarray, target_keep: np.ndarray) -> np.ndarray:
    """Landmark pairs as vertex indices of the main pieces; pairs on loose vertices or other pieces are an error."""
    if pairs.size == 0:
        return pairs
    result = []
    for side, shape, keep, column in (("source", source, source_keep, 0), ("target", target, target_keep, 1)):
        active = shape.mesh.active_of_input[pairs[:, column]]
        renumber = np.full(shape.vertex_count, -1, dtype=np.int64)
        renumber[keep] = np.arange(keep.size)
        local = np.where(active >= 0, renumber[np.maximum(active, 0)], -1)
        if np.any(local < 0):
            bad = int(pairs[np.flatnonzero(local < 0)[0], column])
            raise InputError(f"landmark {side} vertex {bad} is not on the mesh's largest connected piece")
        result.append(local)
    return np.stack(result, axis=1)
