"""The draft of the automatic landmarks on coarse stand-ins, with the full shapes' own eigenfunctions.

The draft (:func:`.drafts.draft_active_map`) only has to pick the
orientation, pair the extremities and give the second estimate a start:
its descriptors, both candidates' ZoomOut, its full-resolution rounds and
its reflection check need no more than a few thousand vertices. On shapes
of more than ``PROXY_KEEP_FACTOR × draft_proxy_vertices`` vertices it runs
between proxies (:func:`.proxies.shape_proxy`) whose eigenfunctions are the
full shapes' own, averaged over each proxy vertex's cell
(:func:`restricted_spectrum`): no eigensolve, and a small map found there
is a map of the full shapes' spectra as it stands. The proxies' point map
is lifted (:func:`ib_addon.proxy.lift_point_map`), its C at the selection
size fitted on the full shapes' ZoomOut samples, and every vertex's match
searched about the lifted one (:func:`lifted_draft`).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.spatial import cKDTree

from ..maps import nearest_on_surface, surface_patches
from ..proxy import lift_point_map
from ..shape import Shape
from ..spectrum import Spectrum
from ..zoomout import fit_map
from .options import IntrinsicOptions
from .orientation import shape_outward_faces
from .proxies import shape_proxy
from .quality import map_quality
from .refinement import zoomout_rows


def uses_draft_proxy(options: IntrinsicOptions, source: Shape, target: Shape) -> bool:
    """Whether the draft runs on proxies: ``options.draft_proxy_vertices`` is set and both shapes have more than
    ``options.proxy_keep_factor`` times that many vertices."""
    count = options.draft_proxy_vertices
    return count > 0 and min(source.vertex_count, target.vertex_count) > options.proxy_keep_factor * count


def restricted_spectrum(shape: Shape, proxy: Shape, cluster: np.ndarray, k: int) -> Spectrum:
    """The shape's first k eigenpairs carried to its proxy: ``Φ_P(c) = Σ_{v ∈ c} A_v Φ(v) / Σ_{v ∈ c} A_v`` over
    the vertices v of each proxy vertex's cell c, the eigenvalues as they are.

    Eigenfunctions up to k = 100 vary little across a cell of a few
    vertices, so these are the proxy's eigenfunctions to within its
    discretisation, and a functional map between two proxies is one between
    the full shapes.
    """
    spectrum = shape.spectrum(k)
    n = shape.vertex_count
    averaging = sp.csr_matrix((shape.mass, (cluster, np.arange(n))), shape=(proxy.vertex_count, n))
    cell_mass = np.asarray(averaging.sum(axis=1)).ravel()
    return Spectrum(spectrum.eigenvalues.copy(), (averaging @ spectrum.eigenvectors) / cell_mass[:, None])


def draft_proxy(shape: Shape, k: int, options: IntrinsicOptions) -> tuple[Shape, np.ndarray, np.ndarray] | None:
    """The shape's proxy of about ``options.draft_proxy_vertices`` vertices (:func:`.proxies.shape_proxy`) with
    :func:`restricted_spectrum` as its spectrum, each vertex's proxy vertex and the proxy vertices' positions
    (in the shape's coordinates), all over the proxy's active vertices: a cell in no proxy triangle joins
    the nearest cell that is in one. None when the proxy is not in one piece (the draft then runs on the
    shape itself)."""
    proxy, cluster, vertices = shape_proxy(shape, options.draft_proxy_vertices, options.proxy_keep_factor)
    if proxy.pieces.count != 1:
        return None
    active = proxy.mesh.active_of_input.copy()
    used, loose = np.flatnonzero(active >= 0), np.flatnonzero(active < 0)
    if loose.size:
        active[loose] = active[used[cKDTree(vertices[used]).query(vertices[loose], k=1)[1]]]
    positions = np.empty((proxy.vertex_count, 3))
    positions[active[used]] = vertices[used]
    cluster = active[cluster]
    if proxy.spectrum_k < k:
        proxy.set_spectrum(restricted_spectrum(shape, proxy, cluster, k))
    return proxy, cluster, positions


def lifted_draft(source: Shape, target: Shape, size: int, options: IntrinsicOptions, proxies: tuple, draft):
    """A draft between the proxies (a :class:`.drafts.DraftMap`) as one of the full shapes.

    Each target vertex starts at its cell's match (:func:`~ib_addon.proxy.lift_point_map`); C at the selection
    size s is fitted to that point map on ZoomOut's samples (:func:`~ib_addon.zoomout.fit_map`), and every
    vertex's match is ``NN(Φ_N[:, :s], Φ_M[:, :s] Cᵀ)`` searched about its start
    (:func:`~ib_addon.maps.nearest_on_surface`). The figures are those of that point map; the orientation
    candidates' are the proxies'.
    """
    from .drafts import DraftMap

    (source_proxy, source_cluster, source_vertices), (target_proxy, target_cluster, target_vertices) = proxies
    lifted = lift_point_map(draft.p2p, target_cluster, target_vertices, source.mesh.vertices, source_vertices)
    samples = zoomout_rows(source, target, np.zeros((0, 2), dtype=np.int64), options)
    rows, weights = samples[0], samples[1]
    selection = min(max(options.selection_size, options.initial_size), size)
    phi_m = source.spectrum(size).eigenvectors[:, :selection]
    phi_n = target.spectrum(size).eigenvectors[:, :selection]
    functional_map = fit_map(phi_n[rows], weights, phi_m[lifted[rows]])
    p2p = nearest_on_surface(phi_m @ functional_map.T, phi_n, surface_patches(source), start=lifted)
    oriented = (shape_outward_faces(source), shape_outward_faces(target))
    return DraftMap(functional_map, p2p, map_quality(source, target, p2p, oriented), draft.candidate, draft.candidates,
                    samples, None, oriented, (source_proxy.vertex_count, target_proxy.vertex_count))
