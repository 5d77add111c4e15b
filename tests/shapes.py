"""Test shapes shared by the core tests and the Blender scenarios."""

import numpy as np
import trimesh

#: Directions of the star's arms: unequal lengths, so the shape has no symmetry to confuse a map.
ARMS = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=float)
LENGTHS = np.array([1.6, 1.3, 1.1, 1.45, 0.9, 1.25])


def star(bend: float = 0.0, lengths=LENGTHS):
    """A sphere with six smooth arms of unequal ``lengths`` (along ``ARMS``); ``bend`` curls the arms about the z axis."""
    mesh = trimesh.creation.icosphere(subdivisions=4)
    v = np.asarray(mesh.vertices)
    cosines = v @ ARMS.T
    radius = 1.0 + (np.asarray(lengths) * np.exp(-((1.0 - cosines) / 0.06) ** 2)).sum(axis=1)
    points = v * radius[:, None]
    if bend:
        angle = bend * np.linalg.norm(points[:, :2], axis=1) ** 2
        c, s = np.cos(angle), np.sin(angle)
        points = np.stack([c * points[:, 0] - s * points[:, 1], s * points[:, 0] + c * points[:, 1], points[:, 2]], axis=1)
    return points, np.asarray(mesh.faces)


def arm_tips(vertices):
    """Index of the vertex farthest along each arm's direction."""
    return np.argmax(vertices @ ARMS.T, axis=0)


def bend(points: np.ndarray, twist: float = 0.6) -> np.ndarray:
    """A smooth non-rigid deformation: a twist about z growing with z, a stretch along z (same connectivity)."""
    angle = twist * points[:, 2]
    c, s = np.cos(angle), np.sin(angle)
    x = c * points[:, 0] - s * points[:, 1]
    y = s * points[:, 0] + c * points[:, 1]
    return np.stack([x * (1.0 + 0.2 * points[:, 2]), y, 1.3 * points[:, 2]], axis=1)


def bent_reindexed(vertices, faces, seed: int = 0):
    """A bent copy whose vertices come in a random order: neither the identity nor a spatial map fits it.

    Returns its vertices, faces and ``order`` (its vertex i is vertex ``order[i]`` of the input).
    """
    order = np.random.default_rng(seed).permutation(len(vertices))
    return bend(np.asarray(vertices))[order], np.argsort(order)[np.asarray(faces)], order
