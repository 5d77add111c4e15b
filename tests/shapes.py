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
