"""Test shapes of the map tests: a lumpy sphere, re-indexed and bent copies, and the geodesic error of a map."""

import numpy as np
import trimesh
from scipy.sparse.csgraph import dijkstra


def lumpy_sphere(subdivisions=3, mirror_symmetric=False):
    """A sphere with bumps; without ``mirror_symmetric`` it has no symmetry at all."""
    sphere = trimesh.creation.icosphere(subdivisions=subdivisions)
    x, y, z = sphere.vertices.T
    bump = 0.35 * y + 0.25 * z**2 + 0.2 * np.exp(-8 * ((y - 0.6) ** 2 + (z - 0.6) ** 2))
    if not mirror_symmetric:
        bump = bump + 0.3 * x * (y + 0.5) + 0.15 * x
    vertices = sphere.vertices * (1.0 + bump)[:, None] * [1.0, 1.8, 1.0]
    return vertices, sphere.faces

def permuted(vertices, faces, seed=0):
    """The same mesh with its vertices re-indexed; ``order[new] = old``."""
    order = np.random.default_rng(seed).permutation(len(vertices))
    inverse = np.empty_like(order)
    inverse[order] = np.arange(len(order))
    return vertices[order], inverse[faces], order

def bend(vertices, radius=3.0):
    """Roll the long (y) axis onto a circle of ``radius``: a near-isometric bend."""
    x, y, z = vertices.T
    return np.stack([x, (radius - z) * np.sin(y / radius), radius - (radius - z) * np.cos(y / radius)], 1)

def geodesic_error(shape, p2p, truth, count=150):
    rows = np.random.default_rng(1).choice(len(truth), size=count, replace=False)
    d = dijkstra(shape.graph, directed=False, indices=truth[rows])
    return float(d[np.arange(count), p2p[rows]].mean())
