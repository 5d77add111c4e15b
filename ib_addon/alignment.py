"""Closest points on a triangle surface and rigid / similarity alignment (ICP).

Used by the spatial correspondence: every target vertex goes to the closest
point of the source surface, as a barycentric point ``(face, weights)``.
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

#: Threads of the core's large k-d tree queries (-1: one per core). The
#: answers do not depend on it.
QUERY_WORKERS = -1

#: Query points per block of :meth:`SurfaceIndex.closest` (some 100 MB of
#: temporaries each), and at most this many blocks at once, each in a thread.
CLOSEST_BLOCK = 16_384
CLOSEST_THREADS = 4
#: From this many query points the blocks are at least as many as the threads.
CLOSEST_SPLIT = 4096

#: Nearest vertices whose incident triangles are candidates for the closest point.
CANDIDATE_VERTICES = 6
#: Nearest triangle centroids added to the candidates.
CANDIDATE_CENTROIDS = 6


def closest_points_on_triangles(points: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Barycentric weights (m, 3) of the point of triangle (a_i, b_i, c_i) closest to ``points[i]``.

    The Voronoi-region test of Ericson (Real-Time Collision Detection §5.1.5),
    vectorised: the closest point is a corner, a point on an edge, or the
    orthogonal projection inside the face, decided by the signs of
    ``d_k = (p - corner)·edge`` terms. Degenerate triangles fall back to
    their closest edge point.
    """
    ab, ac, ap = b - a, c - a, points - a
    d1 = np.einsum("ij,ij->i", ab, ap)
    d2 = np.einsum("ij,ij->i", ac, ap)
    bp = points - b
    d3 = np.einsum("ij,ij->i", ab, bp)
    d4 = np.einsum("ij,ij->i", ac, bp)
    cp = points - c
    d5 = np.einsum("ij,ij->i", ab, cp)
    d6 = np.einsum("ij,ij->i", ac, cp)
    va = d3 * d6 - d5 * d4
    vb = d5 * d2 - d1 * d6
    vc = d1 * d4 - d3 * d2

    m = points.shape[0]
    weights = np.empty((m, 3))
    done = np.zeros(m, dtype=bool)

    def put(mask, wa, wb, wc):
        mask = mask & ~done
        weights[mask, 0] = wa[mask] if np.ndim(wa) else wa
        weights[mask, 1] = wb[mask] if np.ndim(wb) else wb
        weights[mask, 2] = wc[mask] if np.ndim(wc) else wc
        done[mask] = True

    with np.errstate(divide="ignore", invalid="ignore"):
        put((d1 <= 0) & (d2 <= 0), 1.0, 0.0, 0.0)
        put((d3 >= 0) & (d4 <= d3), 0.0, 1.0, 0.0)
        put((d6 >= 0) & (d5 <= d6), 0.0, 0.0, 1.0)
        t = d1 / (d1 - d3)
        put((vc <= 0) & (d1 >= 0) & (d3 <= 0), 1.0 - t, t, 0.0)
        t = d2 / (d2 - d6)
        put((vb <= 0) & (d2 >= 0) & (d6 <= 0), 1.0 - t, 0.0, t)
        t = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        put((va <= 0) & ((d4 - d3) >= 0) & ((d5 - d6) >= 0), 0.0, 1.0 - t, t)
        denom = va + vb + vc
        v = vb / denom
        w = vc / denom
        put(np.isfinite(v) & np.isfinite(w), 1.0 - v - w, v, w)
    # anything left is a degenerate triangle: take its first corner
    put(np.ones(m, dtype=bool), 1.0, 0.0, 0.0)
    return np.clip(weights, 0.0, 1.0) / np.clip(weights, 0.0, 1.0).sum(axis=1, keepdims=True)


@dataclass(frozen=True)
class SurfacePoints:
    """Points on a triangle mesh: ``face`` (m,), barycentric ``weights`` (m, 3), ``position`` (m, 3), ``distance`` (m,)."""

    face: np.ndarray
    weights: np.ndarray
    position: np.ndarray
    distance: np.ndarray

    def nearest_corner(self, faces: np.ndarray) -> np.ndarray:
        """The vertex of each point's triangle with the largest weight."""
        return faces[self.face, np.argmax(self.weights, axis=1)]


class SurfaceIndex:
    """A triangle mesh prepared for closest-point queries.

    Candidates for a query point are the triangles around its
    ``CANDIDATE_VERTICES`` nearest vertices and the ``CANDIDATE_CENTROIDS``
    triangles with the nearest centroids; the exact closest point of each
    candidate is computed and the best kept. This is exact whenever the
    closest triangle is among the candidates, which holds except for points
    far from a coarse, badly shaped mesh.
    """

    def __init__(self, vertices: np.ndarray, faces: np.ndarray):
        self.vertices = np.asarray(vertices, dtype=np.float64)
        self.faces = np.asarray(faces, dtype=np.int64)
        self.vertex_tree = cKDTree(self.vertices)
        self.centroid_tree = cKDTree(self.vertices[self.faces].mean(axis=1))
        order = np.argsort(self.faces.reshape(-1), kind="stable")
        self._incident = order // 3
        self._start = np.searchsorted(self.faces.reshape(-1)[order], np.arange(self.vertices.shape[0] + 1))

    def _candidates(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        kv = min(CANDIDATE_VERTICES, self.vertices.shape[0])
        kc = min(CANDIDATE_CENTROIDS, self.faces.shape[0])
        _, near_vertices = self.vertex_tree.query(points, k=kv)
        _, near_faces = self.centroid_tree.query(points, k=kc)
        near_vertices = near_vertices.reshape(points.shape[0], -1)
        near_faces = near_faces.reshape(points.shape[0], -1)
        query_rows, face_rows = [np.repeat(np.arange(points.shape[0]), kc)], [near_faces.reshape(-1)]
        flat = near_vertices.reshape(-1)
        counts = self._start[flat + 1] - self._start[flat]
        owners = np.repeat(np.repeat(np.arange(points.shape[0]), kv), counts)
        offsets = np.repeat(self._start[flat], counts) + (
            np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
        )
        query_rows.append(owners)
        face_rows.append(self._incident[offsets])
        # each (query, face) pair once: one integer per pair, sorted (much faster than unique rows)
        faces = np.int64(self.faces.shape[0])
        codes = np.unique(np.concatenate(query_rows).astype(np.int64) * faces + np.concatenate(face_rows))
        return codes // faces, codes % faces

    def closest(self, points: np.ndarray) -> SurfacePoints:
        """Closest surface point of each query point (see class docstring).

        In equal blocks of at most ``CLOSEST_BLOCK`` points, so the
        candidates' temporaries stay bounded (some 20 candidate triangles a
        point), run in up to ``CLOSEST_THREADS`` threads (NumPy and the k-d
        trees release the GIL; from ``CLOSEST_SPLIT`` points there are at
        least as many blocks as threads). Each point's answer does not
        depend on the blocks.
        """
        points = np.asarray(points, dtype=np.float64)
        if points.shape[0] == 0:
            return SurfacePoints(np.zeros(0, dtype=np.int64), np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0))
        threads = min(CLOSEST_THREADS, os.cpu_count() or 1)
        count = max(-(-points.shape[0] // CLOSEST_BLOCK), threads if points.shape[0] >= CLOSEST_SPLIT else 1)
        if count == 1:
            return self._closest_block(points)
        with ThreadPoolExecutor(max_workers=min(threads, count)) as pool:
            parts = list(pool.map(self._closest_block, np.array_split(points, count)))
        return SurfacePoints(*(np.concatenate([getattr(part, name) for part in parts]) for name in ("face", "weights", "position", "distance")))

    def _closest_block(self, points: np.ndarray) -> SurfacePoints:
        query, face = self._candidates(points)
        tri = self.vertices[self.faces[face]]
        weights = closest_points_on_triangles(points[query], tri[:, 0], tri[:, 1], tri[:, 2])
        position = np.einsum("ij,ijk->ik", weights, tri)
        distance = np.linalg.norm(position - points[query], axis=1)
        # best candidate per query: sort by (query, distance), keep the first of each query
        order = np.lexsort((distance, query))
        first = order[np.r_[True, query[order][1:] != query[order][:-1]]]
        return SurfacePoints(face[first], weights[first], position[first], distance[first])


def similarity_transform(source: np.ndarray, target: np.ndarray, weights: np.ndarray | None = None, scale: bool = True):
    """Least-squares ``(s, R, t)`` minimising ``Σ w_i |s R x_i + t - y_i|²`` (Umeyama 1991).

    ``R`` is a proper rotation (det +1); ``s = 1`` when ``scale`` is False.
    """
    w = np.ones(source.shape[0]) if weights is None else np.asarray(weights, dtype=np.float64)
    w = w / w.sum()
    mx = w @ source
    my = w @ target
    x = source - mx
    y = target - my
    cov = (w[:, None] * y).T @ x
    u, sigma, vt = np.linalg.svd(cov)
    d = np.ones(3)
    if np.linalg.det(u) * np.linalg.det(vt) < 0:
        d[-1] = -1.0
    rotation = u @ np.diag(d) @ vt
    variance = float(w @ np.sum(x**2, axis=1))
    s = float(np.sum(sigma * d) / variance) if (scale and variance > 0) else 1.0
    return s, rotation, my - s * rotation @ mx


@dataclass(frozen=True)
class Alignment:
    """``x ↦ scale · rotation @ x + translation`` and the mean closest-point distance it reached."""

    scale: float
    rotation: np.ndarray
    translation: np.ndarray
    residual: float

    def apply(self, points: np.ndarray) -> np.ndarray:
        return self.scale * points @ self.rotation.T + self.translation


def icp_align(
    moving: np.ndarray,
    fixed: SurfaceIndex,
    scale: bool = False,
    iterations: int = 50,
    tolerance: float = 1e-6,
    start: Alignment | None = None,
) -> Alignment:
    """Iterative closest points: align the points ``moving`` onto the surface ``fixed``.

    Starts from ``start``, by default the transform that matches centroids
    (and, with ``scale``, root mean square radii). Each step pairs every moving point with its
    closest point on the fixed surface *and* every fixed vertex with its
    nearest moving point (two-sided pairs keep the scale from shrinking),
    then fits :func:`similarity_transform` (rigid when ``scale`` is False)
    to all pairs. Stops when the symmetric mean distance
    ``(mean_x d(x, fixed) + mean_y d(y, moving)) / 2`` improves by less than
    ``tolerance`` (relative); returns the best transform met.
    """
    moving = np.asarray(moving, dtype=np.float64)
    fixed_centre = fixed.vertices.mean(axis=0)
    moving_centre = moving.mean(axis=0)
    s = 1.0
    if scale:
        s = np.sqrt(np.mean(np.sum((fixed.vertices - fixed_centre) ** 2, axis=1))
                    / max(np.mean(np.sum((moving - moving_centre) ** 2, axis=1)), 1e-300))
    candidate = Alignment(s, np.eye(3), fixed_centre - s * moving_centre, np.inf) if start is None else start
    best = candidate
    for _ in range(iterations + 1):
        placed = candidate.apply(moving)
        hit = fixed.closest(placed)
        back_distance, back = cKDTree(placed).query(fixed.vertices, k=1, workers=QUERY_WORKERS)
        residual = 0.5 * float(hit.distance.mean() + back_distance.mean())
        candidate = Alignment(candidate.scale, candidate.rotation, candidate.translation, residual)
        if residual >= best.residual * (1.0 - tolerance):
            best = candidate if residual < best.residual else best
            break
        best = candidate
        s, rotation, translation = similarity_transform(
            np.concatenate([moving, moving[back]]), np.concatenate([hit.position, fixed.vertices]), scale=scale
        )
        candidate = Alignment(s, rotation, translation, np.inf)
    return best
