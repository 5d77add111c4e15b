"""Holes closed for the intrinsic estimate: a partial scan (a hole in the back, a missing hand) mapped as a closed body.

A hole adds a boundary, and the Laplacian's Neumann spectrum of a holed
body differs from the closed body's well beyond the hole: its
eigenfunctions reorder, the wave kernel signatures change, and the
descriptor map can send a hand onto a foot (``bench bodies``, a hole in
the back of a body with its arms up: 0.635 of the first point map's parts
right, 0.975 on the same body without the hole). When one shape is closed
and the other has boundary loops, each loop is closed by a cap
(:func:`loop_cap`: rings shrinking towards the loop's centroid, smoothed),
the map is estimated between the closed shapes, and the caps' vertices are
dropped again (:func:`.scan_shapes.prepared_intrinsic_map`). Two shapes that both have
boundaries (garments, open scans of the same kind) are left as they are:
their openings correspond.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.spatial import cKDTree

from ..shape import Shape

#: Rings of a cap: at most this many between the loop and its centre.
MAX_CAP_RINGS = 24
#: Smoothing sweeps of a cap's vertices (each the mean of its neighbours, the loop held).
CAP_SMOOTHING_SWEEPS = 30

#: Each closed shape's loop and cap vertices (:func:`closed_rims`), for as long as the shape lives.
_RIMS: "weakref.WeakKeyDictionary[Shape, np.ndarray]" = weakref.WeakKeyDictionary()


@dataclass(frozen=True)
class CappedShape:
    """A shape with its boundary loops closed: ``shape`` holds the original active vertices first (same
    indices), then ``cap_count`` cap vertices; ``nearest_original`` gives every vertex of ``shape`` the nearest
    original vertex (itself for the originals); ``loops`` the number of loops closed."""

    shape: Shape
    original_count: int
    cap_count: int
    nearest_original: np.ndarray
    loops: int


def boundary_loops(faces: np.ndarray) -> list[np.ndarray]:
    """The closed loops of boundary edges (edges of one triangle), each as vertices in the order of its
    triangles' half-edges ``a → b``. A vertex where several loops meet ends the walk; open chains are dropped."""
    half = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2).astype(np.int64)
    count = int(half.max()) + 1 if half.size else 0
    key = np.minimum(half[:, 0], half[:, 1]) * count + np.maximum(half[:, 0], half[:, 1])
    _, inverse, counts = np.unique(key, return_inverse=True, return_counts=True)
    boundary = half[counts[inverse.reshape(-1)] == 1]
    if boundary.size == 0:
        return []
    following: dict[int, int] = {}
    for a, b in boundary.tolist():
        if a in following:  # a vertex on two loops: leave its loops open
            following[a] = -1
        else:
            following[a] = b
    loops, seen = [], set()
    for start in following:
        if start in seen or following[start] < 0:
            continue
        loop, vertex = [], start
        while vertex not in seen and vertex in following and following[vertex] >= 0:
            seen.add(vertex)
            loop.append(vertex)
            vertex = following[vertex]
        if vertex == start and len(loop) >= 3:
            loops.append(np.asarray(loop, dtype=np.int64))
    return loops


def ring_triangles(outer: np.ndarray, outer_t: np.ndarray, inner: np.ndarray, inner_t: np.ndarray) -> np.ndarray:
    """Triangles joining two closed rings by their parameters t ∈ [0, 1) (the zip of two sorted sequences):
    at each step the ring whose next vertex comes first advances. The rings run as the loop's half-edges
    ``a → b``; the triangles ``(o_{i+1}, o_i, i_j)`` and ``(i_j, i_{j+1}, o_i)`` run the other way along them,
    so the cap's winding agrees with the mesh's."""
    triangles = []
    i = j = 0
    m, n = outer.size, inner.size
    while i < m or j < n:
        next_outer = outer_t[i + 1] if i + 1 < m else 1.0 + outer_t[0]
        next_inner = inner_t[j + 1] if j + 1 < n else 1.0 + inner_t[0]
        if j >= n or (i < m and next_outer <= next_inner):
            triangles.append((outer[(i + 1) % m], outer[i % m], inner[j % n]))
            i += 1
        else:
            triangles.append((inner[j % n], inner[(j + 1) % n], outer[i % m]))
            j += 1
    return np.asarray(triangles, dtype=np.int64)


def loop_cap(vertices: np.ndarray, loop: np.ndarray, first_index: int) -> tuple[np.ndarray, np.ndarray]:
    """A cap closing one boundary loop: ``(new vertices, triangles)``, the new vertices numbered from
    ``first_index``.

    The loop is parametrised by arc length, ``t ∈ [0, 1)``; ring k of R
    (``R = round(r̄ / ē)``, r̄ the loop's mean distance to its centroid c and
    ē its mean edge, at most ``MAX_CAP_RINGS``) has ``m_k = max(3, round(m (1 − k/R)))``
    vertices at ``c + (1 − k/R)(γ(t) − c)`` (γ the loop at parameter t), the
    last ring a fan about c; neighbouring rings are zipped by
    :func:`ring_triangles`. The cap's vertices are then smoothed
    (``CAP_SMOOTHING_SWEEPS`` sweeps of ``x_v ← mean of its neighbours``,
    the loop held), so its triangles stay near uniform in size.
    """
    points = vertices[loop]
    closed = np.vstack([points, points[:1]])
    edge = np.linalg.norm(np.diff(closed, axis=0), axis=1)
    arc = np.r_[0.0, np.cumsum(edge)]
    total = arc[-1]
    loop_t = arc[:-1] / total
    centre = points.mean(axis=0)
    radius = float(np.linalg.norm(points - centre, axis=1).mean())
    rings = int(np.clip(round(radius / max(edge.mean(), 1e-12)), 1, MAX_CAP_RINGS))
    m = loop.size
    new_points, triangles = [], []
    outer, outer_t = loop, loop_t
    next_index = first_index
    for k in range(1, rings):
        scale = 1.0 - k / rings
        count = max(3, int(round(m * scale)))
        t = (np.arange(count) + 0.5 * (k % 2)) / count
        along = np.stack([np.interp(t * total, arc, closed[:, axis]) for axis in range(3)], axis=1)
        new_points.append(centre + scale * (along - centre))
        inner = np.arange(next_index, next_index + count)
        next_index += count
        triangles.append(ring_triangles(outer, outer_t, inner, t))
        outer, outer_t = inner, t
    new_points.append(centre[None, :])
    middle = next_index
    triangles.append(np.stack([np.roll(outer, -1), outer, np.full(outer.size, middle)], axis=1))
    cap_points = np.vstack(new_points)
    cap_faces = np.vstack(triangles)
    return smoothed_cap(vertices, cap_points, cap_faces, first_index), cap_faces


def smoothed_cap(vertices: np.ndarray, cap_points: np.ndarray, cap_faces: np.ndarray, first_index: int) -> np.ndarray:
    """The cap's vertices after ``CAP_SMOOTHING_SWEEPS`` sweeps of ``x_v ← (1/|N(v)|) Σ_{u ∈ N(v)} x_u`` over
    the cap's edges, the loop's vertices held where they are."""
    count = first_index + len(cap_points)
    edges = cap_faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    adjacency = sp.coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(count, count)).tocsr()
    adjacency = ((adjacency + adjacency.T) > 0).astype(np.float64).tocsr()
    loop = np.unique(cap_faces[cap_faces < first_index])
    positions = np.zeros((count, 3))
    positions[loop] = vertices[loop]
    positions[first_index:] = cap_points
    rows = adjacency[first_index:]
    degree = np.asarray(rows.sum(axis=1)).reshape(-1, 1)
    for _ in range(CAP_SMOOTHING_SWEEPS):
        positions[first_index:] = (rows @ positions) / np.maximum(degree, 1.0)
    return positions[first_index:]


def capped(shape: Shape) -> CappedShape | None:
    """The shape (its active vertices) with every boundary loop closed by :func:`loop_cap`, or None when it
    has none."""
    vertices, faces = shape.mesh.vertices, shape.mesh.faces
    loops = boundary_loops(faces)
    if not loops:
        return None
    points, triangles = [vertices], [faces]
    count = len(vertices)
    for loop in loops:
        cap_points, cap_faces = loop_cap(vertices, loop, count)
        points.append(cap_points)
        triangles.append(cap_faces)
        count += len(cap_points)
    all_points = np.vstack(points)
    nearest = np.arange(count)
    if count > len(vertices):
        nearest[len(vertices):] = cKDTree(vertices).query(all_points[len(vertices):], k=1)[1]
    closed = Shape(all_points, np.vstack(triangles), weld=False)
    _RIMS[closed] = np.unique(np.concatenate([*loops, np.arange(len(vertices), count)]))
    return CappedShape(closed, len(vertices), count - len(vertices), nearest, len(loops))


def caps_needed(source: Shape, target: Shape) -> tuple[CappedShape | None, CappedShape | None]:
    """The capped shapes when exactly one side is closed (no boundary loop) and the other has loops, else Nones:
    a hole or a cut-off limb on one side only; openings on both sides (garments) correspond and stay open."""
    source_capped, target_capped = capped(source), capped(target)
    if (source_capped is None) == (target_capped is None):
        return None, None
    return source_capped, target_capped


def closed_rims(shape: Shape) -> np.ndarray:
    """The vertices of the loops :func:`capped` closed on ``shape`` and of their caps (none for any other shape):
    where a cut-off limb ends, so where no extremity of the whole body is."""
    return _RIMS.get(shape, np.zeros(0, dtype=np.int64))
