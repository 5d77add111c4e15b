"""Where the vertices off a target's largest piece map to, once the largest pieces are matched.

The intrinsic map matches the two meshes' largest pieces. A character's
other pieces (eyes, teeth, eyelashes, buttons) sit in or on its body, so
each follows the body around it: the rigid transform fitted to the map of
the body vertices nearest the piece (:func:`alignment.similarity_transform`;
both meshes are at unit area, so no scaling) carries the piece into the source.
Where it lands on one of the source's other pieces (an eye in an eye
socket; :meth:`SourcePieces.match`) it is settled on that piece by ICP and
matched to it vertex by vertex. Otherwise every vertex takes the map of
its nearest body vertex.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from ..alignment import QUERY_WORKERS, similarity_transform

#: Body vertices nearest each piece vertex that the piece's transform is fitted to.
ANCHORS_PER_VERTEX = 8

#: At most this many of a piece's vertices choose its anchors (spread over the piece).
ANCHOR_QUERIES = 256

#: A carried piece P is matched to the source piece Q whose centroid is nearest
#: its own when the two centroids are less than this many times the sum of
#: the pieces' radii apart, …
MATCH_RADII = 2.0

#: … the next piece's centroid is at least this many times as far, …
MATCH_MARGIN = 2.0

#: … and the two pieces' areas differ by at most this factor.
MATCH_AREA_RATIO = 3.0

#: Rounds of ICP that settle a matched piece on its source piece before its vertices pick their nearest.
ICP_ROUNDS = 5


def grouped(indices: np.ndarray, labels: np.ndarray) -> list[np.ndarray]:
    """``indices`` split by their ``labels`` (one array per label, in label order), by one sort."""
    order = np.argsort(labels[indices], kind="stable")
    _, starts = np.unique(labels[indices][order], return_index=True)
    return np.split(indices[order], starts[1:])


def fit_onto(points: np.ndarray, tree: cKDTree, rounds: int = ICP_ROUNDS) -> np.ndarray:
    """``points`` after ``rounds`` of similarity ICP onto the tree's points: each round fits
    :func:`similarity_transform` from the points to their nearest tree points and applies it."""
    data = tree.data
    for _ in range(rounds):
        scale, rotation, shift = similarity_transform(points, data[tree.query(points, k=1)[1]])
        points = scale * points @ rotation.T + shift
    return points


class SourcePieces:
    """The source's pieces off its largest one: vertices, centroid, radius, area, and a search tree each."""

    def __init__(self, vertices: np.ndarray, labels: np.ndarray, rest: np.ndarray, vertex_area: np.ndarray):
        self.vertices = vertices
        self.members = grouped(rest, labels)
        self.centroids = np.array([vertices[m].mean(axis=0) for m in self.members])
        self.radii = np.array([np.linalg.norm(vertices[m] - c, axis=1).max() for m, c in zip(self.members, self.centroids)])
        self.areas = np.array([vertex_area[m].sum() for m in self.members])
        self._trees: dict[int, cKDTree] = {}

    def tree(self, piece: int) -> cKDTree:
        if piece not in self._trees:
            self._trees[piece] = cKDTree(self.vertices[self.members[piece]])
        return self._trees[piece]

    def match(self, carried: np.ndarray, area: float) -> int | None:
        """The piece that ``carried`` (the points of a piece with that area) lands on, if one clearly does.

        The piece whose centroid is nearest the carried centroid, when that
        distance is below ``MATCH_RADII`` times the sum of the two radii,
        every other centroid is ``MATCH_MARGIN`` times as far, and the
        areas agree within ``MATCH_AREA_RATIO``.
        """
        centre = carried.mean(axis=0)
        radius = float(np.linalg.norm(carried - centre, axis=1).max())
        distance = np.linalg.norm(self.centroids - centre, axis=1)
        order = np.argsort(distance)
        piece = int(order[0])
        if distance[piece] > MATCH_RADII * (radius + self.radii[piece]):
            return None
        if order.size > 1 and distance[order[1]] < MATCH_MARGIN * distance[piece]:
            return None
        ratio = self.areas[piece] / area if area > 0 else np.inf
        return piece if 1.0 / MATCH_AREA_RATIO <= ratio <= MATCH_AREA_RATIO else None


def map_other_pieces(
    source_vertices: np.ndarray,
    target_vertices: np.ndarray,
    source_labels: np.ndarray,
    target_labels: np.ndarray,
    source_keep: np.ndarray,
    target_keep: np.ndarray,
    p2p_main: np.ndarray,
    source_area: np.ndarray,
    target_area: np.ndarray,
) -> np.ndarray:
    """A point map of all target vertices (each one's source vertex) from that of the largest pieces.

    ``source_keep`` and ``target_keep`` are the largest pieces' vertices,
    ``p2p_main[i]`` the index in ``source_keep`` of the image of
    ``target_keep[i]``; ``*_labels`` give each vertex's connected piece and
    ``*_area`` its area (lumped mass). Each other target piece P: its
    anchors are the ``ANCHORS_PER_VERTEX`` body vertices nearest its
    vertices; the rigid transform fitted to the anchors' images
    (:func:`similarity_transform`) carries P into the source. When a source
    piece Q lies there (:meth:`SourcePieces.match`), P is moved by the
    difference of the centroids onto Q, settled by :func:`fit_onto`, and
    each vertex takes its nearest vertex of Q. Else each vertex takes the
    image of its nearest body vertex.
    """
    p2p = np.empty(target_vertices.shape[0], dtype=np.int64)
    p2p[target_keep] = source_keep[p2p_main]
    rest = np.setdiff1d(np.arange(target_vertices.shape[0]), target_keep)
    if not rest.size:
        return p2p
    body_tree = cKDTree(target_vertices[target_keep])
    nearest = body_tree.query(target_vertices[rest], k=1, workers=QUERY_WORKERS)[1]
    p2p[rest] = p2p[target_keep[nearest]]
    source_rest = np.setdiff1d(np.arange(source_vertices.shape[0]), source_keep)
    if not source_rest.size:
        return p2p
    pieces = SourcePieces(source_vertices, source_labels, source_rest, source_area)
    anchor_count = min(ANCHORS_PER_VERTEX, target_keep.size)
    for members in grouped(rest, target_labels):
        queries = members[np.linspace(0, members.size - 1, min(members.size, ANCHOR_QUERIES)).astype(np.int64)]
        anchors = target_keep[np.unique(body_tree.query(target_vertices[queries], k=anchor_count)[1])]
        if anchors.size < 4:
            continue
        _, rotation, shift = similarity_transform(target_vertices[anchors], source_vertices[p2p[anchors]], scale=False)
        carried = target_vertices[members] @ rotation.T + shift
        piece = pieces.match(carried, float(target_area[members].sum()))
        if piece is None:
            continue
        moved = fit_onto(carried + (pieces.centroids[piece] - carried.mean(axis=0)), pieces.tree(piece))
        p2p[members] = pieces.members[piece][pieces.tree(piece).query(moved, k=1)[1]]
    return p2p
