"""Shift-invert block Lanczos for ``W φ = λ A φ`` on large meshes.

ARPACK (``scipy.sparse.linalg.eigsh``) spends most of its time at 10⁵
vertices and more in single-vector steps: one sparse triangular solve per
Lanczos vector, level-2 re-orthogonalisation and implicit restarts. The
solvers here build the Krylov space of the shift-inverted operator a block
of vectors at a time (the sparse LU factor is applied to many right-hand
sides at once), re-orthogonalise with matrix-matrix products and never
restart.

Two ways to use it:

- :func:`block_lanczos`, exact: shift σ below the spectrum, stop when every
  wanted Ritz residual is at rounding level;
- :func:`interior_block_lanczos`, the default above 600 vertices: σ in the middle
  of the wanted eigenvalues (placed by Weyl's law and checked with
  Sylvester's law of inertia on the factor), blocks of 8 and a residual
  tolerance of 10⁻⁴: 216 solves instead of 448 for k = 100 at 214K
  vertices, with eigenvalues within 10⁻⁹ and eigenspaces within 10⁻²
  degrees of the exact ones (docs/performance.md).
"""

from __future__ import annotations

from typing import Callable

import numpy as np
import scipy.linalg
from scipy.linalg import blas
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.sparse.csgraph import connected_components

#: Vectors per Lanczos block of the exact solver (:func:`block_lanczos`).
BLOCK_SIZE = 16

#: Vectors per Lanczos block of :func:`interior_block_lanczos`: 8 needed the
#: fewest solves among the blocks that find every eigenvalue of an icosphere
#: (216 at 214K vertices against 272 with 16; blocks of 4 miss members of its
#: 5-fold eigenvalues). A block Krylov space holds at most as many copies of
#: a repeated eigenvalue as the block has vectors, so a block is enlarged for
#: many connected components (each adds a zero eigenvalue), and a run that
#: returns a cluster of nearly the block's size is repeated with twice the
#: block (:func:`with_enough_block`).
INTERIOR_BLOCK_SIZE = 8

#: Eigenvalues closer than this share of the largest one count as repeated.
REPEATED_SPREAD = 1e-6

#: A Ritz pair ``(θ, y)`` of the shift-inverted operator is converged when
#: its residual ``||S y - θ y||`` is below ``TOLERANCE · |θ|`` (eigenvalues
#: then agree with ARPACK's to about 10⁻¹² relative).
TOLERANCE = 1e-8

#: Residual tolerance of :func:`interior_block_lanczos`: on the human at 53K
#: and 214K vertices, eigenvalues within 10⁻⁸ relative and eigenspaces within
#: 10⁻² degrees of the exact ones (docs/performance.md).
INTERIOR_TOLERANCE = 1e-4

#: The interior shift aims at this share of the k wanted eigenvalues below σ …
INTERIOR_SHARE = 0.5

#: … and is accepted when the share found by inertia lies in this range. The
#: unwanted θ fill (0, 1/(λ_{k+1} - σ)]; the wanted ones lie beyond both of
#: its ends, and are best separated from it, relative to its length, with σ
#: in the middle (near λ_1 = 0 the λ ≈ 0, near λ_k the λ ≈ λ_k converge slowly).
INTERIOR_SHARE_RANGE = (0.25, 0.75)

#: Factorisations tried for the interior shift before σ below the spectrum is used.
INTERIOR_ATTEMPTS = 3

#: A factor whose solve has a normwise backward error above this is rejected
#: (the LU of ``W - σA`` with diagonal pivots is not pivoted for stability).
BACKWARD_ERROR_LIMIT = 1e-10

#: One pass of classical Gram–Schmidt is repeated when it shrinks a column by
#: more than this factor (the orthogonality lost in a pass is about the unit
#: round-off times the shrink factor).
REORTHOGONALISE_ABOVE = 10.0

#: Seed of the start block (fixed, so results are deterministic).
START_SEED = 20180801

IterationCallback = Callable[[float], None]


class NotConverged(RuntimeError):
    """Block Lanczos reached its largest dimension, or exhausted the Krylov space, before converging."""


def component_count(stiffness: sp.spmatrix) -> int:
    """Number of connected components of the sparsity graph of W."""
    return int(connected_components(stiffness, directed=False)[0])


def orthonormal_columns(block: np.ndarray, floor: float) -> np.ndarray:
    """A Euclidean-orthonormal basis Q of the span of ``block`` (``QᵀQ = I``).

    With ``G = blockᵀ block = V diag(w) Vᵀ``, directions with ``√w`` below
    ``floor`` are dropped (so Q can have fewer columns) and
    ``X = block V diag(w)^{-1/2}`` is made orthonormal by one Cholesky QR
    step: ``Q = X U⁻¹`` with ``UᵀU = XᵀX``.
    """
    values, vectors = scipy.linalg.eigh(transposed_product(block, block))
    keep = values > floor**2
    if not np.any(keep):
        return np.zeros((block.shape[0], 0), order="F")
    scaled = multiply(block, vectors[:, keep] / np.sqrt(values[keep]))
    upper = scipy.linalg.cholesky(transposed_product(scaled, scaled), lower=False)
    inverse = scipy.linalg.solve_triangular(upper, np.eye(upper.shape[0]), lower=False)
    return multiply(scaled, inverse)


# The tall products go to SciPy's BLAS ``dgemm``, the library SuperLU calls
# too: numpy's matmul runs ``tall @ small`` at about half the speed, and
# alternating two BLAS libraries leaves two sets of threads competing for
# the cores between the solves.


def multiply(tall: np.ndarray, small: np.ndarray) -> np.ndarray:
    """``tall @ small`` (a Fortran-ordered result)."""
    return blas.dgemm(1.0, np.asfortranarray(tall), np.asfortranarray(small))


def transposed_product(tall: np.ndarray, other: np.ndarray) -> np.ndarray:
    """``tallᵀ @ other`` for two tall Fortran-ordered matrices."""
    return blas.dgemm(1.0, tall, other, trans_a=1)


def subtract_product(target: np.ndarray, tall: np.ndarray, small: np.ndarray) -> np.ndarray:
    """``target - tall @ small`` in place in the Fortran-ordered ``target`` (``dgemm`` with β = 1)."""
    return blas.dgemm(-1.0, tall, small, beta=1.0, c=target, overwrite_c=True)


def shifted_factor(stiffness: sp.spmatrix, mass: np.ndarray, shift: float):
    """Sparse LU of ``K = W - σA`` and the number of eigenvalues below σ.

    SuperLU with its column ordering (COLAMD) and diagonal pivots
    (``diag_pivot_thresh=0``) factors ``P K Pᵀ = L U`` with the same
    permutation on both sides, so for symmetric K ``U = D Lᵀ``; K is then
    congruent to ``D = diag(U)`` and, by Sylvester's law of inertia, the
    number of negative entries of D is the number of eigenvalues of
    ``W φ = λ A φ`` below σ. (Diagonal pivots keep the fill of the default
    threshold pivoting and solve as fast; SuperLU's symmetric mode solves
    about 1.6× slower at 214K vertices.) Without pivoting for stability the
    factor is checked: a rejected diagonal pivot, or a solve whose normwise
    backward error ``||K x - b||∞ / (||K||∞ ||x||∞ + ||b||∞)`` exceeds
    ``BACKWARD_ERROR_LIMIT``, gives ``(None, -1)``. With σ below the
    spectrum K is positive definite and diagonal pivots are stable.

    Returns ``(factor, count)``.
    """
    matrix = (stiffness - shift * sp.diags(mass)).tocsc()
    try:
        factor = spla.splu(matrix, diag_pivot_thresh=0.0)
    except RuntimeError:  # an exactly zero pivot
        return None, -1
    if not np.array_equal(factor.perm_r, factor.perm_c):
        return None, -1
    rhs = np.cos(np.arange(matrix.shape[0]) * 0.7071067811865476)
    solution = factor.solve(rhs)
    norm = abs(matrix).sum(axis=1).max()
    error = np.abs(matrix @ solution - rhs).max() / (norm * np.abs(solution).max() + np.abs(rhs).max())
    if not np.isfinite(error) or error > BACKWARD_ERROR_LIMIT:
        return None, -1
    return factor, int(np.sum(factor.U.diagonal() < 0))


def wanted_ritz(thetas: np.ndarray, k: int, below: int) -> np.ndarray:
    """Indices (into ascending ``thetas``) of the Ritz values of the k smallest λ = σ + 1/θ.

    The ``below`` eigenvalues λ < σ have θ < 0, all wanted: the ``below``
    most negative θ. The other ``k - below`` are the largest positive θ.
    """
    size = thetas.size
    upper = np.arange(size - 1, size - 1 - (k - below), -1)
    return np.concatenate([np.arange(below), upper])


def ritz_values_settled(values: np.ndarray, previous: np.ndarray | None, tolerance: float) -> bool:
    """Whether every wanted Ritz value θ_i moved by at most ``tolerance · |θ_i|`` since the previous block.

    A Ritz pair with residual r has its Ritz value within r of an eigenvalue
    of S, and the extreme Ritz values move monotonically towards theirs
    (Cauchy interlacing), so a pair that meets the residual test
    ``r ≤ tolerance · |θ|`` moves by less than that afterwards. Before all
    wanted values have settled this far, the residuals (which need the
    eigenvectors of H, 2–4× the cost of its eigenvalues) are not computed:
    the test then passes at most one block later than with residuals at
    every block.
    """
    if previous is None:
        return False
    return bool(np.all(np.abs(values - previous) <= tolerance * np.abs(values)))


def shift_invert_lanczos(
    factor,
    mass: np.ndarray,
    k: int,
    shift: float,
    below: int = 0,
    block_size: int = BLOCK_SIZE,
    tolerance: float = TOLERANCE,
    max_dimension: int | None = None,
    progress: IterationCallback | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The k smallest eigenpairs of ``W φ = λ A φ`` from a factor of ``W - σA`` (one block size).

    ``below`` is the number of eigenvalues below σ (0 when σ lies below the
    spectrum); it must be smaller than k. Operator: with ``s = diag(A)^{1/2}``,
    ``S = s (W - σA)⁻¹ s`` is symmetric with eigenvectors ``s φ`` and
    eigenvalues ``θ = 1 / (λ - σ)``; the wanted λ are the ``below`` most
    negative θ and the ``k - below`` largest. Block Lanczos builds an
    orthonormal basis ``Q = [Q_0, Q_1, …]`` of the block Krylov space
    ``span{Q_0, S Q_0, S² Q_0, …}`` (``Q_0`` a fixed pseudo-random block):
    each new block ``S Q_j`` is orthogonalised against all of Q by classical
    Gram–Schmidt (a second pass where the first shrank a column more than
    ``REORTHOGONALISE_ABOVE``), its coefficients fill ``H = Qᵀ S Q``, and
    the rest gives ``Q_{j+1} R_j``. The Ritz pairs ``(θ_i, Q y_i)`` of H have
    residuals ``||S Q y_i - θ_i Q y_i|| = ||R_j y_i[block j]||``, so
    convergence (every wanted residual below ``tolerance · |θ_i|``) is
    checked on small matrices, once the wanted Ritz values have settled
    (:func:`ritz_values_settled`). Then ``λ_i = σ + 1/θ_i`` and
    ``φ_i = s⁻¹ Q y_i``. ``progress(fraction)`` gets the share of the k pairs
    converged after each block.

    Returns (eigenvalues ascending, eigenvectors n × k, A-orthonormal).
    """
    n = mass.size
    block_size = min(block_size, n)
    if max_dimension is None:
        max_dimension = max(6 * k, k + 24 * block_size)
    max_dimension = min(max_dimension, n)
    root = np.sqrt(mass)[:, None]
    # columns are written one block at a time; untouched pages of the zeros cost no memory
    basis = np.zeros((n, max_dimension), order="F")
    projected = np.zeros((max_dimension, max_dimension))
    first = orthonormal_columns(np.random.default_rng(START_SEED).standard_normal((n, block_size)), 1e-8)
    start, size = 0, first.shape[1]
    basis[:, :size] = first
    rhs = np.empty((n, block_size), order="F")
    converged, previous = 0, None
    while True:
        known = basis[:, :size]
        width = size - start
        np.multiply(basis[:, start:size], root, out=rhs[:, :width])
        new = np.asfortranarray(factor.solve(rhs[:, :width]))
        new *= root
        before = np.linalg.norm(new, axis=0)
        coefs = transposed_product(known, new)
        new = subtract_product(new, known, coefs)
        if np.any(before > REORTHOGONALISE_ABOVE * np.linalg.norm(new, axis=0)):
            again = transposed_product(known, new)
            new = subtract_product(new, known, again)
            coefs += again
        projected[:size, start:size] = coefs
        projected[start:size, :start] = coefs[:start].T
        following = orthonormal_columns(new, 1e-10 * before.max())
        link = transposed_product(following, new)  # R_j
        exhausted = following.shape[1] == 0
        if size >= k:
            values = scipy.linalg.eigh(projected[:size, :size], eigvals_only=True, driver="evd")
            values = values[wanted_ritz(values, k, below)]
            if exhausted or ritz_values_settled(values, previous, tolerance):
                thetas, vectors = scipy.linalg.eigh(projected[:size, :size], driver="evd")
                wanted = wanted_ritz(thetas, k, below)
                residuals = np.linalg.norm(link @ vectors[start:size, wanted], axis=0)
                converged = int(np.sum(residuals <= tolerance * np.abs(thetas[wanted])))
            previous = values
        if progress is not None:
            progress(converged / k)
        if converged == k or exhausted:
            break
        width = following.shape[1]
        if size + width > max_dimension:
            raise NotConverged(f"block Lanczos: {converged} of {k} eigenpairs converged within dimension {size}")
        basis[:, size : size + width] = following
        projected[size : size + width, start:size] = link
        projected[start:size, size : size + width] = link.T
        start, size = size, size + width
    if size < k:
        raise NotConverged(f"block Lanczos found only {size} eigenpairs, {k} were asked for")
    wanted = wanted_ritz(thetas, k, below)
    eigenvalues = shift + 1.0 / thetas[wanted]
    order = np.argsort(eigenvalues, kind="stable")
    eigenvectors = multiply(basis[:, :size], vectors[:, wanted[order]])
    eigenvectors /= root
    return eigenvalues[order], eigenvectors


def default_block_size(stiffness: sp.spmatrix, base: int) -> int:
    """``base`` vectors, or ``c + base / 2`` for c connected components when that is more."""
    return max(base, component_count(stiffness) + base // 2)


def largest_cluster(eigenvalues: np.ndarray) -> int:
    """Size of the largest run of sorted eigenvalues with gaps below ``REPEATED_SPREAD · max |λ|``."""
    gaps = np.diff(eigenvalues) <= REPEATED_SPREAD * np.abs(eigenvalues).max()
    longest = run = 0
    for repeated in gaps:
        run = run + 1 if repeated else 0
        longest = max(longest, run)
    return longest + 1


def with_enough_block(solve: Callable[[int], tuple[np.ndarray, np.ndarray]], block_size: int, k: int):
    """``solve(block_size)``, repeated with twice the block while the result has a cluster of
    repeated eigenvalues within two of the block size (a larger multiplicity would be cut to the
    block size, see ``INTERIOR_BLOCK_SIZE``)."""
    while True:
        eigenvalues, eigenvectors = solve(block_size)
        if largest_cluster(eigenvalues) < block_size - 2 or block_size >= k:
            return eigenvalues, eigenvectors
        block_size *= 2


def block_lanczos(
    stiffness: sp.spmatrix,
    mass: np.ndarray,
    k: int,
    shift: float,
    block_size: int | None = None,
    tolerance: float = TOLERANCE,
    max_dimension: int | None = None,
    progress: IterationCallback | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The k eigenpairs of ``W φ = λ A φ`` nearest above ``shift`` (σ < 0 gives the smallest), exactly.

    One LU of ``W - σA`` (:func:`shifted_factor`; SuperLU's threshold
    pivoting should that factor be rejected), then
    :func:`shift_invert_lanczos` with ``below = 0``: the eigenvalues
    ``θ = 1 / (λ - σ)`` of the shift-inverted operator are positive and the
    wanted ones the largest. The default tolerance makes it exact to rounding.

    Returns (eigenvalues ascending, eigenvectors n × k, A-orthonormal).
    """
    factor, _ = shifted_factor(stiffness, mass, shift)
    if factor is None:
        factor = spla.splu((stiffness - shift * sp.diags(mass)).tocsc())
    if block_size is None:
        block_size = default_block_size(stiffness, BLOCK_SIZE)
    return with_enough_block(
        lambda size: shift_invert_lanczos(factor, mass, k, shift, 0, size, tolerance, max_dimension, progress),
        block_size,
        k,
    )


def weyl_estimate(mass: np.ndarray, count: float) -> float:
    """Weyl's law for a surface of area ``|M| = Σ A_ii``: ``N(λ) ≈ |M| λ / 4π``, so λ_count ≈ 4π count / |M|."""
    return 4.0 * np.pi * count / float(mass.sum())


def interior_shift(stiffness: sp.spmatrix, mass: np.ndarray, k: int):
    """A shift σ with about ``INTERIOR_SHARE · k`` eigenvalues below it, its factor and that count.

    Starts from Weyl's estimate ``σ = λ_{k/2}`` (:func:`weyl_estimate`),
    counts the eigenvalues below σ by inertia (:func:`shifted_factor`) and,
    while the count c is outside ``INTERIOR_SHARE_RANGE · k``, rescales
    ``σ ← σ · (k/2) / max(c, k/8)`` (N(λ) grows about linearly on a
    surface), at most ``INTERIOR_ATTEMPTS`` factorisations; the last shift
    with ``c ≤ 0.75 k`` is kept.

    Returns ``(shift, factor, count)``, or None when no shift qualifies (or
    k is too small for the range to hold a whole count).
    """
    target = INTERIOR_SHARE * k
    low, high = (share * k for share in INTERIOR_SHARE_RANGE)
    if np.ceil(low) > np.floor(high):
        return None
    shift = weyl_estimate(mass, target)
    usable = None
    for _ in range(INTERIOR_ATTEMPTS):
        factor, below = shifted_factor(stiffness, mass, shift)
        if factor is None:
            break
        if below <= high:
            usable = (shift, factor, below)
            if below >= low:
                break
        del factor
        shift *= target / max(below, k / 8)
    return usable


def interior_block_lanczos(
    stiffness: sp.spmatrix,
    mass: np.ndarray,
    k: int,
    fallback_shift: float,
    block_size: int | None = None,
    tolerance: float = INTERIOR_TOLERANCE,
    max_dimension: int | None = None,
    progress: IterationCallback | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The k smallest eigenpairs of ``W φ = λ A φ`` by block Lanczos with an interior shift.

    With σ below the spectrum, the shift-inverted eigenvalues
    ``θ = 1/(λ - σ)`` of the last wanted pairs are separated from the rest by
    the relative gap ``(λ_{k+1} - λ_k) / λ_k``; with σ ≈ λ_{k/2} (so that
    about k/2 eigenvalues have θ < 0 and are found at the other end of the
    spectrum) the gap becomes ``(λ_{k+1} - λ_k) / (λ_k - σ)``, about twice as
    large, and the Krylov space converges in about a quarter fewer solves on
    the human meshes. σ and the number of eigenvalues below it come from
    :func:`interior_shift`, the eigenpairs from :func:`shift_invert_lanczos`
    with ``tolerance`` (default ``INTERIOR_TOLERANCE``). Should no interior
    shift qualify, or its run not converge (an eigenvalue within rounding of
    σ can make the count ambiguous), the same runs with ``fallback_shift``
    below the spectrum.

    Returns (eigenvalues ascending, eigenvectors n × k, A-orthonormal).
    """
    if block_size is None:
        block_size = default_block_size(stiffness, INTERIOR_BLOCK_SIZE)
    chosen = interior_shift(stiffness, mass, k)
    if chosen is not None:
        shift, factor, below = chosen
        del chosen
        try:
            return with_enough_block(
                lambda size: shift_invert_lanczos(factor, mass, k, shift, below, size, tolerance, max_dimension, progress),
                block_size,
                k,
            )
        except NotConverged:
            del factor
    return block_lanczos(stiffness, mass, k, fallback_shift, block_size, tolerance, max_dimension, progress)
