"""Skin weights treated as skin weights: partition of unity kept, normalize (lock-aware), limit total, clean.

Deform-bone groups of a rigged mesh form a partition of unity: every
vertex's weights sum to one, and linear blend skinning relies on it (a row
summing to 0.5 shrinks the vertex towards the origin as it is posed, one
summing to 1.8 throws it out). A transfer that keeps each row's sum keeps
the garment on the body.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import InputError

#: A source whose weighted rows all sum to one within this is a partition of unity (Blender keeps float32).
PARTITION_TOLERANCE = 1e-4

PARTITION_CHOICES = ("auto", "on", "off")


@dataclass(frozen=True)
class SkinOptions:
    """How transferred weights are finished as skin weights.

    Attributes:
        partition: ``"auto"`` keeps the partition of unity when the source's groups form one
            (:func:`is_partition_of_unity`), ``"on"`` treats them as one, ``"off"`` leaves rows as they come.
        normalize: make every row sum to one, locked groups kept (:func:`normalize_rows`).
        limit_total: at most this many groups per vertex, the strongest (0: no limit; 4 for most game engines).
        clean: drop weights below this (0: keep all).
    """

    partition: str = "auto"
    normalize: bool = False
    limit_total: int = 0
    clean: float = 0.0

    def __post_init__(self):
        if self.partition not in PARTITION_CHOICES:
            raise InputError(f"partition must be one of {', '.join(PARTITION_CHOICES)}, got {self.partition!r}")
        if int(self.limit_total) != self.limit_total or self.limit_total < 0:
            raise InputError(f"limit total must be an integer >= 0 (0: no limit), got {self.limit_total}")
        if not (0.0 <= self.clean < 1.0):
            raise InputError(f"the clean threshold must lie in [0, 1), got {self.clean}")


def row_sums(weights: np.ndarray) -> np.ndarray:
    """``s_i = Σ_g w_ig``."""
    return np.asarray(weights, dtype=np.float64).sum(axis=1)


def is_partition_of_unity(weights: np.ndarray, tolerance: float = PARTITION_TOLERANCE) -> bool:
    """Whether at least two groups are given and every row sums to one: ``max_i |Σ_g w_ig - 1| ≤ tolerance``."""
    weights = np.asarray(weights, dtype=np.float64)
    if weights.ndim != 2 or weights.shape[1] < 2 or weights.shape[0] == 0:
        return False
    return bool(np.all(weights >= -tolerance) and np.max(np.abs(row_sums(weights) - 1.0)) <= tolerance)


def limit_total(weights: np.ndarray, count: int, locked: np.ndarray | None = None) -> np.ndarray:
    """Keep each row's ``count`` largest weights (locked columns always kept, and counted), zero the rest."""
    if count <= 0 or weights.shape[1] <= count:
        return weights
    locked = np.zeros(weights.shape[1], dtype=bool) if locked is None else locked
    ranked = np.where(locked[None, :], np.inf, weights)
    order = np.argsort(-ranked, axis=1, kind="stable")
    keep = np.zeros_like(weights, dtype=bool)
    np.put_along_axis(keep, order[:, :count], True, axis=1)
    return np.where(keep | locked[None, :], weights, 0.0)


def clean_weights(weights: np.ndarray, threshold: float, locked: np.ndarray | None = None) -> np.ndarray:
    """Zero the unlocked weights below ``threshold``; a row left empty keeps its largest weight."""
    if threshold <= 0:
        return weights
    locked = np.zeros(weights.shape[1], dtype=bool) if locked is None else locked
    out = np.where((weights < threshold) & ~locked[None, :], 0.0, weights)
    empty = ~np.any(out > 0, axis=1) & np.any(weights > 0, axis=1)
    if np.any(empty):
        rows = np.flatnonzero(empty)
        strongest = np.argmax(weights[rows], axis=1)
        out[rows, strongest] = weights[rows, strongest]
    return out


def normalize_rows(weights: np.ndarray, totals: np.ndarray, locked: np.ndarray | None = None,
                   fallback: np.ndarray | None = None) -> np.ndarray:
    """Rows scaled to sum to ``totals``, locked columns kept: ``w_ig ← w_ig (t_i - Σ_locked w_i) / Σ_unlocked w_i``.

    Where the locked weights already reach ``t_i`` the unlocked ones become 0. A row whose unlocked
    weights are all 0 but should carry weight takes ``fallback``'s row (normalised the same way), or
    stays as it is without one.
    """
    weights = np.array(weights, dtype=np.float64, copy=True)
    totals = np.broadcast_to(np.asarray(totals, dtype=np.float64), (weights.shape[0],))
    if locked is None or not np.any(locked):
        free_sum = weights.sum(axis=1)
        room = totals
        locked_columns = None
    else:
        locked_columns = np.asarray(locked, dtype=bool)
        free_sum = weights[:, ~locked_columns].sum(axis=1)
        room = np.maximum(totals - weights[:, locked_columns].sum(axis=1), 0.0)
    empty = np.flatnonzero((free_sum <= 0) & (room > 0))
    if fallback is not None and empty.size:
        rows = np.maximum(np.asarray(fallback, dtype=np.float64)[empty], 0.0)
        if locked_columns is not None:
            rows[:, locked_columns] = weights[np.ix_(empty, np.flatnonzero(locked_columns))]
            free_sum[empty] = rows[:, ~locked_columns].sum(axis=1)
        else:
            free_sum[empty] = rows.sum(axis=1)
        weights[empty] = rows
    scale = np.where(free_sum > 0, room / np.maximum(free_sum, np.finfo(float).tiny), 0.0)
    if locked_columns is None:
        weights *= scale[:, None]
    else:
        weights[:, ~locked_columns] *= scale[:, None]
    return weights


def finish_skin_weights(weights: np.ndarray, options: SkinOptions, source_is_partition: bool,
                        locked: np.ndarray | None = None, fallback: np.ndarray | None = None) -> tuple[np.ndarray, dict]:
    """Transferred weights (n × G) finished as skin weights, and figures of what was done.

    Steps: clip to [0, ∞); limit total; clean; then, when the rows must sum to one (``options.normalize``,
    or the partition of unity kept: ``partition`` ``on``, or ``auto`` with ``source_is_partition``),
    :func:`normalize_rows` to one (``fallback``: the rows to take where nothing is left, such as the
    closest point's weights); finally clip to [0, 1]. The rows' largest deviation from one is reported.
    """
    out = np.maximum(np.asarray(weights, dtype=np.float64), 0.0)
    out = limit_total(out, options.limit_total, locked)
    out = clean_weights(out, options.clean, locked)
    keep = options.partition == "on" or (options.partition == "auto" and source_is_partition)
    figures = {"partition_of_unity": bool(keep), "normalized": bool(keep or options.normalize)}
    if keep or options.normalize:
        out = normalize_rows(out, np.ones(out.shape[0]), locked, fallback)
    out = np.clip(out, 0.0, 1.0)
    if keep or options.normalize:
        figures["partition_error"] = float(np.max(np.abs(row_sums(out) - 1.0))) if out.size else 0.0
    if options.limit_total:
        figures["limit_total"] = options.limit_total
    if options.clean:
        figures["clean"] = options.clean
    return out, figures
