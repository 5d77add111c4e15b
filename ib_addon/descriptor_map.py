"""A functional map from descriptors: the classic energy, solved in closed form.

For a source M and target N with reduced bases Φ_M (k_M) and Φ_N (k_N), the
map C (k_N × k_M) minimises

    E(C) = w_d ||C A - B||²                                  descriptor preservation
         + w_l Σ_ij (λ^N_i - λ^M_j)² C_ij² / Σ_ij (λ^N_i - λ^M_j)²   Laplacian commutativity
         + w_c Σ_f ||C D^M_f - D^N_f C||²                     descriptor commutativity
         + w_o Σ_f ||C O^M_f - s O^N_f C||²                   orientation (s = +1 keeps it, -1 reverses)

with A = Φ_Mᵀ A_M F_M and B = Φ_Nᵀ A_N F_N the descriptors' coefficients,
D_f = Φᵀ A diag(f) Φ the multiplication operators (Nogneng & Ovsjanikov
2017) and O_f the orientation operators ``g ↦ ⟨n, ∇f × ∇g⟩`` in the reduced
bases (Ren, Poulenard, Wonka, Ovsjanikov 2018). Every term is linear in C, so
E is a quadratic form in vec(C); its normal equations (k_N·k_M unknowns,
900 for k = 30) are assembled from Kronecker products and solved directly.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg


def face_normals_and_areas(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit normals ``(v1-v0)×(v2-v0)/|…|`` (following the winding) and areas of the triangles."""
    cross = np.cross(vertices[faces[:, 1]] - vertices[faces[:, 0]], vertices[faces[:, 2]] - vertices[faces[:, 0]])
    double_area = np.linalg.norm(cross, axis=1)
    return cross / np.maximum(double_area, 1e-300)[:, None], 0.5 * double_area


def face_gradients(vertices: np.ndarray, faces: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Gradients of piecewise-linear functions, one per triangle: (m, 3, p) for values (n, p).

    ``∇f = Σ_c f_c (n × e_c) / (2 area)``, e_c the edge opposite corner c
    oriented along the winding.
    """
    normals, areas = face_normals_and_areas(vertices, faces)
    values = values.reshape(values.shape[0], -1)
    scale = 1.0 / np.maximum(2.0 * areas, 1e-300)
    # rotated[t, d, c]: component d of (n × e_c) / (2 area) on triangle t
    rotated = np.empty((faces.shape[0], 3, 3))
    for c in range(3):
        edge = vertices[faces[:, (c + 2) % 3]] - vertices[faces[:, (c + 1) % 3]]
        rotated[:, :, c] = np.cross(normals, edge) * scale[:, None]
    return np.matmul(rotated, values[faces])  # one 3 × 3 by 3 × p product per triangle


#: Working memory of one block of :func:`multiplication_operators` and
#: :func:`orientation_operators` (block × descriptors × k values), so memory
#: stays linear in the descriptors whatever the mesh size.
OPERATOR_BLOCK_BYTES = 64 * 2**20


def operator_block_rows(descriptor_count: int, k: int) -> int:
    """Vertices or faces per block: ``OPERATOR_BLOCK_BYTES / (8 · p · k)``, at least 1."""
    return max(1, OPERATOR_BLOCK_BYTES // (8 * max(descriptor_count, 1) * max(k, 1)))


def multiplication_operators(eigenvectors: np.ndarray, mass: np.ndarray, descriptors: np.ndarray) -> np.ndarray:
    """``D_f = Φᵀ A diag(f) Φ`` for each descriptor column f: (p, k, k).

    Summed over blocks of vertices as one matrix product per block,
    ``[f_v A_vv Φ_v]ᵀ Φ_v`` with the p scaled copies side by side.
    """
    n, k = eigenvectors.shape
    p = descriptors.shape[1]
    total = np.zeros((p * k, k))
    rows = operator_block_rows(p, k)
    for start in range(0, n, rows):
        part = slice(start, start + rows)
        weighted = mass[part, None] * eigenvectors[part]  # b × k
        scaled = descriptors[part, :, None] * weighted[:, None, :]  # b × p × k
        total += scaled.reshape(-1, p * k).T @ eigenvectors[part]
    return total.reshape(p, k, k)


def orientation_operators(
    vertices: np.ndarray, faces: np.ndarray, eigenvectors: np.ndarray, descriptors: np.ndarray
) -> np.ndarray:
    """``O_f[i, j] = Σ_t area_t · mean_t(φ_i) · ⟨n_t, ∇f_t × ∇φ_j,t⟩`` for each descriptor f: (p, k, k).

    The operator ``g ↦ ⟨n, ∇f × ∇g⟩`` rotates ∇f by 90° in the tangent
    plane, so it flips sign under an orientation-reversing map; with ∇f
    normalised per face (unit length) every descriptor weighs alike. By the
    triple product ``⟨n, a × b⟩ = ⟨b, n × a⟩`` it is the derivative of g
    along ``n × ∇f``. Summed over blocks of triangles.
    """
    k = eigenvectors.shape[1]
    p = descriptors.shape[1]
    total = np.zeros((k, p * k))
    rows = operator_block_rows(p, k)
    for start in range(0, faces.shape[0], rows):
        block = faces[start : start + rows]
        normals, areas = face_normals_and_areas(vertices, block)
        grad_f = face_gradients(vertices, block, descriptors)  # b × 3 × p
        grad_f /= np.maximum(np.linalg.norm(grad_f, axis=1, keepdims=True), 1e-300)
        turned = np.cross(normals[:, :, None], grad_f, axis=1)  # b × 3 × p
        grad_phi = face_gradients(vertices, block, eigenvectors)  # b × 3 × k
        mean_phi = eigenvectors[block].mean(axis=1) * areas[:, None]  # b × k
        # derivative of φ_j along (n × ∇f) per face: b × p × k
        along = np.matmul(turned.transpose(0, 2, 1), grad_phi)
        total += mean_phi.T @ along.reshape(-1, p * k)
    return total.reshape(k, p, k).transpose(1, 0, 2).copy()


def add_identity_kron(quadratic: np.ndarray, k_n: int, matrix: np.ndarray) -> None:
    """Add ``I_{k_N} ⊗ matrix`` (matrix k_M × k_M) to ``quadratic`` in place, only at its nonzero entries."""
    k_m = matrix.shape[0]
    rows_n = np.arange(k_n)
    quadratic.reshape(k_n, k_m, k_n, k_m)[rows_n, :, rows_n, :] += matrix


def add_kron_identity(quadratic: np.ndarray, k_m: int, matrix: np.ndarray) -> None:
    """Add ``matrix ⊗ I_{k_M}`` (matrix k_N × k_N) to ``quadratic`` in place, only at its nonzero entries."""
    k_n = matrix.shape[0]
    rows_m = np.arange(k_m)
    quadratic.reshape(k_n, k_m, k_n, k_m)[:, rows_m, :, rows_m] += matrix


def add_commutator_form(
    quadratic: np.ndarray, xs: np.ndarray, ys: np.ndarray, weight: float, squares: bool = True, cross: float = -1.0,
) -> None:
    """Add ``weight`` times the quadratic form of ``Σ_f ||C X_f - Y_f C||²`` in row-major vec(C) to ``quadratic``, in place.

    With ``M_f = I ⊗ X_fᵀ - Y_f ⊗ I``,
    ``Σ_f M_fᵀ M_f = I ⊗ Σ X_f X_fᵀ + Σ Y_fᵀ Y_f ⊗ I - Σ (Y_f ⊗ X_f + Y_fᵀ ⊗ X_fᵀ)``:
    the first two terms (the *squares*, added when ``squares``) and the last
    (the *cross* term) times ``-cross``. Commuting with Y is ``cross = -1``,
    commuting with -Y (anti-commuting) ``cross = +1``, and ``cross = 0``
    leaves it out. The sums over f are formed before any Kronecker product,
    ``Σ_f Y_f ⊗ X_f`` as one matrix product, and every Kronecker product is
    added where its entries lie (``quadratic`` seen as k_N × k_M × k_N × k_M),
    so the cost hardly grows with the number of operators and no dense
    temporary of the form's size is made but the cross term's.
    """
    k_m, k_n = xs.shape[1], ys.shape[1]
    if squares:
        add_identity_kron(quadratic, k_n, weight * np.einsum("fij,fkj->ik", xs, xs))  # I ⊗ Σ X Xᵀ
        add_kron_identity(quadratic, k_m, weight * np.einsum("fji,fjk->ik", ys, ys))  # Σ YᵀY ⊗ I
    if cross:
        blocks = quadratic.reshape(k_n, k_m, k_n, k_m)  # entry ((i, k), (j, l)) at [i, k, j, l]
        # Σ_f Y_f[i, j] X_f[k, l] at ((i, k), (j, l)), and its transpose
        outer = (ys.reshape(ys.shape[0], -1).T @ xs.reshape(xs.shape[0], -1)).reshape(k_n, k_n, k_m, k_m)
        outer *= cross * weight
        blocks += outer.transpose(0, 2, 1, 3)
        blocks += outer.transpose(1, 3, 0, 2)


def commutator_at(xs: np.ndarray, ys: np.ndarray, functional_map: np.ndarray) -> tuple[float, float]:
    """``Σ_f ||C X_f - Y_f C||²`` and its squares' part ``Σ_f ||C X_f||² + ||Y_f C||²`` at one map C
    (:func:`add_commutator_form`'s form there), from k × k products."""
    left = np.einsum("ij,fjk->fik", functional_map, xs)
    right = np.einsum("fij,jk->fik", ys, functional_map)
    return float(np.sum((left - right) ** 2)), float(np.sum(left**2) + np.sum(right**2))


#: The orientation operators count as commuting at ``C = I`` when
#: ``‖O_M - O_N‖²`` summed is below this share of ``‖O_M‖² + ‖O_N‖²``.
COMMUTING_AT_IDENTITY = 1e-9


def descriptor_map_energy(
    source_descriptors: np.ndarray,
    target_descriptors: np.ndarray,
    source_eigenvalues: np.ndarray,
    target_eigenvalues: np.ndarray,
    source_multiplications: np.ndarray,
    target_multiplications: np.ndarray,
    source_orientations: np.ndarray,
    target_orientations: np.ndarray,
    weights: tuple[float, float, float, float] = (1e-1, 1e-3, 1.0, 1.0),
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The quadratic form of E(C) (module docstring): ``E = vᵀ Q v - 2 rᵀ v + const``, v = vec(C).

    Returns ``(Q_preserving, Q_reversing, r)``: the orientation term
    enters with its own weight ``w_o`` times a scale chosen so that at
    ``C = I`` it weighs as much as the other terms together; that makes
    ``w_o`` independent of how strong the descriptors' gradients are.
    When the orientation operators commute at ``C = I`` (a shape mapped
    onto itself, where every term vanishes there and that ratio is
    rounding noise over rounding noise), the scale balances the two
    quadratic forms' traces instead, ``tr Q_others / tr Q_orientation``.
    """
    w_d, w_l, w_c, w_o = weights
    k_m, k_n = source_descriptors.shape[0], target_descriptors.shape[0]
    size = k_n * k_m
    # descriptor term: vec(C A) = (I ⊗ Aᵀ) vec(C); Gram I ⊗ A Aᵀ, right side vec(B Aᵀ)
    normal = np.zeros((size, size))
    add_identity_kron(normal, k_n, w_d * (source_descriptors @ source_descriptors.T))
    rhs = w_d * (target_descriptors @ source_descriptors.T).reshape(-1)
    gaps = (target_eigenvalues[:, None] - source_eigenvalues[None, :]) ** 2
    normal[np.diag_indices(size)] += w_l * (gaps / max(gaps.sum(), 1e-300)).reshape(-1)
    if w_c > 0 and len(source_multiplications):
        add_commutator_form(normal, source_multiplications, target_multiplications, w_c)
    if not (w_o > 0 and len(source_orientations)):
        return normal, normal.copy(), rhs
    identity = np.eye(k_n, k_m)
    on_identity = np.flatnonzero(identity.reshape(-1))
    others = normal[np.ix_(on_identity, on_identity)].sum() - 2 * rhs[on_identity].sum() + w_d * np.sum(target_descriptors**2)
    at_identity, squares_at_identity = commutator_at(source_orientations, target_orientations, identity)
    if at_identity > COMMUTING_AT_IDENTITY * squares_at_identity:
        scale = w_o * others / at_identity
    else:
        squares_trace = k_n * np.sum(source_orientations**2) + k_m * np.sum(target_orientations**2)
        scale = w_o * np.trace(normal) / max(squares_trace, 1e-300)
    add_commutator_form(normal, source_orientations, target_orientations, scale, cross=0.0)
    reversing = normal.copy()
    add_commutator_form(normal, source_orientations, target_orientations, scale, squares=False, cross=-1.0)
    add_commutator_form(reversing, source_orientations, target_orientations, scale, squares=False, cross=1.0)
    return normal, reversing, rhs


def minimise(quadratic: np.ndarray, rhs: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """``argmin vᵀ Q v - 2 rᵀ v``: solve ``Q v = r`` (a tiny ridge keeps Q invertible), reshaped to C.

    Q is a sum of Gram matrices, symmetric positive definite with the ridge:
    a Cholesky factorisation (half the work of LU: 44 ms against 78 ms for
    k₀ = 40, 1600 unknowns, one thread), LU where it finds Q not positive.
    The factorisation works on one copy of Q, handed to LAPACK as its
    (Fortran-ordered) transpose, the same matrix.
    """
    try:
        factor = scipy.linalg.cho_factor(ridged(quadratic).T, overwrite_a=True, check_finite=False)
    except np.linalg.LinAlgError:  # the factorisation overwrote its copy: a new one
        return np.linalg.solve(ridged(quadratic), rhs).reshape(shape)
    return scipy.linalg.cho_solve(factor, rhs, check_finite=False).reshape(shape)


def ridged(quadratic: np.ndarray) -> np.ndarray:
    """A copy of Q with ``10⁻¹⁰ · tr Q / n`` added to its diagonal (:func:`minimise`'s ridge)."""
    q = quadratic.copy()
    q[np.diag_indices(q.shape[0])] += 1e-10 * max(np.trace(q) / q.shape[0], 1e-300)
    return q


def solve_descriptor_maps(
    source_descriptors: np.ndarray,
    target_descriptors: np.ndarray,
    source_eigenvalues: np.ndarray,
    target_eigenvalues: np.ndarray,
    source_multiplications: np.ndarray,
    target_multiplications: np.ndarray,
    source_orientations: np.ndarray,
    target_orientations: np.ndarray,
    weights: tuple[float, float, float, float] = (1e-1, 1e-3, 1.0, 1.0),
) -> tuple[np.ndarray, np.ndarray]:
    """The minimisers of E(C) with the orientation-preserving and with the -reversing term.

    ``source_descriptors`` A (k_M × p) and ``target_descriptors`` B (k_N × p)
    are coefficients; operators are stacks (p', k, k); ``weights`` are
    (w_d, w_l, w_c, w_o). Returns two maps C (k_N × k_M).
    """
    preserving, reversing, rhs = descriptor_map_energy(
        source_descriptors, target_descriptors, source_eigenvalues, target_eigenvalues,
        source_multiplications, target_multiplications, source_orientations, target_orientations, weights,
    )
    shape = (target_descriptors.shape[0], source_descriptors.shape[0])
    return minimise(preserving, rhs, shape), minimise(reversing, rhs, shape)
