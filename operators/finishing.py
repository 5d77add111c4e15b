"""What happens to transferred weights before they are written: skin-weight finishing, mix and mask.

Each step works on an (n, g) array of weights, one column per transferred
group, and never touches Blender. The order is that of Blender's own weight
tools: clean, then limit the total, then normalize; then the mix with the
target's own groups, and last the mask.
"""

from __future__ import annotations

import numpy as np


def clean(weights: np.ndarray, threshold: float) -> np.ndarray:
    """``w_ij = 0`` where ``w_ij < threshold`` (Blender's Clean Vertex Group Weights); unchanged for threshold 0."""
    if threshold <= 0.0:
        return weights
    return np.where(weights < threshold, 0.0, weights)


def limit_total(weights: np.ndarray, count: int) -> np.ndarray:
    """Keep each vertex's ``count`` largest weights and set the others to 0 (Blender's Limit Total); 0 keeps all."""
    if count <= 0 or weights.shape[1] <= count:
        return weights
    order = np.argsort(-weights, axis=1, kind="stable")
    keep = np.zeros(weights.shape, dtype=bool)
    np.put_along_axis(keep, order[:, :count], True, axis=1)
    return np.where(keep, weights, 0.0)


def normalize(weights: np.ndarray) -> np.ndarray:
    """``w_ij / Σ_j w_ij`` for each vertex whose weights add up to more than 0 (others stay 0)."""
    total = weights.sum(axis=1, keepdims=True)
    return np.divide(weights, total, out=np.zeros_like(weights), where=total > 0)


def skin_finish(weights: np.ndarray, threshold: float, count: int, normalized: bool) -> np.ndarray:
    """Clean below ``threshold``, keep ``count`` groups per vertex, then normalize when asked."""
    out = limit_total(clean(weights, threshold), count)
    return normalize(out) if normalized else out


def mix(old: np.ndarray, new: np.ndarray, mode: str, factor: float) -> np.ndarray:
    """The target's weights ``old`` combined with the transferred ``new`` (Data Transfer's mix modes), in [0, 1].

    With factor f: ``replace``: new; ``blend``: (1 - f)·old + f·new;
    ``add``: old + f·new; ``multiply``: old·(1 - f + f·new).
    """
    if mode == "replace":
        out = new
    elif mode == "blend":
        out = (1.0 - factor) * old + factor * new
    elif mode == "add":
        out = old + factor * new
    elif mode == "multiply":
        out = old * (1.0 - factor + factor * new)
    else:
        raise ValueError(f"unknown mix mode {mode!r}")
    return np.clip(out, 0.0, 1.0)


def masked(old: np.ndarray, mixed: np.ndarray, mask: np.ndarray | None) -> np.ndarray:
    """``old + m ⊙ (mixed - old)`` with the target's mask weight m per vertex: outside the mask the target keeps its weights."""
    if mask is None:
        return mixed
    return old + mask[:, None] * (mixed - old)
