"""What happens to transferred weights before they are written: the mix with the target's groups, and the mask.

Each step works on an (n, g) array of weights, one column per transferred
group, and never touches Blender. The skin-weight finishing (partition of
unity, normalize, limit total, clean) is the core's
(:func:`ib_addon.skin_weights.finish_skin_weights`) and has run before: the
mix with the target's own groups comes after it, and last the mask.
Where the rows are normalized and the target has locked groups, the
finished rows are normalized once more around them
(:func:`normalized_around_locked`) before the mix.
"""

from __future__ import annotations

import numpy as np

from ..ib_addon.skin_weights import SkinOptions, finish_skin_weights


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


def locked_columns(outputs: tuple[str, ...], weights: np.ndarray, locked) -> tuple[np.ndarray, np.ndarray]:
    """The transferred weights (n × g) with the target's locked groups beside them, and which columns are locked.

    ``locked`` is a :class:`~operators.request.LockedGroups`. A locked output
    group's column takes the target's own weights; the other locked groups
    it counts are appended. Returns the (n × (g + extra)) weights and a bool
    per column.
    """
    where = {name: j for j, name in enumerate(locked.counted)}
    combined = np.array(weights, dtype=np.float64, copy=True)
    for j, name in enumerate(outputs):
        if name in where:
            combined[:, j] = locked.weights[:, where[name]]
    extra = [where[name] for name in locked.counted if name not in outputs]
    if extra:
        combined = np.hstack([combined, locked.weights[:, extra]])
    flags = np.array([name in where for name in outputs] + [True] * len(extra), dtype=bool)
    return combined, flags


def normalized_around_locked(weights: np.ndarray, outputs: tuple[str, ...], locked, skin: SkinOptions) -> np.ndarray:
    """Finished skin weights renormalized around the target's locked groups, as Blender's Normalize All does.

    ``w_ig ← w_ig (1 - Σ_l L_il) / Σ_unlocked w_i``: the locked groups' weights ``L`` (locked outputs and the
    other locked skin groups) are kept exactly and count in each row's sum, the unlocked transferred weights
    fill what they leave (:func:`ib_addon.skin_weights.finish_skin_weights` with the locked columns; its
    limit total counts the locked groups, and clean spares them). Returns the output columns (n × g); the
    locked ones hold the target's weights, which are not written.
    """
    combined, flags = locked_columns(outputs, weights, locked)
    renormalized = SkinOptions(partition="on", normalize=True, limit_total=skin.limit_total, clean=skin.clean)
    out, _figures = finish_skin_weights(combined, renormalized, True, locked=flags)
    return out[:, :len(outputs)]
