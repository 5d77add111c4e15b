"""The first k eigenpairs of the Laplace–Beltrami operator (Section 3)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .eigensolvers import NotConverged, block_lanczos, interior_block_lanczos
from .errors import InputError

#: Up to this many vertices ``method="auto"`` uses the dense generalised
#: eigensolver, and interior-shift block Lanczos above: on the bundled human
#: that is 1.5–2× faster than ARPACK at 1K–7K vertices and 3.2× at 13K, with
#: eigenvalues within 2·10⁻⁹ (relative) and eigenspaces within 0.005 degrees
#: (``bench spectrum``, docs/performance.md). ``method="arpack"`` keeps the
#: exact solver.
DENSE_LIMIT = 600

#: ``method="auto"`` uses block Lanczos while its largest Krylov space (6 k
#: vectors) fits the mesh, ``KRYLOV_ROOM · k ≤ n``, and ARPACK for a larger k
#: (block Lanczos did not converge for k = 650 of 701 vertices).
KRYLOV_ROOM = 6

#: Shift-invert point σ for unit-area meshes, whose λ_2 is of order 10.
SHIFT = -1e-2

#: Solvers of :func:`laplacian_spectrum`.
METHODS = ("auto", "dense", "arpack", "block-lanczos", "interior-lanczos")


@dataclass(frozen=True)
class Spectrum:
    """Eigenvalues λ_1 ≤ … ≤ λ_k and A-orthonormal eigenfunctions Φ (n × k)."""

    eigenvalues: np.ndarray
    eigenvectors: np.ndarray

    @property
    def k(self) -> int:
        return int(self.eigenvalues.size)

    def truncated(self, k: int) -> "Spectrum":
        """The first k eigenpairs."""
        if k > self.k:
            raise InputError(f"only {self.k} eigenpairs are available, {k} were asked for")
        return Spectrum(self.eigenvalues[:k], self.eigenvectors[:, :k])


def fix_signs(eigenvectors: np.ndarray) -> np.ndarray:
    """Deterministic signs: in each column, the first entry whose magnitude is
    within a relative 1e-6 of the largest is made positive.

    The tolerance makes the choice the same for solvers that agree to about
    six digits, even when two entries are (nearly) tied for the largest.
    Columns are read one at a time (contiguous in the solvers' Fortran
    order), which avoids n × k temporaries.
    """
    signs = np.ones(eigenvectors.shape[1])
    for column in range(eigenvectors.shape[1]):
        magnitude = np.abs(eigenvectors[:, column])
        row = int(np.argmax(magnitude >= (1.0 - 1e-6) * magnitude.max()))
        if eigenvectors[row, column] < 0:
            signs[column] = -1.0
    return eigenvectors * signs


def select_method(vertex_count: int, method: str = "auto", k: int = 1) -> str:
    """The solver ``method="auto"`` stands for, for k eigenpairs: dense up to
    ``DENSE_LIMIT`` vertices, interior-shift block Lanczos above while
    ``KRYLOV_ROOM · k ≤ n``, ARPACK for a larger k; other values are
    returned as they are after validation."""
    if method not in METHODS:
        raise InputError(f"unknown eigensolver {method!r} (one of {', '.join(METHODS)})")
    if method != "auto":
        return method
    if vertex_count <= DENSE_LIMIT:
        return "dense"
    return "interior-lanczos" if KRYLOV_ROOM * k <= vertex_count else "arpack"


def laplacian_spectrum(
    stiffness: sp.spmatrix, mass: np.ndarray, k: int, method: str = "auto", progress=None
) -> Spectrum:
    """Solve ``W φ = λ A φ`` for the k smallest eigenvalues.

    Returns eigenvalues in increasing order (clipped at 0) and eigenvectors
    normalised so that ``Φᵀ A Φ = I``, with signs fixed by :func:`fix_signs`.
    Solvers (``method``, see :func:`select_method`): ``"dense"``, the dense
    generalised eigensolver; ``"arpack"``, shift-invert Lanczos (``eigsh``
    with σ slightly below 0 so ``W - σA`` is positive definite even with
    several components) from a fixed start vector; ``"block-lanczos"``,
    the same shift-invert Krylov space built a block at a time
    (:func:`ib_addon.eigensolvers.block_lanczos`), several times faster on
    large meshes; ``"interior-lanczos"``, block Lanczos with the shift in
    the middle of the wanted eigenvalues, stopped at a residual of 10⁻⁴
    (:func:`ib_addon.eigensolvers.interior_block_lanczos`), faster again.
    The first three are exact to rounding; the last agrees with them to
    about 10⁻⁸ in the eigenvalues and 10⁻² degrees in the eigenspaces on
    the benchmark meshes (docs/performance.md). All are deterministic: the
    same input gives the same output. ``progress(fraction)`` is called as
    block Lanczos converges.
    """
    n = stiffness.shape[0]
    if k < 1:
        raise InputError("k must be at least 1")
    if k >= n:
        raise InputError(f"k ({k}) must be smaller than the number of vertices ({n})")
    requested, method = method, select_method(n, method, k)
    if method == "interior-lanczos":
        try:
            values, vectors = interior_block_lanczos(stiffness, mass, k, SHIFT, progress=progress)
        except NotConverged:
            if requested != "auto":
                raise
            method = "arpack"  # the Krylov space ran out of room after all
    if method == "dense":
        values, vectors = scipy.linalg.eigh(
            stiffness.toarray(), np.diag(mass), subset_by_index=[0, k - 1]
        )
    elif method == "arpack":
        start = np.cos(np.arange(n) * 0.7071067811865476 + 0.5) + 1.5
        values, vectors = spla.eigsh(
            stiffness.tocsc(), k=k, M=sp.diags(mass).tocsc(), sigma=SHIFT, which="LM", v0=start
        )
    elif method == "block-lanczos":
        values, vectors = block_lanczos(stiffness, mass, k, SHIFT, progress=progress)
    order = np.argsort(values, kind="stable")
    values = np.maximum(values[order], 0.0)
    if np.any(order != np.arange(k)):
        vectors = vectors[:, order]
    # re-normalise in the mass inner product (the solvers return A-orthonormal vectors up to rounding)
    norms = np.sqrt(np.einsum("ij,i,ij->j", vectors, mass, vectors))
    vectors = fix_signs(vectors / norms)
    return Spectrum(values, vectors)
