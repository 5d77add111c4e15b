"""What happens to transferred weights before they are written: the mix with the target's groups, and the mask.

Each step works on an (n, g) array of weights, one column per transferred
group, and never touches Blender. The skin-weight finishing (partition of
unity, normalize, limit total, clean) is the core's
(:func:`ib_addon.skin_weights.finish_skin_weights`) and has run before: the
mix with the target's own groups comes after it, and last the mask.
"""

from __future__ import annotations

import numpy as np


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
