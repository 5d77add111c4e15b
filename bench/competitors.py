"""The competitors of the paper's Section 5.2, each as formulas on arrays.

Notation: on the source M, Φ_M (n_M × k) are the first k A-orthonormal
eigenfunctions, A_M the lumped mass; on the target N likewise; C (k_N × k_M)
the functional map; F (n_M × R) the functions to approximate / transfer, one
per column; π the point map (``p2p[target_vertex] = source_vertex``).

- **std**: ``f̃ = Φ_M Φ_Mᵀ A_M f`` and the transfer ``Φ_N C Φ_Mᵀ A_M f``.
- **std2**: the same with 2k eigenfunctions and a 2k × 2k map.
- **p2p**: a point map recovered from C (nearest neighbours in the spectral
  embedding, optionally refined by ICP as in the functional-map paper),
  then ``f ∘ π``.
- **prod**: eigenfunctions and products of pairs of them (Nogneng et al.
  2018), coded by (truncated) least squares; the map extends to products as
  ``T(φ_i φ_j) = T(φ_i) T(φ_j)`` with ``T(φ_i) = (Φ_N C)_i``.
- **geod**: geodesic balls of 5 radii around the indicator basis' samples.
- **heat**: heat kernels at 5 time scales around the same samples,
  saturated like the indicator basis (normalised by their maximum and
  binarised at γ).

geod and heat are coded with both rules of the indicator basis (eq. 8
least squares, eq. 9 Batch-OMP, from :mod:`ib_addon.coding`) and transferred
through their Fourier representation: ``Φ_N C Φ_Mᵀ A_M b`` for each atom b,
then saturated again (normalised, binarised at γ) like the indicator basis
(:func:`transferred_atoms`), or left smooth (:func:`smooth_transfer`).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

from ib_addon.basis import gaussian_coefficients, indicators_from_coefficients
from ib_addon.coding import least_squares_coefficients, sparse_coefficients
from ib_addon.errors import InputError
from ib_addon.maps import p2p_from_functional_map

#: ICP iterations refining the point map of **p2p**. None by default: with
#: a ground-truth C on the posed human, ICP lowered the share of exact
#: vertex matches (0.37 → 0.34 at k = 30) and broke rectangular maps.
ICP_ITERATIONS = 0

#: Radii of the **geod** balls, as multiples of the samples' covering radius
#: (a geometric progression of ratio 1.5: 1 to about 5 times the spacing of
#: the samples, the range of the indicator basis' atoms on a human body).
GEODESIC_RADIUS_FACTORS = (1.0, 1.5, 2.25, 3.375, 5.0625)

#: Relative singular-value cut-off of the **prod** least squares (see :func:`mass_least_squares`).
PRODUCT_RCOND = 1e-3

#: Number of time scales of the **heat** kernels.
HEAT_SCALE_COUNT = 5


# -- std / std2 -------------------------------------------------------------


def spectral_coefficients(eigenvectors: np.ndarray, mass: np.ndarray, functions: np.ndarray) -> np.ndarray:
    """Fourier coefficients ``Φᵀ A F`` (k × R)."""
    return eigenvectors.T @ (mass[:, None] * functions)


def std_approximation(eigenvectors: np.ndarray, mass: np.ndarray, functions: np.ndarray) -> np.ndarray:
    """**std**: the projection ``Φ Φᵀ A F`` on the first k eigenfunctions."""
    return eigenvectors @ spectral_coefficients(eigenvectors, mass, functions)


def std_transfer(
    source_eigenvectors: np.ndarray,
    source_mass: np.ndarray,
    target_eigenvectors: np.ndarray,
    functional_map: np.ndarray,
    functions: np.ndarray,
) -> np.ndarray:
    """**std** transfer: ``Φ_N C Φ_Mᵀ A_M F`` (C is k_N × k_M)."""
    k_target, k_source = functional_map.shape
    coefficients = spectral_coefficients(source_eigenvectors[:, :k_source], source_mass, functions)
    return target_eigenvectors[:, :k_target] @ (functional_map @ coefficients)


# -- p2p ----------------------------------------------------------------------


def spectral_point_map(functional_map: np.ndarray, source_eigenvectors: np.ndarray, target_eigenvectors: np.ndarray) -> np.ndarray:
    """**p2p**: ``π(y) = argmin_x ||Φ_N(y) - C Φ_M(x)||``, nearest neighbours in the spectral embedding.

    Uses :func:`ib_addon.maps.p2p_from_functional_map`. When C is taller than
    wide (k_N > k_M), ``C = Q R`` (thin QR) and the same argmin is found in
    k_M dimensions, between ``Qᵀ Φ_N(y)`` and ``R Φ_M(x)``: the part of
    ``Φ_N(y)`` outside the columns of Q adds the same amount for every x.
    """
    k_target, k_source = functional_map.shape
    phi_m = source_eigenvectors[:, :k_source]
    phi_n = target_eigenvectors[:, :k_target]
    if k_target <= k_source:
        return p2p_from_functional_map(functional_map, phi_m, phi_n)
    q, r = np.linalg.qr(functional_map)
    return p2p_from_functional_map(r, phi_m, phi_n @ q)


def icp_point_map(
    functional_map: np.ndarray,
    source_eigenvectors: np.ndarray,
    target_eigenvectors: np.ndarray,
    iterations: int = ICP_ITERATIONS,
) -> np.ndarray:
    """**p2p** with ICP refinement (Ovsjanikov et al. 2012, Section 6.1).

    Start from :func:`spectral_point_map`; each iteration makes C the matrix
    with orthonormal columns closest to the current correspondences,
    ``C = argmin_{CᵀC = I} Σ_y ||Φ_N(y) - C Φ_M(π(y))||² = U Vᵀ`` with
    ``U S Vᵀ`` the SVD of ``Σ_y Φ_N(y) Φ_M(π(y))ᵀ``, and recomputes π from it.
    """
    k_target, k_source = functional_map.shape
    phi_m = source_eigenvectors[:, :k_source]
    phi_n = target_eigenvectors[:, :k_target]
    p2p = spectral_point_map(functional_map, phi_m, phi_n)
    for _ in range(iterations):
        u, _, vt = scipy.linalg.svd(phi_n.T @ phi_m[p2p], full_matrices=False)
        p2p = spectral_point_map(u @ vt, phi_m, phi_n)
    return p2p


def p2p_transfer(functions: np.ndarray, p2p: np.ndarray) -> np.ndarray:
    """**p2p** transfer: ``(f ∘ π)(y) = f(π(y))``."""
    return functions[p2p]


# -- prod ---------------------------------------------------------------------


def product_pairs(k: int) -> list[tuple[int, int]]:
    """Which products of eigenfunctions **prod** adds to the first k: ``φ_i φ_j``, 2 ≤ i ≤ j ≤ d+1.

    d is the largest integer with ``d(d+1)/2 ≤ k``, so about k products join
    the k eigenfunctions and the dictionary has about 2k functions, the
    size of **std2**'s. The constant φ_1 is left out of the products (its
    products are multiples of single eigenfunctions, already present).
    Indices are 0-based in the result: pairs ``(i, j)`` with 1 ≤ i ≤ j ≤ d.
    """
    if k < 1:
        raise InputError(f"k must be at least 1, got {k}")
    d = int((np.sqrt(8 * k + 1) - 1) // 2)
    d = min(d, k - 1)
    return [(i, j) for i in range(1, d + 1) for j in range(i, d + 1)]


def product_dictionary(functions: np.ndarray, pairs) -> np.ndarray:
    """``[ψ_1 … ψ_k, ψ_i ψ_j for (i, j) in pairs]`` (n × (k + |pairs|)).

    On M, ψ = Φ_M; on N, ψ = Φ_N C, the images of the eigenfunctions, so
    each product's image is the product of the images (the map's extension
    to products, Nogneng et al. 2018).
    """
    if not pairs:
        return functions.copy()
    first = np.array([i for i, _ in pairs])
    second = np.array([j for _, j in pairs])
    return np.hstack([functions, functions[:, first] * functions[:, second]])


def mass_least_squares(dictionary: np.ndarray, mass: np.ndarray, functions: np.ndarray, rcond: float = PRODUCT_RCOND) -> np.ndarray:
    """**prod** coefficients: ``α = argmin ||D α - f||_A`` by truncated SVD.

    The columns are scaled to unit A-norm, ``D̂ = √A D N⁻¹``; the minimum-norm
    solution drops the singular values of D̂ below ``rcond`` times the
    largest (LAPACK gelsd), and ``α = N⁻¹ α̂``. Products of low eigenfunctions
    lie almost in the span of the eigenfunctions (condition numbers of
    10⁵–10⁷ at k = 30–90 on a human body): solved exactly, the coefficients
    grow to 10³–10⁵ and the smallest change of the dictionary under the map
    wrecks the transfer; the truncation keeps them bounded.
    """
    root = np.sqrt(mass)[:, None]
    norms = np.sqrt(mass @ dictionary**2)
    norms[norms == 0] = 1.0
    scaled, *_ = scipy.linalg.lstsq(root * dictionary / norms, root * functions, cond=rcond, lapack_driver="gelsd")
    return scaled / norms[:, None]


# -- geod ---------------------------------------------------------------------


def covering_radius(graph, samples) -> float:
    """``max_v min_s d(v, p_s)``: how far the farthest vertex is from the samples."""
    distances = dijkstra(graph, directed=False, indices=np.asarray(samples), min_only=True)
    return float(distances.max())


def geodesic_ball_atoms(graph, samples, radii) -> sp.csc_matrix:
    """**geod** atoms: ``b(v) = [d(p_i, v) ≤ r_j]``, column ``i·t + j`` (n × m·t, 0/1).

    Ordered like the indicator basis (all radii of the first sample, then
    the next); Dijkstra runs are bounded at the largest radius.
    """
    samples = np.asarray(samples, dtype=np.int64)
    radii = np.asarray(radii, dtype=np.float64)
    distances = dijkstra(graph, directed=False, indices=samples, limit=float(radii.max()))
    inside = distances[:, None, :] <= radii[None, :, None]  # (m, t, n)
    atoms = sp.csr_matrix(inside.reshape(-1, distances.shape[1]).astype(np.float64))
    return atoms.T.tocsc()


def geodesic_radii(graph, samples, factors=GEODESIC_RADIUS_FACTORS) -> np.ndarray:
    """The **geod** radii: ``factors`` times the covering radius of the samples."""
    return covering_radius(graph, samples) * np.asarray(factors, dtype=np.float64)


# -- heat ---------------------------------------------------------------------


def heat_scales(eigenvalues: np.ndarray, count: int = HEAT_SCALE_COUNT) -> np.ndarray:
    """Time scales of **heat**: ``count`` values log-spaced in ``[4 ln 10 / λ_k, 4 ln 10 / λ_2]``.

    The range of the heat kernel signature (Sun, Ovsjanikov, Guibas 2009):
    at ``t = 4 ln 10 / λ`` the factor ``e^{-tλ}`` is 10⁻⁴, so the shortest
    time is the finest the k eigenpairs resolve and the longest reaches the
    whole shape. λ_2 is the smallest eigenvalue above ``1e-8 λ_k`` (the
    first non-zero one).
    """
    largest = float(eigenvalues[-1])
    positive = eigenvalues[eigenvalues > 1e-8 * largest]
    if largest <= 0 or positive.size == 0:
        raise InputError("heat scales need at least one non-zero eigenvalue")
    smallest = float(positive[0])
    scale = 4.0 * np.log(10.0)
    return np.geomspace(scale / largest, scale / smallest, count)


def heat_atoms(eigenvalues: np.ndarray, eigenvectors: np.ndarray, samples, scales, gamma: float) -> sp.csc_matrix:
    """**heat** atoms: saturated heat kernels ``[h_t(p, ·) / max h_t(p, ·) > γ]``.

    ``h_t(p, ·) = Σ_l e^{-t(λ_l - λ_1)} φ_l(p) φ_l`` is eq. 7 with the
    spectral Gaussian of eq. 6 at τ = t (the heat kernel up to the factor
    ``e^{tλ_1}``, which the normalisation removes); the saturation is the
    indicator basis' binarisation. Column ``i·t + j`` is sample i, scale j.
    """
    coefficients = gaussian_coefficients(eigenvalues, eigenvectors, samples, scales)
    return indicators_from_coefficients(eigenvectors, coefficients, gamma)


# -- coding and transfer of atom dictionaries (geod, heat) ---------------------


def distinct_atoms(atoms) -> tuple[sp.csc_matrix, np.ndarray]:
    """Identical columns merged: ``(U, group)`` with ``B = U[:, group]``.

    U keeps B's order of first appearance; ``group[j]`` is the column of U
    equal to column j of B.
    """
    csc = sp.csc_matrix(atoms, copy=True)
    csc.sum_duplicates()
    csc.sort_indices()
    seen: dict[bytes, int] = {}
    first, group = [], np.empty(csc.shape[1], dtype=np.int64)
    for j in range(csc.shape[1]):
        lo, hi = csc.indptr[j], csc.indptr[j + 1]
        key = csc.indices[lo:hi].tobytes() + csc.data[lo:hi].tobytes()
        if key not in seen:
            seen[key] = len(first)
            first.append(j)
        group[j] = seen[key]
    return csc[:, np.asarray(first, dtype=np.int64)], group


class Dictionary:
    """An atom dictionary B (n × q, the geod or heat atoms) kept as its distinct atoms.

    ``atoms`` is U with ``B = U[:, group]``, ``counts[u]`` the copies of atom
    u, ``size`` = q. Coefficients are returned merged onto U (β with
    ``B α = U β``, ``β_u = Σ_{j: group[j] = u} α_j``), so approximations are
    ``U β`` and transfers ``U_N β``, U_N the images of U: B's copies have
    identical images, so this is the same as ``B_N α``. Wide atoms repeat a
    lot (the longest heat scales saturate to the whole surface), and every
    product with U is cheaper than with B.
    """

    def __init__(self, atoms):
        self.size = int(atoms.shape[1])
        self.atoms, group = distinct_atoms(atoms)
        self.counts = np.bincount(group, minlength=self.atoms.shape[1]).astype(np.float64)

    def coefficients(self, mass: np.ndarray, functions: np.ndarray, method: str, rho: float) -> np.ndarray:
        """β of B's coefficients α under the indicator basis' rules, exactly (distinct atoms × R).

        - ``"lstsq"``, eq. 8 (:func:`ib_addon.coding.least_squares_coefficients`):
          ``B = Ũ E`` with ``Ũ = U diag(√m)`` and E with orthonormal rows, so
          ``(BᵀAB)⁺ BᵀA f = Eᵀ (ŨᵀAŨ)⁺ ŨᵀA f`` (same non-zero eigenvalues, same
          cut-off): each of the m_u copies of u gets ``γ_u / √m_u``, γ the
          minimum-norm solution on Ũ, and ``β_u = √m_u γ_u``;
        - ``"sparse"``, eq. 9 (:func:`ib_addon.coding.sparse_coefficients`):
          Batch-OMP scores identical atoms identically, takes the first and
          rejects its copies as dependent, so the pursuit on U with ρ scaled by
          ``q_U / q`` (the same price ρ‖f‖²/q of one atom) gives β.
        """
        if method == "lstsq":
            root = np.sqrt(self.counts)
            return root[:, None] * least_squares_coefficients(self.atoms @ sp.diags(root), mass, functions)
        if method == "sparse":
            return sparse_coefficients(self.atoms, mass, functions, rho * self.atoms.shape[1] / self.size)
        raise InputError(f"unknown coefficient method {method!r} (sparse or lstsq)")


def fourier_coefficients(atoms, eigenvectors: np.ndarray, mass: np.ndarray) -> np.ndarray:
    """Fourier representation of the atoms, ``Φ_Mᵀ A_M B`` (k × q); C times it is their image on N."""
    return np.asarray(atoms.T @ (mass[:, None] * eigenvectors)).T


def transferred_atoms(target_eigenvectors: np.ndarray, coefficients: np.ndarray, gamma: float) -> sp.csc_matrix:
    """Saturated atoms on N: ``Φ_N c`` normalised by its max |·| and binarised at γ (sparse 0/1).

    The indicator basis' own rule (Alg. 1) applied to the mapped atoms.
    """
    return indicators_from_coefficients(target_eigenvectors[:, : coefficients.shape[0]], coefficients, gamma)


def smooth_transfer(target_eigenvectors: np.ndarray, coefficients: np.ndarray, alpha: np.ndarray) -> np.ndarray:
    """Transfer without saturation: ``Σ_j α_j Φ_N c_j = Φ_N (c α)``.

    With ``c = C Φ_Mᵀ A_M B`` this is ``Φ_N C Φ_Mᵀ A_M (B α)``: the **std**
    transfer of the dictionary's approximation ``B α``.
    """
    return target_eigenvectors[:, : coefficients.shape[0]] @ (coefficients @ alpha)
