"""The indicator basis of a shape: build, encode, decode, transfer."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .basis import gaussian_coefficients, indicators_from_coefficients, transfer_coefficients
from .coding import least_squares_coefficients, sparse_coefficients
from .errors import InputError
from .metrics import power_of_two_scales
from .settings import DEFAULT_GAMMA, DEFAULT_MAX_SAMPLES, DEFAULT_RHO, DEFAULT_SAMPLE_RATIO, DEFAULT_TAUS
from .shape import Shape


class IndicatorBasis:
    """Binary indicator functions on a shape, with the Gaussians they came from.

    Attributes:
        shape: the shape the basis lives on.
        matrix: sparse n × q 0/1 matrix over the shape's active vertices.
        coefficients: k_M × q spectral coefficients of the source Gaussians
            (eq. 7); a transferred basis keeps the source's, so it can be
            transferred again.
        samples: the Gaussian centres (active vertex indices of the source).
        taus, gamma: the parameters it was built with.
        piece_atoms: how many of the last columns are piece atoms, the
            indicators of the small pieces the spectrum leaves out
            (:func:`~ib_addon.spectrum.spectral_vertices`); their columns of
            ``coefficients`` are zero.
    """

    def __init__(
        self, shape: Shape, matrix: sp.csc_matrix, coefficients: np.ndarray, samples, taus, gamma, piece_atoms: int = 0
    ):
        self.shape = shape
        self.matrix = matrix
        self.coefficients = coefficients
        self.samples = np.asarray(samples)
        self.taus = tuple(taus)
        self.gamma = float(gamma)
        self.piece_atoms = int(piece_atoms)

    @classmethod
    def build(
        cls,
        shape: Shape,
        k: int = 100,
        taus=DEFAULT_TAUS,
        gamma: float = DEFAULT_GAMMA,
        sample_ratio: float = DEFAULT_SAMPLE_RATIO,
        seed: int = 0,
        samples=None,
        max_samples: int = DEFAULT_MAX_SAMPLES,
    ) -> "IndicatorBasis":
        """Alg. 1: farthest-point samples, spectral Gaussians, binarisation.

        ``sample_ratio`` of the vertices are centres, at most ``max_samples``
        (0: no limit); ``samples`` (active vertex indices) overrides both.
        Small pieces left out of the spectrum get no centre; each is one
        atom instead, its indicator (:func:`piece_indicators`), after the
        Gaussians' atoms.
        """
        spectrum = shape.spectrum(k)
        left_out = spectrum.left_out()
        if samples is None:
            among = np.setdiff1d(np.arange(shape.vertex_count), left_out) if left_out.size else None
            samples = shape.farthest_point_samples(sample_ratio, seed, max_samples, among=among)
        coefficients = gaussian_coefficients(spectrum.eigenvalues, spectrum.eigenvectors, samples, taus)
        matrix = indicators_from_coefficients(spectrum.eigenvectors, coefficients, gamma)
        pieces = piece_indicators(shape, left_out)
        if pieces.shape[1]:
            matrix = sp.csc_matrix(sp.hstack([matrix, pieces]))
            coefficients = np.hstack([coefficients, np.zeros((coefficients.shape[0], pieces.shape[1]))])
        return cls(shape, matrix, coefficients, samples, taus, gamma, piece_atoms=pieces.shape[1])

    @property
    def size(self) -> int:
        """Number of basis functions q = |samples| × |taus|."""
        return int(self.matrix.shape[1])

    def encode(self, functions, method: str = "sparse", rho: float = DEFAULT_RHO) -> np.ndarray:
        """Coefficients α of functions given per input vertex (n_input or n_input × G).

        ``method="sparse"`` solves eq. 9 by Batch-OMP, ``"lstsq"`` eq. 8.
        Both rules are linear in f (eq. 9's price is relative to ``||f||²_A``),
        so each function is coded divided by a power of two near its largest
        magnitude and the coefficients multiplied back: exact in floating
        point, and weights of any magnitude (1e±300) neither overflow nor
        underflow in the squares.
        """
        values = np.asarray(functions, dtype=np.float64)
        single = values.ndim == 1
        values = values.reshape(values.shape[0], -1)
        if not np.all(np.isfinite(values)):
            raise InputError("the functions to encode have non-finite values")
        scales = power_of_two_scales(values)
        active = self.shape.from_input(values / scales)
        if method == "sparse":
            alpha = sparse_coefficients(self.matrix, self.shape.mass, active, rho)
        elif method == "lstsq":
            alpha = least_squares_coefficients(self.matrix, self.shape.mass, active)
        else:
            raise InputError(f"unknown coefficient method {method!r} (sparse or lstsq)")
        alpha = alpha * scales
        return alpha[:, 0] if single else alpha

    def decode(self, coefficients: np.ndarray) -> np.ndarray:
        """``f̃ = I α`` (eq. 8 / eq. 13), per input vertex, not clipped."""
        alpha = np.asarray(coefficients, dtype=np.float64)
        single = alpha.ndim == 1
        values = self.matrix @ alpha.reshape(alpha.shape[0], -1)
        out = self.shape.to_input(values)
        return out[:, 0] if single else out

    def transfer(self, target: Shape, functional_map: np.ndarray, columns=None, point_map=None) -> "IndicatorBasis":
        """Eq. 11–12: the same Gaussians built on ``target`` through ``C`` (k_N × k_M), binarised.

        Column j of the result corresponds to column j here, so the source
        coefficients decode to the transferred functions (eq. 13).
        ``columns`` (indices), if given, limits the work to those Gaussians and
        leaves the other columns empty: enough to decode coefficients that are
        zero elsewhere, as sparse ones (eq. 9) mostly are.

        C reaches only the vertices the target's spectrum covers. Through
        ``point_map`` (for each active target vertex its active source
        vertex), if given, the rest follows the point map,
        ``b_N(t) = b_M(point_map(t))``: every atom on the small pieces the
        target's spectrum leaves out, and piece atoms (which have no
        Gaussian for C to carry) everywhere, so a piece atom becomes the
        target vertices mapped into its piece. Without one both stay empty.
        """
        k_target = np.asarray(functional_map).shape[0]
        spectrum = target.spectrum(k_target)
        columns = np.arange(self.size) if columns is None else np.unique(np.asarray(columns, dtype=np.int64))
        first_piece = self.size - self.piece_atoms
        gaussians, pieces = columns[columns < first_piece], columns[columns >= first_piece]
        target_coefficients = transfer_coefficients(functional_map, self.coefficients[:, gaussians], spectrum.k)
        built = indicators_from_coefficients(spectrum.eigenvectors, target_coefficients, self.gamma)
        if point_map is not None:
            point_map = np.asarray(point_map)
            left_out = spectrum.left_out()
            if left_out.size:  # those rows of the Gaussians' atoms are zero: take the source's at the matched vertex
                followed = self.matrix[:, gaussians][point_map[left_out]].tocoo()
                built = sp.csc_matrix(built + sp.csc_matrix(
                    (followed.data, (left_out[followed.row], followed.col)), shape=built.shape
                ))
            built = sp.csc_matrix(sp.hstack([built, self.matrix[:, pieces][point_map]]))
        else:
            pieces = pieces[:0]
        counts = np.zeros(self.size, dtype=np.int64)
        counts[np.concatenate([gaussians, pieces])] = np.diff(built.indptr)
        indptr = np.concatenate([[0], np.cumsum(counts)])
        matrix = sp.csc_matrix((built.data, built.indices, indptr), shape=(target.vertex_count, self.size))
        return IndicatorBasis(target, matrix, self.coefficients, self.samples, self.taus, self.gamma, self.piece_atoms)


def piece_indicators(shape: Shape, vertices: np.ndarray) -> sp.csc_matrix:
    """One indicator per connected piece among ``vertices`` (whole pieces): ``b_P(v) = 1`` on P, 0 elsewhere (n × pieces)."""
    vertices = np.asarray(vertices, dtype=np.int64)
    _, column = np.unique(shape.pieces.label[vertices], return_inverse=True)
    count = int(column.max()) + 1 if vertices.size else 0
    return sp.csc_matrix((np.ones(vertices.size), (vertices, column)), shape=(shape.vertex_count, count))
