"""Scan noise smoothed away for the intrinsic estimate: a rough scan mapped as the smooth body it samples.

Noise on a scan (vertices moved by a few millimetres along the normal)
leaves the body's shape but roughens every triangle; the cotangent
Laplacian and the wave kernel signatures see the roughness, and the first
point map suffers (``bench bodies``, a woman with 2 mm of noise along the
normal: 0.896 of the first map's parts right against 0.972 without the
noise). Roughness is measured by the median dihedral angle between
neighbouring triangles (:func:`roughness`: about 8° on the bundled body's
subjects, 28° with that noise). Noise is what a little smoothing
(:func:`taubin_smoothed`) takes away, where a clean mesh's angles are its
curvature at its own resolution and stay: a side whose roughness falls
below ``ROUGH_DROP`` of itself when smoothed is a noisy scan (0.32 with
that noise; 0.81–0.97 on the benchmark's clean, decimated, voxel-remeshed
and clustered bodies), and the estimate sees it smoothed. Only the
estimate does: the vertex indices are the same, and the map is read on
the shape as given.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..shape import Shape

#: A side whose median dihedral angle falls below this share of itself when smoothed is a noisy scan.
ROUGH_DROP = 0.5
#: Taubin smoothing: steps ``x ← x + λ L x`` then ``x ← x + μ L x``, this many pairs.
TAUBIN_STEPS = 10
TAUBIN_LAMBDA = 0.5
TAUBIN_MU = -0.53


def neighbouring_faces(faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The two triangles ``(a, b)`` of every interior edge (an edge of exactly two triangles keeps its first
    two), found once per mesh by sorting the half-edges' codes."""
    half = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2).astype(np.int64)
    owner = np.repeat(np.arange(len(faces)), 3)
    count = int(half.max()) + 1 if half.size else 0
    key = np.minimum(half[:, 0], half[:, 1]) * count + np.maximum(half[:, 0], half[:, 1])
    order = np.argsort(key, kind="stable")
    pairs = np.flatnonzero(key[order][1:] == key[order][:-1])
    return owner[order[pairs]], owner[order[pairs + 1]]


def roughness(vertices: np.ndarray, faces: np.ndarray, neighbours: tuple[np.ndarray, np.ndarray] | None = None) -> float:
    """The median over interior edges of the angle (degrees) between the two triangles' normals,
    ``θ_e = arccos(n_a · n_b)`` (``neighbours``: :func:`neighbouring_faces`, found when not given)."""
    a, b = neighbouring_faces(faces) if neighbours is None else neighbours
    if a.size == 0:
        return 0.0
    normals = np.cross(vertices[faces[:, 1]] - vertices[faces[:, 0]], vertices[faces[:, 2]] - vertices[faces[:, 0]])
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-300)
    cosine = np.clip(np.einsum("ij,ij->i", normals[a], normals[b]), -1.0, 1.0)
    return float(np.degrees(np.arccos(np.median(cosine))))  # arccos decreases: the median angle's cosine


def taubin_smoothed(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Taubin's λ|μ smoothing (1995): ``TAUBIN_STEPS`` pairs of ``x ← x + λ L x``, ``x ← x + μ L x`` with the
    uniform Laplacian ``L x_v = (1/|N(v)|) Σ_{u ∈ N(v)} x_u − x_v``; μ < −λ keeps the body from shrinking."""
    n = len(vertices)
    edges = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    adjacency = sp.coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(n, n)).tocsr()
    adjacency = ((adjacency + adjacency.T) > 0).astype(np.float64)
    degree = np.maximum(np.asarray(adjacency.sum(axis=1)).reshape(-1, 1), 1.0)
    points = np.array(vertices, dtype=np.float64)
    for _ in range(TAUBIN_STEPS):
        for factor in (TAUBIN_LAMBDA, TAUBIN_MU):
            points = points + factor * (adjacency @ points / degree - points)
    return points


def smoothed_if_noisy(shape: Shape) -> Shape | None:
    """The shape smoothed (:func:`taubin_smoothed`; a new shape, the same vertex indices and triangles) when the
    smoothing brings its :func:`roughness` below ``ROUGH_DROP`` of what it was, else None."""
    vertices, faces = shape.mesh.vertices, shape.mesh.faces
    neighbours = neighbouring_faces(faces)
    smoothed = taubin_smoothed(vertices, faces)
    if roughness(smoothed, faces, neighbours) >= ROUGH_DROP * roughness(vertices, faces, neighbours):
        return None
    return Shape(smoothed, faces, weld=False)


def smoothed_sides(source: Shape, target: Shape) -> tuple[Shape | None, Shape | None]:
    """Each side smoothed when it is a noisy scan (:func:`smoothed_if_noisy`), else None for it."""
    return smoothed_if_noisy(source), smoothed_if_noisy(target)
