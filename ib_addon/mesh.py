"""Mesh preparation: validation, triangulation, welding, area normalisation.

Every result of the core is indexed like the *input's* vertices. Internally
the numerical work runs on the *active* vertices only: after welding vertices
that share a position exactly and dropping faces without area, a vertex is
active when at least one remaining triangle uses it. Loose vertices (used by
no face with area) get weight 0 in every output.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import InputError

#: Relative area below which a triangle counts as degenerate.
DEGENERATE_AREA = 1e-14


@dataclass(frozen=True)
class PreparedMesh:
    """A validated triangle mesh and the map between input and active vertices.

    Attributes:
        input_vertex_count: number of vertices of the input.
        vertices: (n, 3) active vertex positions, scaled to unit total area.
        faces: (m, 3) triangles over the active vertices.
        active_of_input: (input_vertex_count,) index of each input vertex's
            active vertex, or -1 for a loose vertex.
        scale: the factor that took input coordinates to unit total area,
            ``1 / sqrt(total area)``.
        total_area: total surface area in the input's units.
    """

    input_vertex_count: int
    vertices: np.ndarray
    faces: np.ndarray
    active_of_input: np.ndarray
    scale: float
    total_area: float

    @property
    def vertex_count(self) -> int:
        """Number of active vertices."""
        return int(self.vertices.shape[0])

    def to_input(self, values: np.ndarray, fill: float = 0.0) -> np.ndarray:
        """Spread per-active-vertex rows back to the input's indexing.

        Loose input vertices get ``fill``; welded duplicates share a value.
        """
        values = np.asarray(values)
        out = np.full((self.input_vertex_count,) + values.shape[1:], fill, dtype=values.dtype)
        used = self.active_of_input >= 0
        out[used] = values[self.active_of_input[used]]
        return out

    def from_input(self, values: np.ndarray) -> np.ndarray:
        """Restrict per-input-vertex rows to the active vertices.

        A welded vertex takes the value of the first input vertex that maps to it.
        """
        values = np.asarray(values)
        if values.shape[0] != self.input_vertex_count:
            raise InputError(
                f"expected one value per vertex ({self.input_vertex_count}), got {values.shape[0]}"
            )
        first = np.full(self.vertex_count, -1, dtype=np.int64)
        used = np.flatnonzero(self.active_of_input >= 0)
        # reversed assignment leaves the smallest input index for each active vertex
        first[self.active_of_input[used[::-1]]] = used[::-1]
        return values[first]


def triangulate(faces) -> np.ndarray:
    """Split polygons into triangles by fans around their first corner.

    Accepts an (m, 3) integer array, an (m, p) array of p-gons, or a sequence
    of index sequences of mixed lengths (at least 3 corners each).
    """
    if isinstance(faces, np.ndarray) and faces.ndim == 2:
        polys = [faces]
    else:
        faces = list(faces)
        if not faces:
            raise InputError("the mesh has no faces")
        polys = []
        by_size: dict[int, list] = {}
        for face in faces:
            by_size.setdefault(len(face), []).append(face)
        polys = [np.asarray(group) for _, group in sorted(by_size.items())]
    triangles = []
    for poly in polys:
        if poly.size == 0:
            continue
        if poly.ndim != 2 or poly.shape[1] < 3:
            raise InputError("every face needs at least 3 corners")
        if not np.issubdtype(poly.dtype, np.integer):
            if not np.all(np.isfinite(poly)) or np.any(poly != np.round(poly)):
                raise InputError("face indices must be integers")
            poly = poly.astype(np.int64)
        for j in range(1, poly.shape[1] - 1):
            triangles.append(poly[:, [0, j, j + 1]])
    if not triangles:
        raise InputError("the mesh has no faces")
    return np.concatenate(triangles).astype(np.int64)


def triangle_areas(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Area of each triangle: ``|(v1 - v0) x (v2 - v0)| / 2``."""
    v0, v1, v2 = (vertices[faces[:, i]] for i in range(3))
    return 0.5 * np.linalg.norm(np.cross(v1 - v0, v2 - v0), axis=1)


def median_edge_length(vertices: np.ndarray, edges: np.ndarray) -> float:
    """Median of ``|x_a - x_b|`` over the edges (a, b); 0 without edges."""
    if edges.size == 0:
        return 0.0
    return float(np.median(np.linalg.norm(vertices[edges[:, 0]] - vertices[edges[:, 1]], axis=1)))


def weld_index(vertices: np.ndarray) -> np.ndarray:
    """Index of a representative for each vertex; vertices at exactly the same position share one.

    Representatives are numbered in order of first occurrence, so a mesh
    without duplicates gets the identity.
    """
    _, first, inverse = np.unique(vertices, axis=0, return_index=True, return_inverse=True)
    rank = np.empty(first.size, dtype=np.int64)
    rank[np.argsort(first, kind="stable")] = np.arange(first.size)
    return rank[inverse.reshape(-1)]


def prepare_mesh(vertices, faces, *, weld: bool = True) -> PreparedMesh:
    """Validate a mesh and reduce it to its active, area-normalised triangles.

    Steps: check finite (n, 3) coordinates and face indices in range;
    triangulate polygons; optionally weld vertices with identical positions
    (seams of UV-split files); drop triangles with a repeated corner or an
    area below ``DEGENERATE_AREA`` times the largest; keep the vertices still
    used; scale by ``1 / sqrt(total area)`` so the surface has unit area.
    Scaling makes one τ mean the same in millimetres and in metres: the
    eigenvalues scale as 1/area, so ``τ λ`` is scale free.
    """
    vertices = np.asarray(vertices, dtype=np.float64)
    if vertices.ndim != 2 or vertices.shape[1] != 3:
        raise InputError(f"vertices must be an (n, 3) array, got shape {vertices.shape}")
    if vertices.shape[0] == 0:
        raise InputError("the mesh has no vertices")
    if not np.all(np.isfinite(vertices)):
        raise InputError("the mesh has non-finite vertex coordinates (NaN or infinity)")
    triangles = triangulate(faces)
    n = vertices.shape[0]
    if triangles.min() < 0 or triangles.max() >= n:
        raise InputError(f"face indices must lie in [0, {n - 1}]")

    representative = weld_index(vertices) if weld else np.arange(n)
    tri = representative[triangles]
    distinct = (tri[:, 0] != tri[:, 1]) & (tri[:, 1] != tri[:, 2]) & (tri[:, 0] != tri[:, 2])
    tri = tri[distinct]
    # positions of representatives: any member works, they coincide
    rep_pos = np.zeros((representative.max() + 1, 3))
    rep_pos[representative] = vertices
    # areas from coordinates scaled by a power of two near 1 / max|x| (exact), so that
    # neither huge nor tiny units overflow or underflow the squared lengths
    magnitude = float(np.abs(rep_pos).max())
    prescale = 2.0 ** -round(np.log2(magnitude)) if magnitude > 0 else 1.0
    areas = triangle_areas(rep_pos * prescale, tri) if len(tri) else np.zeros(0)
    if len(areas) == 0 or areas.max() <= 0:
        raise InputError("the mesh has no face with non-zero area")
    tri = tri[areas > DEGENERATE_AREA * areas.max()]
    areas = areas[areas > DEGENERATE_AREA * areas.max()]

    used_reps = np.unique(tri)
    active_of_rep = np.full(rep_pos.shape[0], -1, dtype=np.int64)
    active_of_rep[used_reps] = np.arange(used_reps.size)
    scaled_area = float(areas.sum())
    total_area = scaled_area / prescale**2
    scale = prescale / np.sqrt(scaled_area)  # = 1 / sqrt(total_area), without forming it
    return PreparedMesh(
        input_vertex_count=n,
        vertices=rep_pos[used_reps] * scale,
        faces=active_of_rep[tri],
        active_of_input=active_of_rep[representative],
        scale=scale,
        total_area=total_area,
    )
