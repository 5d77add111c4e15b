"""Other "subjects" from the one bundled body: changed proportions, with known correspondence.

A subject variant stretches or shortens bones and thickens or thins the
body around them, through the same linear blend skinning as the poses, so
vertex i stays vertex i (ground truth = identity) while the shape is no
longer an isometry of the rest body. Combined with a pose and a remesh it
gives the hard case artists meet: another character, another pose, another
connectivity.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .makehuman import POSES, Body, _parents_first, load_body, pose_body

#: Bone chains whose proportions vary; each entry's bones share one factor.
CHAINS = {
    "spine": ("spine01", "spine02", "spine03", "spine04", "spine05"),
    "neck": ("neck01", "neck02", "neck03"),
    "head": ("head",),
    "upper_arm": ("upperarm01", "upperarm02"),
    "forearm": ("lowerarm01", "lowerarm02"),
    "thigh": ("upperleg01", "upperleg02"),
    "shin": ("lowerleg01", "lowerleg02"),
}
SIDED = ("upper_arm", "forearm", "thigh", "shin")


def stretch_matrix(direction: np.ndarray, length: float, girth: float) -> np.ndarray:
    """``S = length · d dᵀ + girth · (I - d dᵀ)``: scale along the unit bone direction d and across it."""
    d = direction / np.linalg.norm(direction)
    along = np.outer(d, d)
    return length * along + girth * (np.eye(3) - along)


def subject_factors(seed: int, strength: float = 1.0) -> dict[str, tuple[float, float]]:
    """Random (length, girth) factors per chain, the same on both sides.

    Lengths vary by up to ±12% and girths by up to ±18% at strength 1.
    """
    rng = np.random.default_rng(seed)
    return {
        chain: (1.0 + strength * rng.uniform(-0.12, 0.12), 1.0 + strength * rng.uniform(-0.18, 0.18))
        for chain in CHAINS
    }


def bone_stretches(body: Body, factors: dict[str, tuple[float, float]]) -> np.ndarray:
    """(n_bones, 3, 3) stretch of every bone; the identity for bones outside :data:`CHAINS`."""
    stretches = np.tile(np.eye(3), (len(body.bone_names), 1, 1))
    for chain, bones in CHAINS.items():
        length, girth = factors[chain]
        sides = (".L", ".R") if chain in SIDED else ("",)
        for base in bones:
            for side in sides:
                b = body.bone_index(base + side)
                stretches[b] = stretch_matrix(body.bone_tails[b] - body.bone_heads[b], length, girth)
    return stretches


def reshaped_body(body: Body, factors: dict[str, tuple[float, float]]) -> Body:
    """The rest body with other proportions, as a new :class:`Body` (same weights and faces).

    Stretches do not compound down the hierarchy: each bone keeps its own,
    and only the joints move, ``head'_b = head'_p + S_p (head_b - head_p)``.
    Each vertex follows the blend of ``x ↦ head'_b + S_b (x - head_b)``.
    """
    stretches = bone_stretches(body, factors)
    heads = body.bone_heads.copy()
    for b in _parents_first(body.bone_parents):
        p = body.bone_parents[b]
        if p >= 0:
            heads[b] = heads[p] + stretches[p] @ (body.bone_heads[b] - body.bone_heads[p])
    tails = heads + np.einsum("bij,bj->bi", stretches, body.bone_tails - body.bone_heads)
    offsets = heads - np.einsum("bij,bj->bi", stretches, body.bone_heads)
    weights = body.bone_weights
    blended = (weights @ stretches.reshape(-1, 9)).reshape(-1, 3, 3)
    vertices = np.einsum("nij,nj->ni", blended, body.vertices) + weights @ offsets
    return replace(body, vertices=vertices, bone_heads=heads, bone_tails=tails)


def subject_variant(body: Body | None = None, seed: int = 0, pose: str | None = None, strength: float = 1.0) -> np.ndarray:
    """Vertices of a body with other proportions, optionally posed with a pose from :data:`POSES`."""
    subject = reshaped_body(body or load_body(), subject_factors(seed, strength))
    return pose_body(subject, POSES[pose]) if pose else subject.vertices
