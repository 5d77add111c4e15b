"""A shape: its prepared mesh, operators and lazily computed spectrum."""

from __future__ import annotations

from functools import cached_property

import numpy as np
import scipy.sparse as sp

from .errors import InputError
from .laplacian import cotangent_stiffness, lumped_mass
from .mesh import PreparedMesh, prepare_mesh
from .pieces import Pieces, faces_within, mesh_pieces
from .sampling import edge_graph, farthest_point_samples, mesh_edges, sample_count, uniform_cells
from .spectrum import Spectrum, laplacian_spectrum


class Shape:
    """A triangle mesh with its Laplace–Beltrami operator.

    Arrays that a user passes in or gets back are indexed like the input's
    vertices; the operators and the spectrum live on the active vertices
    (see :mod:`ib_addon.mesh`), reached through :meth:`from_input` and
    :meth:`to_input`.
    """

    def __init__(self, vertices, faces, *, weld: bool = True, name: str = ""):
        self.mesh: PreparedMesh = prepare_mesh(vertices, faces, weld=weld)
        self.name = name
        self._spectrum: Spectrum | None = None
        #: The last indicator basis built on this shape, with the parameters it was built for
        #: (kept by :func:`ib_addon.transfer.shape_basis`; dropped with the spectrum).
        self.kept_basis: tuple[tuple, object] | None = None
        #: :meth:`cells` kept per count.
        self.cells_by_count: dict[int, tuple[np.ndarray, np.ndarray]] = {}

    @classmethod
    def from_file(cls, path, *, weld: bool = True) -> "Shape":
        """Load any mesh trimesh reads, keeping the file's vertex order."""
        from .io import load_mesh

        vertices, faces = load_mesh(path)
        try:
            return cls(vertices, faces, weld=weld, name=str(path))
        except InputError as error:  # say which file
            raise InputError(f"{path}: {error}") from None

    @property
    def input_vertex_count(self) -> int:
        return self.mesh.input_vertex_count

    @property
    def vertex_count(self) -> int:
        """Number of active vertices (those the computation runs on)."""
        return self.mesh.vertex_count

    @cached_property
    def stiffness(self) -> sp.csr_matrix:
        """Cotangent stiffness W of the unit-area mesh (eq. 4)."""
        return cotangent_stiffness(self.mesh.vertices, self.mesh.faces)

    @cached_property
    def mass(self) -> np.ndarray:
        """Lumped mass diagonal A of the unit-area mesh; sums to 1."""
        return lumped_mass(self.mesh.vertices, self.mesh.faces)

    @cached_property
    def input_mass(self) -> np.ndarray:
        """Mass per input vertex: an active vertex's area shared among its welded copies, 0 when loose."""
        index = self.mesh.active_of_input
        used = index >= 0
        copies = np.bincount(index[used], minlength=self.vertex_count)
        out = np.zeros(self.input_vertex_count)
        out[used] = self.mass[index[used]] / copies[index[used]]
        return out

    @cached_property
    def edges(self) -> np.ndarray:
        """The mesh's edges, each once, as sorted vertex pairs (e × 2)."""
        return mesh_edges(self.mesh.faces)

    @cached_property
    def graph(self) -> sp.csr_matrix:
        """Edge graph with Euclidean edge lengths, for geodesic distances."""
        return edge_graph(self.mesh.vertices, self.mesh.faces, self.edges)

    @cached_property
    def pieces(self) -> Pieces:
        """The connected pieces (:func:`~ib_addon.pieces.mesh_pieces`), labelled once."""
        return mesh_pieces(self.mesh.faces, self.vertex_count)

    @cached_property
    def main_piece(self) -> tuple["Shape", np.ndarray]:
        """The connected piece with the largest area as its own shape, and its vertices' indices in this one.

        ``(self, all active vertices)`` when the shape is connected. Kept, so
        the piece's spectrum (and reflection) are computed once per shape,
        not once per map.
        """
        if self.pieces.count == 1:
            return self, np.arange(self.vertex_count)
        keep = self.pieces.largest(self.mass)
        faces = faces_within(self.mesh.faces, keep, self.vertex_count)
        return Shape(self.mesh.vertices[keep], faces, weld=False), keep

    def spectrum(self, k: int) -> Spectrum:
        """The first k eigenpairs; computed once, truncated for smaller k."""
        if self._spectrum is None or self._spectrum.k < k:
            self._spectrum = laplacian_spectrum(self.stiffness, self.mass, k, pieces=self.pieces)
        return self._spectrum.truncated(k)

    @property
    def spectrum_k(self) -> int:
        """How many eigenpairs are computed so far (0: none)."""
        return 0 if self._spectrum is None else self._spectrum.k

    def set_spectrum(self, spectrum: Spectrum) -> None:
        """Use a spectrum computed elsewhere (for instance loaded from a cache); a basis kept from the old one is dropped."""
        if spectrum.eigenvectors.shape[0] != self.vertex_count:
            raise ValueError("the spectrum does not belong to this mesh")
        self._spectrum = spectrum
        self.kept_basis = None

    def farthest_point_samples(self, ratio: float, seed: int = 0, max_samples: int = 0, among=None) -> np.ndarray:
        """Geodesic farthest-point samples (active vertex indices): ``ratio`` of the vertices, at most ``max_samples`` (> 0).

        ``among`` (active vertex indices, whole pieces), if given, restricts
        the samples and the count to those vertices.
        """
        if among is None:
            return farthest_point_samples(self.graph, sample_count(self.vertex_count, ratio, max_samples), seed)
        among = np.asarray(among, dtype=np.int64)
        graph = self.graph[among][:, among]
        return among[farthest_point_samples(graph, sample_count(among.size, ratio, max_samples), seed)]

    def cells(self, count: int) -> tuple[np.ndarray, np.ndarray]:
        """``count`` vertices drawn uniformly and each vertex's nearest of them (:func:`~ib_addon.sampling.uniform_cells`), kept."""
        if count not in self.cells_by_count:
            self.cells_by_count[count] = uniform_cells(self.graph, count)
        return self.cells_by_count[count]

    def to_input(self, values: np.ndarray, fill: float = 0.0) -> np.ndarray:
        return self.mesh.to_input(values, fill)

    def from_input(self, values: np.ndarray) -> np.ndarray:
        return self.mesh.from_input(values)
