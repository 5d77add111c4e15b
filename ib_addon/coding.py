"""Coefficients of a function in the indicator basis: eq. 8 and eq. 9.

All inner products are mass weighted, ``⟨f, g⟩_A = fᵀ A g``, so the results
do not depend on how finely the surface is meshed. The Gram matrix
``Bᵀ A B`` is sparse (atoms are local, so most pairs do not overlap); eq. 9
computes only the columns of the atoms its pursuit selects.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
import scipy.sparse as sp
import scipy.sparse.linalg as spla

#: Relative eigenvalue cut-off of the Gram pseudo-inverse in eq. 8.
LSTSQ_RCOND = 1e-9

#: Eq. 8 is solved exactly (dense pseudo-inverse of the q × q Gram) up to
#: this many atoms, with a ridge-regularised factorisation above (see
#: :func:`least_squares_coefficients`).
#: The paper's meshes (7K–13K vertices, 5 % samples, 3 τ) have q ≤ 2000.
LSTSQ_DENSE_LIMIT = 4000

#: Above ``LSTSQ_DENSE_LIMIT`` atoms, eq. 8 uses the regularised normal
#: equations ``(G + ε I) α = Bᵀ A f`` with ``ε = LSTSQ_RIDGE · ||G||_∞``.
LSTSQ_RIDGE = 1e-11

#: … factorised densely (Cholesky) up to this many atoms (800 MB for the
#: Gram), and solved matrix-free by LSQR above.
LSTSQ_CHOLESKY_LIMIT = 10_000

#: LSQR's stopping tolerances (``atol = btol``) and iteration limit, per function.
LSQR_TOLERANCE = 1e-10
LSQR_ITERATIONS = 5000


#: Above this share of non-zero entries in B the Gram matrix is summed from dense row blocks.
DENSE_GRAM_FILL = 0.15
#: Rows per dense block of :func:`sparse_mass_gram`.
GRAM_BLOCK_ROWS = 2048


def sparse_mass_gram(basis: sp.spmatrix, mass: np.ndarray) -> sp.csc_matrix:
    """Gram matrix of the basis in the mass inner product, ``G = Bᵀ A B`` (sparse q × q).

    A sparse product while B is sparse; once more than ``DENSE_GRAM_FILL`` of
    B's entries are non-zero (wide atoms), ``G = Σ_blocks B_bᵀ A_b B_b`` over
    dense blocks of ``GRAM_BLOCK_ROWS`` rows, since the sparse product's cost
    grows with the square of the non-zeros per row.
    """
    n, q = basis.shape
    if basis.nnz <= DENSE_GRAM_FILL * n * q:
        weighted = sp.diags(mass) @ basis
        gram = sp.csc_matrix(basis.T @ weighted)
    else:
        rows = sp.csr_matrix(basis)
        dense = np.zeros((q, q))
        for start in range(0, n, GRAM_BLOCK_ROWS):
            block = rows[start : start + GRAM_BLOCK_ROWS].toarray()
            dense += block.T @ (mass[start : start + GRAM_BLOCK_ROWS, None] * block)
        gram = sp.csc_matrix(dense)
    gram.sort_indices()
    return gram


def mass_gram(basis: sp.spmatrix, mass: np.ndarray) -> np.ndarray:
    """Gram matrix of the basis in the mass inner product, ``G = Bᵀ A B`` (dense q × q)."""
    return sparse_mass_gram(basis, mass).toarray()


def least_squares_coefficients(
    basis: sp.spmatrix,
    mass: np.ndarray,
    functions: np.ndarray,
    dense_limit: int = LSTSQ_DENSE_LIMIT,
    cholesky_limit: int = LSTSQ_CHOLESKY_LIMIT,
) -> np.ndarray:
    """Eq. 8: ``α = argmin ||B α - f||_A``, the minimum-norm solution.

    The atoms are linearly dependent, so the system is under-determined;
    the minimum-norm solution is ``α = G⁺ Bᵀ A f`` with ``G = Bᵀ A B`` and G⁺
    its pseudo-inverse (eigenvalues below ``LSTSQ_RCOND`` times the largest
    are treated as zero). That is how it is computed for q ≤ ``dense_limit``
    atoms. Above, the eigendecomposition costs too much: up to
    ``cholesky_limit`` atoms the Gram is factorised with a tiny ridge,
    ``α = (G + ε I)⁻¹ Bᵀ A f`` with ``ε = LSTSQ_RIDGE · ||G||_∞`` (an
    upper bound of G's largest eigenvalue), the Tikhonov limit of the same
    minimum-norm solution (directions with Gram eigenvalue far above ε are
    solved exactly, those far below are left out, as the cut-off does). The
    Gram is stored dense there and factorised by Cholesky: on the human at
    53K vertices (q = 6000) 1.1 s against 2.9 s for a sparse LU of the
    same matrix, and at q = 7686 (a sphere with every vertex a centre)
    2.2 s against 16 s, with the same residuals to six digits. On the
    13K-vertex human (q = 2007) the ridge solution and the pseudo-inverse
    agree to 2·10⁻⁶ (relative) with the same residual to 10 digits. Above
    ``cholesky_limit`` atoms (the sample cap lifted on a large mesh) the
    Gram is never formed: LSQR (Paige and Saunders) on ``A^{1/2} B α = A^{1/2} f``
    from α = 0, whose iterates stay in the row space of B and so tend to
    the minimum-norm solution; it stops at ``LSQR_TOLERANCE`` or after
    ``LSQR_ITERATIONS`` steps per function.
    """
    q = basis.shape[1]
    rhs = basis.T @ (mass[:, None] * functions)
    if q <= dense_limit:
        gram = mass_gram(basis, mass)
        values, vectors = scipy.linalg.eigh(gram)
        keep = values > LSTSQ_RCOND * values.max()
        inverse = np.zeros_like(values)
        inverse[keep] = 1.0 / values[keep]
        return vectors @ (inverse[:, None] * (vectors.T @ rhs))
    if q <= cholesky_limit:
        gram = mass_gram(basis, mass)
        column_sums = max(float(np.abs(gram[:, i : i + 1024]).sum(axis=0).max()) for i in range(0, q, 1024))
        gram[np.diag_indices(q)] += LSTSQ_RIDGE * column_sums  # no second q × q array
        factor = scipy.linalg.cho_factor(gram, overwrite_a=True, check_finite=False)
        return scipy.linalg.cho_solve(factor, np.asarray(rhs, dtype=np.float64), check_finite=False)
    root = np.sqrt(mass)
    weighted = sp.csr_matrix(sp.diags(root) @ basis)
    functions = np.asarray(functions, dtype=np.float64).reshape(basis.shape[0], -1)
    columns = [
        spla.lsqr(weighted, root * functions[:, j], atol=LSQR_TOLERANCE, btol=LSQR_TOLERANCE, iter_lim=LSQR_ITERATIONS)[0]
        for j in range(functions.shape[1])
    ]
    return np.stack(columns, axis=1) if columns else np.zeros((q, 0))


def mass_norms_squared(basis: sp.spmatrix, mass: np.ndarray) -> np.ndarray:
    """Squared atom norms in the mass inner product, ``||b_j||²_A = Σ_v m_v b_vj²`` (the Gram diagonal)."""
    columns = sp.csc_matrix(basis)
    squares = sp.csc_matrix((columns.data**2, columns.indices, columns.indptr), shape=columns.shape)
    return np.asarray(squares.T @ mass)


class UnitGramColumns:
    """Columns of the unit-normalised Gram matrix ``Ĝ = D⁻¹ BᵀAB D⁻¹``, each computed when first read.

    D holds the atom norms ``||b_j||_A``. For a set J
    of atoms, ``Ĝ[J, :] = D_J⁻¹ (A B_J)ᵀ B D⁻¹`` is one sparse product that
    costs B's rows at the vertices of those atoms. A pursuit reads only the
    columns of the atoms it selects, a small share of the q when the atoms
    are local (439 of 2007 for 24 groups on the bundled human), so this is
    a fraction of the whole product ``BᵀAB``. :meth:`fetch` computes the
    missing columns of several atoms at once; they are kept sparse, as
    ``(rows, values)``.
    """

    def __init__(self, basis: sp.spmatrix, mass: np.ndarray, norms: np.ndarray):
        columns = sp.csc_matrix(basis)
        weighted = sp.csc_matrix((columns.data * mass[columns.indices], columns.indices, columns.indptr), shape=columns.shape)
        self._weighted_atoms = weighted.T  # (A B)ᵀ as CSR, one row per atom
        self._rows = sp.csr_matrix(columns)
        self._norms = norms
        self._cache: dict[int, tuple[np.ndarray, np.ndarray]] = {}

    def fetch(self, atoms) -> None:
        """Compute the columns of ``atoms`` not computed yet."""
        missing = np.array(sorted({int(j) for j in atoms} - self._cache.keys()), dtype=np.intp)
        if not missing.size:
            return
        block = sp.csr_matrix(self._weighted_atoms[missing] @ self._rows)
        block.data /= np.repeat(self._norms[missing], np.diff(block.indptr)) * self._norms[block.indices]
        for r, j in enumerate(missing.tolist()):
            lo, hi = block.indptr[r], block.indptr[r + 1]
            self._cache[j] = block.indices[lo:hi], block.data[lo:hi]

    def __call__(self, j: int) -> tuple[np.ndarray, np.ndarray]:
        """Column j as ``(rows, values)``."""
        if j not in self._cache:
            self.fetch([j])
        return self._cache[j]


class _MatrixColumns:
    """The :class:`UnitGramColumns` interface over a given dense or sparse Gram matrix."""

    def __init__(self, gram):
        if sp.issparse(gram):
            self._gram = sp.csc_matrix(gram)
            self._every = None
        else:
            self._gram = np.asarray(gram)
            self._every = np.arange(self._gram.shape[0])

    def fetch(self, atoms) -> None:
        """Nothing to compute: the matrix is given."""

    def __call__(self, j: int) -> tuple[np.ndarray, np.ndarray]:
        if self._every is not None:
            return self._every, self._gram[:, j]
        lo, hi = self._gram.indptr[j], self._gram.indptr[j + 1]
        return self._gram.indices[lo:hi], self._gram.data[lo:hi]


#: Working memory of the signals pursued together (see :func:`batch_omp`).
OMP_WORKING_BYTES = 256 * 2**20


def batch_omp(
    gram,
    correlations: np.ndarray,
    energies: np.ndarray,
    prices: np.ndarray,
    max_atoms: int | None = None,
) -> np.ndarray:
    """Batch-OMP (Rubinstein, Zibulevsky, Elad 2008, Alg. 3) for unit-norm atoms.

    For each signal x with ``correlations[:, s] = Dᵀ x`` and ``energies[s] = ||x||²``,
    greedily grows a support I: the next atom is ``argmax_j |Dᵀ r|_j``
    (lowest index on ties), the coefficients are the least-squares ones on
    I, and ``||r||²`` follows from a progressive Cholesky factorisation
    ``G_II = L Lᵀ`` (``G = Dᵀ D``): with ``z = L⁻¹ (Dᵀ x)_I``,
    ``γ_I = L⁻ᵀ z`` and ``||r||² = ||x||² - ||z||²``, so adding an atom
    lowers ``||r||²`` by ``z_new²``. An atom is kept only while that is at
    least ``prices[s]``: this is the greedy solution of
    ``min ||Dγ - x||² + price · ||γ||_0``. With price 0 the loop runs to
    ``max_atoms`` (or until no atom is left independent), as classic OMP
    with a fixed number of atoms does.

    ``Dᵀ r = Dᵀ x - U z`` with ``U = G_{:,I} L⁻ᵀ``, grown a column at a
    time: ``u_new = (G_{:,new} - U w) / l``, where ``w = L⁻¹ G_{I,new}`` is
    row ``new`` of U, ``l = √(1 - ||w||²)`` and ``z_new = (Dᵀ r)_new / l``.
    U is zero away from the atoms whose Gram columns meet the support, so
    a step costs |I| times their number, not |I| · q.

    ``gram`` is a dense array, a sparse matrix, or :class:`UnitGramColumns`.
    The signals advance together, one atom each per round, each with its own
    stopping rule, so the Gram columns a round needs are read (or computed)
    at once. While their working arrays take more than ``OMP_WORKING_BYTES``
    (long supports on a large basis), signals are set aside, last first,
    and pursued again in a later batch: each signal's pursuit is the same
    whichever signals run with it.

    Returns the coefficients (q × number of signals).
    """
    q, count = correlations.shape
    limit = q if max_atoms is None else min(int(max_atoms), q)
    columns = gram if isinstance(gram, UnitGramColumns) else _MatrixColumns(gram)
    out = np.zeros((q, count))
    pending = list(range(count))
    while pending:
        active = [_Pursuit(correlations[:, s], float(energies[s]), float(prices[s]), limit) for s in pending]
        signals, pending = list(pending), []
        while active:
            proposed = [pursuit.propose() for pursuit in active]
            for s, pursuit, atom in zip(signals, active, proposed):
                if atom is None:
                    support, coefs = pursuit.result()
                    out[support, s] = coefs
            signals = [s for s, atom in zip(signals, proposed) if atom is not None]
            active = [pursuit for pursuit, atom in zip(active, proposed) if atom is not None]
            columns.fetch([atom for atom in proposed if atom is not None])
            for pursuit in active:
                pursuit.accept(*columns(pursuit.pending[0]))
            while len(active) > 1 and sum(pursuit.nbytes for pursuit in active) > OMP_WORKING_BYTES:
                active.pop()  # set aside, pursued again from the start in a later, smaller batch
                pending.append(signals.pop())
    return out


class _Pursuit:
    """One signal of :func:`batch_omp`: :meth:`propose` the next atom, :meth:`accept` it with its Gram column.

    U is kept only on the atoms whose Gram columns meet the support, the
    only entries of ``Dᵀ r`` that move away from ``Dᵀ x``: they are listed
    in ``members`` in the order met, ``place[j]`` is atom j's position there
    (-1: not one), ``moving`` holds their ``Dᵀ r`` and ``projected`` Uᵀ on
    them, one row per step. ``scores`` is ``|Dᵀ r|`` on all atoms, -1 on
    those blocked (the support and atoms found dependent).
    """

    def __init__(self, alpha0: np.ndarray, energy: float, price: float, limit: int):
        q = alpha0.size
        self.alpha0 = alpha0
        self.price = price
        self.limit = limit if energy > 0 else 0
        self.tiny = 1e-12 * np.sqrt(max(energy, 0.0))
        steps, width = max(1, min(limit, 32)), min(q, 256)  # capacities, grown by doubling
        self.lower = np.zeros((steps, steps))
        self.z = np.zeros(steps)
        self.projected = np.zeros((steps, width))
        self.moving = np.zeros(q)
        self.members = np.zeros(q, dtype=np.intp)
        self.count = 0
        self.place = np.full(q, -1, dtype=np.intp)
        self.blocked: list[int] = []
        self.support: list[int] = []
        self.scores = np.abs(alpha0)
        self.pending = None

    def propose(self) -> int | None:
        """The next atom, if it lowers ``||r||²`` by at least the price; None when the pursuit ends."""
        n = len(self.support)
        scores = self.scores
        while n < self.limit:
            atom = int(scores.argmax())
            if scores[atom] <= self.tiny:
                return None
            where = self.place[atom]
            if where >= 0:
                w = self.projected[:n, where].copy()  # L⁻¹ G_{I,atom}
                pivot = 1.0 - float(w @ w)
                if n > 0 and pivot <= 1e-10:  # the atom is (numerically) in the span of the support
                    self._block(atom)
                    continue
                correlation = self.moving[where]
            else:  # away from the support: G_{I,atom} = 0
                w, pivot, correlation = np.zeros(n), 1.0, self.alpha0[atom]
            diagonal = np.sqrt(pivot)
            step = correlation / diagonal
            if step * step < self.price:
                return None
            self.pending = atom, w, diagonal, step
            return atom
        return None

    def accept(self, rows: np.ndarray, values: np.ndarray) -> None:
        """Add the proposed atom, given its Gram column ``Ĝ[rows, atom] = values``."""
        atom, w, diagonal, step = self.pending
        n = len(self.support)
        position = self.place[rows]
        fresh = position < 0
        if fresh.any():
            joining = rows[fresh]
            first, self.count = self.count, self.count + joining.size
            position[fresh] = self.place[joining] = np.arange(first, self.count)
            self.members[first : self.count] = joining
            self.moving[first : self.count] = self.alpha0[joining]
        steps, width = self.projected.shape
        if n == steps:
            steps = min(2 * steps, self.limit)
        while self.count > width:
            width = min(2 * width, self.moving.size)
        if (steps, width) != self.projected.shape:
            self.lower = _grown(self.lower, (steps, steps))
            self.projected = _grown(self.projected, (steps, width))
            self.z = _grown(self.z[None], (1, steps))[0]
        m = self.count
        new = w @ self.projected[:n, :m]
        new[position] -= values
        new *= -1.0 / diagonal
        moving = self.moving[:m]
        moving -= step * new
        self.scores[self.members[:m]] = np.abs(moving)
        self.projected[n, :m] = new
        self.lower[n, :n] = w
        self.lower[n, n] = diagonal
        self.z[n] = step
        self.support.append(atom)
        self._block(atom)
        self.scores[self.blocked] = -1.0

    @property
    def nbytes(self) -> int:
        """Bytes of the arrays that grow with the support."""
        return self.lower.nbytes + self.projected.nbytes

    def _block(self, atom: int) -> None:
        self.blocked.append(atom)
        self.scores[atom] = -1.0

    def result(self) -> tuple[list[int], np.ndarray]:
        """(support, coefficients ``γ_I = L⁻ᵀ z``)."""
        n = len(self.support)
        if n == 0:
            return [], np.zeros(0)
        return self.support, scipy.linalg.solve_triangular(self.lower[:n, :n], self.z[:n], lower=True, trans="T")


def _grown(array: np.ndarray, shape) -> np.ndarray:
    """A zero array of ``shape`` with ``array`` copied into its leading corner."""
    out = np.zeros(shape)
    out[: array.shape[0], : array.shape[1]] = array
    return out


def sparse_coefficients(
    basis: sp.spmatrix, mass: np.ndarray, functions: np.ndarray, rho: float, max_atoms: int | None = None
) -> np.ndarray:
    """Eq. 9: ``α = argmin ||B α - f||_A + ρ ||α||_0``, solved greedily by Batch-OMP.

    How ρ enters: both terms of eq. 9 are made dimensionless, the first as
    the squared residual relative to the function, ``||Bα - f||²_A / ||f||²_A``,
    the second as the share of the q atoms in use, ``||α||_0 / q``. So an atom
    is added while it lowers the relative squared residual by at least
    ``ρ / q``, i.e. the price handed to :func:`batch_omp` is
    ``ρ ||f||²_A / q``. The rule is the same for any mesh resolution, unit
    and basis size; ρ = 0 gives plain OMP up to ``max_atoms``.

    Atoms are normalised in the mass inner product for the pursuit and the
    coefficients scaled back, so ``B α`` approximates f.
    """
    n, q = basis.shape
    weighted = mass[:, None] * functions
    energies = np.einsum("ij,ij->j", functions, weighted)
    norms = np.sqrt(np.maximum(mass_norms_squared(basis, mass), 1e-300))
    if basis.nnz <= DENSE_GRAM_FILL * n * q:
        unit_gram = UnitGramColumns(basis, mass, norms)
    else:  # wide atoms: the whole Gram from dense blocks costs less than its columns one product at a time
        gram = sparse_mass_gram(basis, mass).tocoo()
        unit_gram = sp.csc_matrix(
            (gram.data / (norms[gram.row] * norms[gram.col]), (gram.row, gram.col)), shape=gram.shape
        )
    correlations = (basis.T @ weighted) / norms[:, None]
    prices = rho * energies / q
    unit_coefs = batch_omp(unit_gram, correlations, energies, prices, max_atoms=max_atoms)
    return unit_coefs / norms[:, None]
