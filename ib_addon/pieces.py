"""Connected pieces of a mesh, labelled once: the largest piece and the others.

A character mesh often comes in several pieces (a body, eyes, teeth,
buttons). The spectrum is taken per piece (:func:`spectrum.spectral_vertices`),
small pieces get an indicator atom of their own
(:func:`indicator_basis.piece_indicators`), and the intrinsic map matches
the largest pieces, the others following them
(:mod:`correspondence.other_pieces`). All of them read the labels made here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components


@dataclass(frozen=True)
class Pieces:
    """``count`` connected pieces and the ``label`` (0 … count-1) of each vertex."""

    count: int
    label: np.ndarray

    def areas(self, mass: np.ndarray) -> np.ndarray:
        """Area of each piece: ``Σ_{v ∈ P} a_v``."""
        return np.bincount(self.label, weights=mass, minlength=self.count)

    def largest(self, mass: np.ndarray) -> np.ndarray:
        """The vertices of the piece with the largest area (of the first such piece on a tie)."""
        return np.flatnonzero(self.label == int(np.argmax(self.areas(mass))))


def connected_pieces(adjacency: sp.spmatrix) -> Pieces:
    """The connected components of a vertex adjacency (any n × n matrix whose stored entries are the edges)."""
    count, label = connected_components(adjacency, directed=False)
    return Pieces(int(count), label)


def face_adjacency(faces: np.ndarray, vertex_count: int) -> sp.coo_matrix:
    """The vertex adjacency of a triangle list: each corner to the next one (n × n)."""
    faces = np.asarray(faces)
    rows, columns = faces.reshape(-1), np.roll(faces, 1, axis=1).reshape(-1)
    return sp.coo_matrix((np.ones(faces.size), (rows, columns)), shape=(vertex_count, vertex_count))


def mesh_pieces(faces: np.ndarray, vertex_count: int) -> Pieces:
    """The mesh's connected pieces across shared vertices."""
    return connected_pieces(face_adjacency(faces, vertex_count))


def faces_within(faces: np.ndarray, keep: np.ndarray, vertex_count: int) -> np.ndarray:
    """The triangles of whole pieces ``keep`` (vertex indices), renumbered to positions in ``keep``."""
    renumber = np.full(vertex_count, -1, dtype=np.int64)
    renumber[keep] = np.arange(keep.size)
    kept = renumber[faces]
    return kept[kept[:, 0] >= 0]
