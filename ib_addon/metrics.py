"""Error measures: eq. 14–15 and label accuracy."""

from __future__ import annotations

import numpy as np


def power_of_two_scales(values: np.ndarray) -> np.ndarray:
    """Per column, ``2^e`` with ``max|f| = m · 2^e``, m ∈ [0.5, 1) (1 for a zero column), shape (1, G).

    Dividing by it is exact in floating point and brings each column's
    largest magnitude into [0.5, 1), so squares of weights of any magnitude
    stay finite.
    """
    values = np.asarray(values, dtype=np.float64)
    peaks = np.max(np.abs(values), axis=0, keepdims=True) if values.shape[0] else np.zeros((1, values.shape[1]))
    exponents = np.frexp(peaks)[1]
    return np.where(peaks > 0, np.ldexp(1.0, exponents), 1.0)


def relative_error(reference: np.ndarray, estimate: np.ndarray, mass: np.ndarray) -> np.ndarray:
    """Eq. 14 / 15: ``∫ (f - f̃)² / ∫ f²``, with the lumped mass as area element.

    Works column-wise for n × G arrays; a group that is zero everywhere gets
    the absolute error ``∫ f̃²`` instead (nothing to divide by). Both are
    scaled by :func:`power_of_two_scales` of the reference first, so the
    ratio is taken without overflow for weights of any magnitude.
    """
    reference = np.asarray(reference, dtype=np.float64)
    estimate = np.asarray(estimate, dtype=np.float64)
    scales = power_of_two_scales(reference.reshape(reference.shape[0], -1)).reshape(reference.shape[1:])
    reference, estimate = reference / scales, estimate / scales
    weights = mass.reshape(-1, *([1] * (reference.ndim - 1)))
    num = np.sum(weights * (reference - estimate) ** 2, axis=0)
    den = np.sum(weights * reference**2, axis=0)
    return np.where(den > 0, num / np.where(den > 0, den, 1.0), num)


def label_accuracy(weights: np.ndarray, labels: np.ndarray, mass: np.ndarray | None = None) -> float:
    """Share of vertices whose strongest group is the right label (optionally area weighted)."""
    predicted = np.argmax(weights, axis=1)
    hit = (predicted == labels).astype(np.float64)
    if mass is None:
        return float(hit.mean())
    return float(np.sum(mass * hit) / np.sum(mass))
