"""Coarse stand-ins for large meshes: the intrinsic map estimated on them, then lifted.

On a mesh of more than ``maps.THINNING_ABOVE_VERTICES`` vertices the full
intrinsic estimate (automatic landmarks, both directions) is too slow, and
one estimate alone can swap parts of a symmetric body (the hands of the
stretched 214K pair of ``bench speed``). A proxy of each shape, its
vertices gathered in geodesic cells around seeds spread on a grid
(:func:`proxy_mesh`) to some 15 000,
runs the full estimate at that size; each target vertex then starts from
the match of its cell (:func:`lift_point_map`), and ZoomOut and
refinement on the full meshes' spectra restore the detail
(:func:`ib_addon.correspondence.proxy_map`).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.spatial import cKDTree

from .mesh import triangle_areas
from .sampling import geodesic_cells

#: Refinements of the grid's cell size before the count is taken as it is.
CELL_STEPS = 8

#: A count within this share of the one asked for is accepted.
COUNT_TOLERANCE = 0.05


def grid_labels(vertices: np.ndarray, cell: float) -> np.ndarray:
    """Each vertex's cell of a cubic grid of side ``cell``, numbered from 0 (one ``np.unique`` of 1-D keys)."""
    keys = np.floor((vertices - vertices.min(axis=0)) / cell).astype(np.int64)
    span = keys.max(axis=0) + 1
    flat = (keys[:, 0] * span[1] + keys[:, 1]) * span[2] + keys[:, 2]
    return np.unique(flat, return_inverse=True)[1].ravel()


def grid_clusters(vertices: np.ndarray, faces: np.ndarray, count: int) -> tuple[np.ndarray, np.ndarray]:
    """Vertex clustering on a cubic grid to about ``count`` clusters.

    A surface of area |S| meets about ``|S| / h²`` cells of side h, so the
    first side is ``h = √(|S| / count)``; each step scales it by
    ``√(m / count)`` for the m clusters it gave (those in a triangle whose
    three corners fall in three different cells), until m is within
    ``COUNT_TOLERANCE`` of ``count`` or ``CELL_STEPS`` steps have run.

    Returns each vertex's cluster (numbered from 0, -1 for a vertex whose
    cell is in no remaining triangle) and the triangles between clusters.
    """
    cell = float(np.sqrt(triangle_areas(vertices, faces).sum() / count))
    for _ in range(CELL_STEPS):
        clusters = cell_clusters(vertices, faces, cell)
        if abs(clusters.count - count) <= COUNT_TOLERANCE * count:
            break
        cell *= np.sqrt(max(clusters.count, 1) / count)  # no triangle left: the cells were far too large
    return clusters.numbered()


class CellClusters:
    """The clusters of one grid side: each vertex's cell, the triangles' cells, and the cells in a triangle
    whose three corners fall in three different cells (the ``count`` clusters kept)."""

    def __init__(self, label: np.ndarray, corners: np.ndarray, kept: np.ndarray):
        self.label, self.corners, self.kept = label, corners, kept
        self.used = np.unique(corners[kept])
        self.count = int(self.used.size)

    def numbered(self) -> tuple[np.ndarray, np.ndarray]:
        """Each vertex's cluster (numbered from 0, -1 for a cell in no remaining triangle) and the triangles between clusters."""
        remap = np.full(self.label.max() + 1, -1, dtype=np.int64)
        remap[self.used] = np.arange(self.used.size)
        return remap[self.label], remap[self.corners[self.kept]]


def cell_clusters(vertices: np.ndarray, faces: np.ndarray, cell: float) -> CellClusters:
    """Vertex clustering on the cubic grid of side ``cell`` (:func:`grid_labels`)."""
    label = grid_labels(vertices, cell)
    corners = label[faces]
    kept = (corners[:, 0] != corners[:, 1]) & (corners[:, 1] != corners[:, 2]) & (corners[:, 0] != corners[:, 2])
    return CellClusters(label, corners, kept)


def cluster_means(vertices: np.ndarray, cluster: np.ndarray) -> np.ndarray:
    """Each cluster's mean position, ``x_c = (1/|c|) Σ_{v ∈ c} x_v`` (vertices with cluster -1 left out)."""
    inside = cluster >= 0
    counts = np.bincount(cluster[inside])
    sums = [np.bincount(cluster[inside], weights=vertices[inside, i], minlength=counts.size) for i in range(3)]
    return np.stack(sums, axis=1) / counts[:, None]


def cell_triangles(label: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """The triangles between cells: each triangle whose corners lie in three different cells, relabelled,
    once per set of three cells (the first such triangle's orientation kept)."""
    new = label[faces]
    new = new[(new[:, 0] != new[:, 1]) & (new[:, 1] != new[:, 2]) & (new[:, 0] != new[:, 2])]
    _, first = np.unique(np.sort(new, axis=1), axis=0, return_index=True)
    return new[np.sort(first)]


def proxy_mesh(
    vertices: np.ndarray, faces: np.ndarray, graph: sp.spmatrix, count: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A coarse mesh of about ``count`` vertices and every vertex's proxy vertex.

    Seeds spread evenly in space: the vertex nearest to each cluster's mean
    of :func:`grid_clusters`. Cells: each vertex joins the seed nearest to it
    along the edges (``graph``, one multi-source Dijkstra), so a cell stays
    on one sheet of the surface where the grid's cells would join two sheets
    close in space (an arm hanging by the body). The proxy's vertices are
    the cells' mean positions and its triangles those between three cells
    (:func:`cell_triangles`). Returns ``(proxy vertices, proxy faces,
    proxy vertex of each vertex)``; a cell in no triangle stays a loose
    proxy vertex (see :func:`lift_point_map`).
    """
    cluster, _ = grid_clusters(vertices, faces, count)
    seeds = np.unique(cKDTree(vertices).query(cluster_means(vertices, cluster), k=1)[1])
    centres, nearest = geodesic_cells(graph, seeds)  # a piece without a seed: each of its vertices is a cell
    label = np.searchsorted(centres, nearest)
    return cluster_means(vertices, label), cell_triangles(label, faces), label


def lift_point_map(
    proxy_p2p: np.ndarray,
    target_cluster: np.ndarray,
    target_proxy_vertices: np.ndarray,
    source_vertices: np.ndarray,
    source_proxy_vertices: np.ndarray,
) -> np.ndarray:
    """A point map between the full meshes from one between their proxies.

    ``p2p[v] = r(P[c(v)])``: target vertex v goes to the source vertex r
    nearest to the source proxy vertex that the proxy map P gives v's
    cell c(v) (``target_cluster``). A target proxy vertex that P leaves out (-1: in no
    triangle of non-zero area) takes the match of the nearest one it gives.
    Every vertex of a cell starts at the same source vertex; ZoomOut and
    refinement on the full meshes spread them out.
    """
    proxy_p2p = np.asarray(proxy_p2p, dtype=np.int64).copy()
    loose = proxy_p2p < 0
    if loose.any():
        mapped = np.flatnonzero(~loose)
        nearest = cKDTree(target_proxy_vertices[mapped]).query(target_proxy_vertices[loose], k=1)[1]
        proxy_p2p[loose] = proxy_p2p[mapped[nearest]]
    representative = cKDTree(source_vertices).query(source_proxy_vertices, k=1)[1]
    return representative[proxy_p2p[target_cluster]]
