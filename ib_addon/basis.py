"""Spectral Gaussians and the indicator basis (eq. 6–7, Alg. 1), and its transfer (eq. 11–12)."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .errors import InputError

#: Gaussians are evaluated at most this many columns at a time, so the dense
#: working memory is n × BLOCK_COLUMNS whatever the basis size …
BLOCK_COLUMNS = 256

#: … and fewer on large meshes, so one block of float64 values stays under
#: this many bytes (256 MiB: 256 columns up to 131K vertices, 32 at 1M).
BLOCK_BYTES = 256 * 2**20


def block_columns(vertex_count: int) -> int:
    """Columns per block: ``min(BLOCK_COLUMNS, BLOCK_BYTES / (8 n))``, at least 1."""
    return max(1, min(BLOCK_COLUMNS, BLOCK_BYTES // (8 * max(vertex_count, 1))))


def spectral_gaussian(eigenvalues: np.ndarray, tau: float) -> np.ndarray:
    """Eq. 6: the spectral Gaussian ``ĝ_l = exp(-τ (λ_l - λ_1))``, l = 1…k."""
    return np.exp(-tau * (eigenvalues - eigenvalues[0]))


def gaussian_coefficients(eigenvalues: np.ndarray, eigenvectors: np.ndarray, centers: np.ndarray, taus) -> np.ndarray:
    """Spectral coefficients of the spatial Gaussians of eq. 7 (k × q).

    Column ``i·t + j`` holds ``ĝ^{τ_j} ⊙ Φ(p_i)``, the coefficients in Φ of
    the Gaussian ``g_{p_i}^{τ_j} = Σ_l ĝ_l Φ_l(p_i) Φ_l`` (eq. 7), ordered
    like the paper's G: all τ of the first centre, then the next centre.
    """
    at_centers = eigenvectors[np.asarray(centers)]  # (m, k)
    per_tau = [at_centers * spectral_gaussian(eigenvalues, tau)[None, :] for tau in taus]
    stacked = np.stack(per_tau, axis=1)  # (m, t, k)
    return stacked.reshape(-1, eigenvalues.size).T.copy()


def binarize(gaussians: np.ndarray, gamma: float, axis: int = 0, overwrite: bool = False) -> np.ndarray:
    """Alg. 1's post-processing of each Gaussian g: ``b = (|g| / max|g| > γ)``.

    Normalisation by the maximum absolute value, then saturation to 1 above
    γ and removal (0) below. The Gaussians run along ``axis`` (columns by
    default); ``overwrite`` lets ``|g|`` be taken in place.
    """
    magnitude = np.abs(gaussians, out=gaussians if overwrite else None)
    peak = magnitude.max(axis=axis, keepdims=True)
    peak[peak == 0] = 1.0
    return magnitude > gamma * peak


def indicators_from_coefficients(
    eigenvectors: np.ndarray, coefficients: np.ndarray, gamma: float, progress=None
) -> sp.csc_matrix:
    """Evaluate Gaussians ``Φ c`` column block by column block and binarise them.

    Gives the indicator basis as a sparse n × q matrix of 0/1 values: on the
    source ``Φ_M`` with the coefficients of eq. 7 (Alg. 1), on a target
    ``Φ_N`` with ``C`` times them (eq. 11–12). Memory grows with the
    non-zeros, not with n × q. ``progress(fraction)``, if given, is called
    before each block with the share of columns done.

    Each block is evaluated transposed, ``(Φ c_j)ᵀ = c_jᵀ Φᵀ`` one row per
    Gaussian, so the non-zeros of a row come out in vertex order and are the
    compressed columns of the result as they stand (no sort). The products
    are taken in single precision, about twice as fast: the binarisation
    only compares ``|g|`` with ``γ max|g|``, and rounding (relative 1e-7)
    can only flip a value within 1e-7 of that threshold.
    """
    n = eigenvectors.shape[0]
    q = coefficients.shape[1]
    width = block_columns(n)
    rows_of_phi = np.ascontiguousarray(np.asarray(eigenvectors, dtype=np.float32).T)  # k × n
    coefficients_t = np.ascontiguousarray(np.asarray(coefficients, dtype=np.float32).T)  # q × k
    indices, counts = [], []
    for start in range(0, q, width):
        if progress is not None:
            progress(start / q)
        values = coefficients_t[start : start + width] @ rows_of_phi  # (width × n): one Gaussian per row
        inside = binarize(values, gamma, axis=1, overwrite=True)
        counts.append(np.count_nonzero(inside, axis=1))
        indices.append(np.flatnonzero(inside) % n)
    counts = np.concatenate(counts) if counts else np.zeros(0, dtype=np.int64)
    indptr = np.concatenate([[0], np.cumsum(counts)])
    indices = np.concatenate(indices) if indices else np.zeros(0, dtype=np.int64)
    index_type = np.int32 if indices.size < 2**31 and n < 2**31 else np.int64
    return sp.csc_matrix(
        (np.ones(indices.size), indices.astype(index_type), indptr.astype(index_type)), shape=(n, q)
    )


def transfer_coefficients(functional_map: np.ndarray, coefficients: np.ndarray, target_k: int) -> np.ndarray:
    """Eq. 11: the Gaussians' coefficients on the target, ``C [ĝ ⊙ Φ_M(x)]ᵀ``.

    ``C`` is k_N × k_M (rectangular maps allowed); it takes source
    coefficients to target coefficients.
    """
    functional_map = np.asarray(functional_map, dtype=np.float64)
    k_source = coefficients.shape[0]
    if functional_map.ndim != 2 or functional_map.shape[1] != k_source:
        raise InputError(
            f"the functional map must have {k_source} columns (source k), got shape {functional_map.shape}"
        )
    if functional_map.shape[0] != target_k:
        raise InputError(
            f"the functional map must have {target_k} rows (target k), got {functional_map.shape[0]}"
        )
    if not np.all(np.isfinite(functional_map)):
        raise InputError("the functional map has non-finite entries")
    return functional_map @ coefficients
