"""A vertex-to-vertex point map refined to points inside the source's triangles.

The intrinsic estimate matches each target vertex y to the source vertex x
whose embedding ``g_x = (Φ_M Cᵀ)_x`` is nearest to ``e_y = Φ_N(y)``. A
finer target than the source, or one that samples the surface elsewhere
(a remesh), then lands on the source's vertices only, and a pull-back of
soft weights through it is piecewise constant. Here each y moves to the
nearest point of the embedded source surface among the triangles around
its matched vertex, a barycentric point (λ_a, λ_b, λ_c) of a triangle
(a, b, c):

    min_λ |e_y - λ_a g_a - λ_b g_b - λ_c g_c|²,  λ ≥ 0,  λ_a + λ_b + λ_c = 1.

With ``H`` the 3 × 3 Gram matrix of the corners' embeddings and
``d = (e_y·g_a, e_y·g_b, e_y·g_c)`` this is ``min λᵀHλ - 2 dᵀλ``: per
triangle, the unconstrained minimum if it lies inside, else the best point
of the three edges. Only the products d are per target vertex, so the
cost is 3 k products per (target vertex, triangle), in blocks.

Beyond the paper; used for the pull-back of the output rules
(``ib_addon.output_rules``) after the intrinsic estimate.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

#: (target vertex, triangle) pairs refined per block (memory: pairs × 3 × k floats).
BLOCK_PAIRS = 32_768


def incident_triangles(faces: np.ndarray, vertex_count: int) -> sp.csr_matrix:
    """Vertex × triangle incidence (CSR): row v lists the triangles around v."""
    faces = np.asarray(faces, dtype=np.int64)
    triangles = np.repeat(np.arange(faces.shape[0]), 3)
    return sp.csr_matrix(
        (np.ones(faces.size, dtype=np.int8), (faces.ravel(), triangles)), shape=(vertex_count, faces.shape[0])
    )


def corner_grams(embedding: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Per triangle (a, b, c), the Gram entries (g_a·g_a, g_a·g_b, g_a·g_c, g_b·g_b, g_b·g_c, g_c·g_c) (F × 6)."""
    out = np.empty((faces.shape[0], 6))
    for start in range(0, faces.shape[0], BLOCK_PAIRS):
        block = faces[start : start + BLOCK_PAIRS]
        a, b, c = (embedding[block[:, j]] for j in range(3))
        for column, (p, q) in enumerate(((a, a), (a, b), (a, c), (b, b), (b, c), (c, c))):
            out[start : start + block.shape[0], column] = np.einsum("ij,ij->i", p, q)
    return out


def best_on_triangles(grams: np.ndarray, products: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For arrays of (target vertex, triangle) pairs: the minimising λ (… × 3) and the value ``λᵀHλ - 2 dᵀλ``.

    ``grams`` (… × 6) from :func:`corner_grams`, ``products`` (… × 3) the d.
    Candidates: the unconstrained minimum in the triangle's plane when all
    its λ ≥ 0, and the clamped minimum on each edge (which covers the corners).
    """
    haa, hab, hac, hbb, hbc, hcc = np.moveaxis(grams, -1, 0)
    da, db, dc = np.moveaxis(products, -1, 0)
    tiny = np.finfo(float).tiny

    def value(la, lb, lc):
        quadratic = la * la * haa + lb * lb * hbb + lc * lc * hcc + 2 * (la * lb * hab + la * lc * hac + lb * lc * hbc)
        return quadratic - 2 * (la * da + lb * db + lc * dc)

    # interior: λ = (1 - u - v, u, v), normal equations of the edges e1 = b - a, e2 = c - a
    a11 = hbb - 2 * hab + haa
    a22 = hcc - 2 * hac + haa
    a12 = hbc - hab - hac + haa
    r1 = (db - da) - (hab - haa)
    r2 = (dc - da) - (hac - haa)
    det = a11 * a22 - a12 * a12
    safe = np.abs(det) > 1e-12 * np.maximum(a11 * a22, tiny)
    u = np.where(safe, (a22 * r1 - a12 * r2) / np.where(safe, det, 1.0), -1.0)
    v = np.where(safe, (a11 * r2 - a12 * r1) / np.where(safe, det, 1.0), -1.0)
    candidates = [(1 - u - v, u, v, (u >= 0) & (v >= 0) & (u + v <= 1))]
    # edges a→b, a→c, b→c, each clamped to its ends
    t = np.clip(r1 / np.maximum(a11, tiny), 0, 1)
    candidates.append((1 - t, t, 0 * t, None))
    t = np.clip(r2 / np.maximum(a22, tiny), 0, 1)
    candidates.append((1 - t, 0 * t, t, None))
    a33 = hcc - 2 * hbc + hbb
    r3 = (dc - db) - (hbc - hbb)
    t = np.clip(r3 / np.maximum(a33, tiny), 0, 1)
    candidates.append((0 * t, 1 - t, t, None))
    best_value = np.full(da.shape, np.inf)
    best = np.zeros(da.shape + (3,))
    for la, lb, lc, valid in candidates:
        score = value(la, lb, lc)
        if valid is not None:
            score = np.where(valid, score, np.inf)
        better = score < best_value
        best_value = np.where(better, score, best_value)
        best[better] = np.stack([la, lb, lc], axis=-1)[better]
    return best, best_value


def refine_to_triangles(
    source_embedding: np.ndarray, target_embedding: np.ndarray, source_faces: np.ndarray, p2p: np.ndarray
) -> sp.csr_matrix:
    """The barycentric pull-back Π (n_N × n_M) of the refined map (module docstring).

    ``p2p[y]`` is y's matched source vertex (active indices); the result
    keeps y's point at least as near in the embedding as that vertex
    (a corner of its triangles is a candidate). A target vertex whose match
    has no triangle keeps the vertex. Work goes in blocks of whole target
    vertices with at most about ``BLOCK_PAIRS`` (vertex, triangle) pairs.
    """
    faces = np.asarray(source_faces, dtype=np.int64)
    p2p = np.asarray(p2p, dtype=np.int64)
    n_source, n_target = source_embedding.shape[0], target_embedding.shape[0]
    incidence = incident_triangles(faces, n_source)
    grams = corner_grams(source_embedding, faces)
    counts = np.diff(incidence.indptr)[p2p]
    ends = np.cumsum(counts)
    rows, columns, weights = [np.flatnonzero(counts == 0)], [p2p[counts == 0]], [np.ones(int(np.sum(counts == 0)))]
    start = 0
    while start < n_target:
        done = ends[start - 1] if start else 0
        stop = max(start + 1, int(np.searchsorted(ends, done + BLOCK_PAIRS, side="right")))
        stop = min(stop, n_target)
        block_counts = counts[start:stop]
        total = int(block_counts.sum())
        if total:
            owner = np.repeat(np.arange(start, stop), block_counts)
            offsets = np.arange(total) - np.repeat(np.cumsum(block_counts) - block_counts, block_counts)
            triangles = incidence.indices[np.repeat(incidence.indptr[p2p[start:stop]], block_counts) + offsets]
            corners = faces[triangles]  # (pairs × 3)
            products = np.einsum("pk,pck->pc", target_embedding[owner], source_embedding[corners])
            lam, score = best_on_triangles(grams[triangles], products)
            order = np.lexsort((score, owner))  # by target vertex, best first
            first = order[np.concatenate([[True], owner[order][1:] != owner[order][:-1]])]
            rows.append(np.repeat(owner[first], 3))
            columns.append(corners[first].ravel())
            weights.append(lam[first].ravel())
        start = stop
    matrix = sp.csr_matrix(
        (np.concatenate(weights), (np.concatenate(rows), np.concatenate(columns))), shape=(n_target, n_source)
    )
    matrix.sum_duplicates()
    return matrix
