"""How the target's weights are made from the transferred basis and the point map.

Three rules (``Settings.output_rule``):

- ``ib``: the paper's eq. 13, ``g = I^N α``: the source coefficients on the
  target's transferred indicator basis.
- ``pointmap``: the groups pulled back through the point map, ``g = Π f``
  (Π one-hot for a vertex-to-vertex map, barycentric for a spatial map).
  Exact where the map is right; speckled where it is not.
- ``hybrid`` (default): ``g = w ⊙ Π f + (1 - w) ⊙ I^N α`` with a per-vertex
  trust ``w`` in the point map (:func:`map_trust`): the pull-back where the
  map is locally continuous, the indicator basis where it tears.

Measured side by side in ``python -m bench correspondence``
(docs/correspondence.md).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .errors import InputError

OUTPUT_RULES = ("hybrid", "ib", "pointmap")

#: An edge whose image is at most this many times as long as the edge
#: (:func:`map_trust`) is fully trusted …
TRUSTED_STRETCH = 2.0

#: … and one at least this many times as long not at all (linear between).
UNTRUSTED_STRETCH = 4.0


def pull_back_matrix(p2p: np.ndarray, source_count: int) -> sp.csr_matrix:
    """Π (n_N × n_M) of a vertex-to-vertex map: ``Π[y, p2p[y]] = 1``."""
    p2p = np.asarray(p2p, dtype=np.int64)
    rows = np.arange(p2p.size)
    return sp.csr_matrix((np.ones(p2p.size), (rows, p2p)), shape=(p2p.size, source_count))


def map_trust(source_vertices: np.ndarray, target_vertices: np.ndarray, target_edges: np.ndarray,
              source_edge_length: float, pull_back: sp.spmatrix) -> np.ndarray:
    """Per target vertex, the trust ``w ∈ [0, 1]`` in the point map Π.

    With both shapes at unit area, each target edge (a, b) is stretched by
    ``r_ab = |y_a - y_b| / max(|x_a - x_b|, ℓ_M)``, where ``y = Π X_M`` are
    the images of the target vertices on the source, x the target vertices
    and ℓ_M the source's median edge length (so a target finer than the
    source, whose short edges land on one source vertex, is not penalised).
    An edge's trust is ``s_ab = clip((R₁ - r_ab) / (R₁ - R₀), 0, 1)`` with
    R₀ = ``TRUSTED_STRETCH`` and R₁ = ``UNTRUSTED_STRETCH``, and a vertex's
    ``w`` is the mean of s over its edges (0 for a vertex without edges).

    On the bundled human's estimated maps the per-vertex mean stretch has
    its median at 0.93–1.10 and its 99th percentile at 1.9–2.9: nearly every
    vertex is trusted. A vertex sent to a random place gets w = 0 and its
    neighbours about 5/6.
    """
    edges = np.asarray(target_edges, dtype=np.int64)
    count = target_vertices.shape[0]
    if edges.size == 0:
        return np.zeros(count)
    images = pull_back @ source_vertices
    image_length = np.linalg.norm(images[edges[:, 0]] - images[edges[:, 1]], axis=1)
    length = np.linalg.norm(target_vertices[edges[:, 0]] - target_vertices[edges[:, 1]], axis=1)
    stretch = image_length / np.maximum(np.maximum(length, source_edge_length), np.finfo(float).tiny)
    edge_trust = np.clip((UNTRUSTED_STRETCH - stretch) / (UNTRUSTED_STRETCH - TRUSTED_STRETCH), 0.0, 1.0)
    total = np.bincount(edges[:, 0], edge_trust, count) + np.bincount(edges[:, 1], edge_trust, count)
    degree = np.bincount(edges[:, 0], minlength=count) + np.bincount(edges[:, 1], minlength=count)
    return np.where(degree > 0, total / np.maximum(degree, 1), 0.0)


def combine(rule: str, basis_values: np.ndarray | None, pulled: np.ndarray | None, trust: np.ndarray | None) -> np.ndarray:
    """The output by ``rule`` from ``I^N α`` (basis_values), ``Π f`` (pulled) and ``w`` (trust), per active target vertex.

    ``basis_values`` may be None where the rule does not read it:
    ``pointmap``, and ``hybrid`` with ``w = 1`` everywhere.
    """
    if rule == "ib":
        return basis_values
    if rule == "pointmap":
        return pulled
    if rule == "hybrid":
        if basis_values is None:
            if not np.all(trust == 1.0):
                raise ValueError("the hybrid rule needs the basis values where the map is not trusted")
            return pulled
        w = trust[:, None]
        return w * pulled + (1.0 - w) * basis_values
    raise InputError(f"unknown output rule {rule!r}; choose one of {', '.join(OUTPUT_RULES)}")
