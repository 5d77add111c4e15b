"""Scan noise smoothed away for the intrinsic estimate: a rough scan mapped as the smooth body it samples.

Noise on a scan (vertices moved by a few millimetres along the normal)
leaves the body's shape but roughens every triangle; the cotangent
Laplacian and the wave kernel signatures see the roughness, and the first
point map suffers (``bench bodies``, a woman with 2 mm of noise along the
normal: 0.896 of the first map's parts right against 0.972 without the
noise). Roughness is measured by the median dihedral angle between
neighbouring triangles (:func:`roughness`: about 8° on the bundled body's
subjects, 28° with that noise); a side more than ``ROUGH_RATIO`` times as
rough as the other is smoothed (:func:`taubin_smoothed`) before the
estimate. Only the estimate sees the smoothed vertices: the vertex indices
are the same, and the map is read on the shape as given.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..shape import Shape

#: A side whose median dihedral angle is more than this many times the other side's is smoothed.
ROUGH_RATIO = 2.0
#: Taubin smoothing: steps ``x ← x + λ L x`` then ``x ← x + μ L x``, this many pairs.
TAUBIN_STEPS = 10
TAUBIN_LAMBDA = 0.5
TAUBIN_MU = -0.53


def roughness(vertices: np.ndarray, faces: np.ndarray) -> float:
    """The median over interior edges of the angle (degrees) between the two triangles' normals,
    ``θ_e = arccos(n_a · n_b)``."""
    normals = np.cross(vertices[faces[:, 1]] - vertices[faces[:, 0]], vertices[faces[:, 2]] - vertices[faces[:, 0]])
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-300)
    half = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2).astype(np.int64)
    owner = np.repeat(np.arange(len(faces)), 3)
    key = np.minimum(half[:, 0], half[:, 1]) * len(vertices) + np.maximum(half[:, 0], half[:, 1])
    order = np.argsort(key, kind="stable")
    pairs = np.flatnonzero(key[order][1:] == key[order][:-1])
    if pairs.size == 0:
        return 0.0
    a, b = owner[order[pairs]], owner[order[pairs + 1]]
    cosine = np.clip(np.einsum("ij,ij->i", normals[a], normals[b]), -1.0, 1.0)
    return float(np.degrees(np.median(np.arccos(cosine))))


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


def smoothed_sides(source: Shape, target: Shape) -> tuple[Shape | None, Shape | None]:
    """The rougher side smoothed (:func:`taubin_smoothed`, a new shape with the same vertex indices) when it is
    more than ``ROUGH_RATIO`` times as rough (:func:`roughness`) as the other, else None for it."""
    rough_source = roughness(source.mesh.vertices, source.mesh.faces)
    rough_target = roughness(target.mesh.vertices, target.mesh.faces)
    smooth = lambda shape: Shape(taubin_smoothed(shape.mesh.vertices, shape.mesh.faces), shape.mesh.faces, weld=False)
    if rough_target > ROUGH_RATIO * rough_source:
        return None, smooth(target)
    if rough_source > ROUGH_RATIO * rough_target:
        return smooth(source), None
    return None, None
