"""Connected regions of a target's vertices, the ring around one and the gap between their images: shared by the side check
(:mod:`.symmetry`) and the repair of mirrored parts (:mod:`.reflections`)."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree


def face_edges(faces: np.ndarray) -> np.ndarray:
    """The three directed edges of every triangle, ``(a, b), (b, c), (c, a)``, as rows."""
    return faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)


def flagged_regions(flags: np.ndarray, faces: np.ndarray, mass: np.ndarray, min_area: float) -> list[np.ndarray]:
    """Connected regions (over the mesh's edges) of the flagged vertices, each of at least ``min_area`` of the
    area ``Σ mass``, in the order of their labels."""
    inside = np.flatnonzero(flags)
    if inside.size == 0:
        return []
    n = len(flags)
    edges = face_edges(faces)
    edges = edges[flags[edges[:, 0]] & flags[edges[:, 1]]]
    graph = sp.coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(n, n))
    _, label = connected_components(graph, directed=False)
    area = np.bincount(label[inside], weights=mass[inside], minlength=label.max() + 1)
    return [inside[label[inside] == region] for region in np.flatnonzero(area >= min_area * mass.sum())]


def region_ring(region: np.ndarray, faces: np.ndarray, vertex_count: int) -> np.ndarray:
    """The vertices next to a region (sharing an edge with one of its vertices) and outside it."""
    inside = np.zeros(vertex_count, dtype=bool)
    inside[region] = True
    edges = face_edges(faces)
    return np.unique(edges[inside[edges[:, 0]] & ~inside[edges[:, 1]], 1])


def nearest_gap(points: np.ndarray, anchors: np.ndarray) -> float:
    """The mean distance from each of ``anchors`` to the nearest of ``points``: with a region's images as the
    points and the images of its ring as the anchors, how far the region's images lie from where it should
    continue."""
    return float(cKDTree(points).query(anchors, k=1)[0].mean())
