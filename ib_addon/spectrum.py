"""The first k eigenpairs of the Laplace–Beltrami operator (Section 3)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .eigensolvers import NotConverged, block_lanczos, interior_block_lanczos
from .errors import InputError
from .pieces import Pieces, connected_pieces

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

#: A connected piece with less than this share of the mesh's area is left out
#: of the spectrum (:func:`spectral_vertices`). By Weyl's law (λ_j ≈ 4π j / area)
#: such a piece hosts about ``share · k`` of the first k eigenfunctions: below
#: 1 / k (1 % for the default k = 100) only its constant, which would take one
#: of the k slots and add nothing but the piece's indicator. A mesh with eyes,
#: teeth or joint helpers as pieces of their own (the MakeHuman base mesh has
#: 153 besides the body) would otherwise spend all k eigenpairs on constants.
#: The share is fixed rather than 1 / k so that a spectrum computed for one k,
#: truncated, is the spectrum for a smaller k (:meth:`Shape.spectrum`).
SMALL_PIECE_SHARE = 0.01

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

    def left_out(self) -> np.ndarray:
        """Vertices on which every eigenfunction is zero: the small pieces :func:`spectral_vertices` left out."""
        return np.flatnonzero(~np.any(self.eigenvectors != 0, axis=1))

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


def spectral_vertices(stiffness: sp.spmatrix, mass: np.ndarray, k: int, pieces: Pieces | None = None) -> np.ndarray | None:
    """The vertices the spectrum is taken on, or None for all of them.

    W is block diagonal over the connected pieces, so its eigenpairs are
    those of each piece, extended by zero. A piece P with area
    ``Σ_{v∈P} a_v < SMALL_PIECE_SHARE · Σ_v a_v`` is left out (its rows of Φ
    are zero; the indicator basis gives it an atom of its own). All pieces
    are kept when none is small, when all are, and when the kept ones have
    no more than k vertices. ``pieces`` are the mesh's own
    (:attr:`Shape.pieces`); without them W's sparsity graph gives them.
    """
    pieces = connected_pieces(stiffness) if pieces is None else pieces
    labels = pieces.label
    area = pieces.areas(mass)
    small = area < SMALL_PIECE_SHARE * area.sum()
    if not small.any() or small.all():
        return None
    kept = np.flatnonzero(~small[labels])
    return kept if kept.size > k else None


def check_k(vertex_count: int, k: int, label: str) -> None:
    """k eigenpairs need more vertices than k: ``k < n`` (``label`` names the mesh in the message)."""
    if k >= vertex_count:
        raise InputError(f"k ({k}) must be smaller than the {label}'s vertex count ({vertex_count})")


def laplacian_spectrum(
    stiffness: sp.spmatrix, mass: np.ndarray, k: int, method: str = "auto", progress=None, pieces: Pieces | None = None
) -> Spectrum:
    """Solve ``W φ = λ A φ`` for the k smallest eigenvalues.

    On a mesh in several pieces, pieces with less than ``SMALL_PIECE_SHARE``
    of the area are left out (:func:`spectral_vertices`): the pencil is
    solved on the other pieces' vertices and the eigenvectors are zero on
    the small ones (:meth:`Spectrum.left_out`); ``pieces``, when given,
    are the mesh's connected pieces (:mod:`ib_addon.pieces`).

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
    kept = spectral_vertices(stiffness, mass, k, pieces)
    if kept is not None:
        part = laplacian_spectrum(sp.csr_matrix(stiffness)[kept][:, kept], mass[kept], k, method, progress)
        vectors = np.zeros((n, k), order="F")
        vectors[kept] = part.eigenvectors
        return Spectrum(part.eigenvalues, vectors)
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
