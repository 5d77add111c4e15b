"""Consistent outward winding, and how well a point map keeps orientation."""

from __future__ import annotations

import weakref

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import breadth_first_order, connected_components


def winding_is_consistent(faces: np.ndarray, vertex_count: int) -> bool:
    """True when no directed edge is used twice: neighbouring triangles agree on their winding."""
    directed = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2).astype(np.int64)
    codes = directed[:, 0] * vertex_count + directed[:, 1]
    return np.unique(codes).size == codes.size


def consistent_winding(faces: np.ndarray, vertex_count: int) -> np.ndarray:
    """Flip triangles so that neighbours across each two-sided edge agree on their winding.

    Two triangles sharing the edge {a, b} agree when one runs a→b and the
    other b→a. A breadth-first walk over the triangles (across edges with
    exactly two triangles) fixes each triangle's flip from its parent's;
    each piece's lowest-numbered triangle keeps its winding, and
    non-orientable pieces keep whatever the walk gives.
    """
    m = faces.shape[0]
    directed = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2).astype(np.int64)
    owner = np.repeat(np.arange(m), 3)
    undirected = np.sort(directed, axis=1)
    codes = undirected[:, 0] * vertex_count + undirected[:, 1]
    order = np.argsort(codes, kind="stable")
    sorted_codes = codes[order]
    starts = np.flatnonzero(np.r_[True, sorted_codes[1:] != sorted_codes[:-1]])
    counts = np.diff(np.r_[starts, codes.size])
    pairs = starts[counts == 2]
    first, second = order[pairs], order[pairs + 1]
    # same direction on both sides: the two triangles disagree
    disagree = (directed[first, 0] == directed[second, 0]).astype(np.float64)
    f1, f2 = owner[first], owner[second]
    link = np.r_[f1 * m + f2, f2 * m + f1]
    link_order = np.argsort(link)
    link, link_disagree = link[link_order], np.r_[disagree, disagree][link_order] > 0
    # one walk over every piece: an extra node m joined to each piece's lowest-numbered triangle,
    # so the cost stays linear however many pieces there are
    graph = sp.coo_matrix((np.ones(2 * f1.size), (np.r_[f1, f2], np.r_[f2, f1])), shape=(m, m))
    _, piece = connected_components(graph, directed=False)
    roots = np.unique(piece, return_index=True)[1]
    hub = np.full(roots.size, m)
    graph = sp.coo_matrix(
        (np.ones(2 * f1.size + 2 * roots.size), (np.r_[f1, f2, hub, roots], np.r_[f2, f1, roots, hub])), shape=(m + 1, m + 1)
    ).tocsr()
    visit, parent = breadth_first_order(graph, m, directed=False, return_predecessors=True)
    children = visit[1:]
    parents = parent[children]
    relative = np.zeros(children.size, dtype=bool)
    inner = parents < m
    relative[inner] = link_disagree[np.searchsorted(link, children[inner] * m + parents[inner])]
    state = [False] * (m + 1)
    for face, up, rel in zip(children.tolist(), parents.tolist(), relative.tolist()):
        state[face] = state[up] ^ rel
    flip = np.asarray(state[:m], dtype=bool)
    fixed = faces.copy()
    fixed[flip] = fixed[flip][:, ::-1]
    return fixed


def outward_faces(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """The triangles with a consistent winding per connected piece, normals pointing outward.

    Orientation terms and scores compare normals across two meshes, so both
    must be wound the same way; scans and remeshes are not always. The
    winding is first made consistent (:func:`consistent_winding`, skipped
    when no directed edge is used twice), then each connected piece is
    flipped when its signed volume ``Σ det(v0, v1, v2) / 6`` (about the
    piece's centroid) is negative.
    """
    faces = np.asarray(faces, dtype=np.int64)
    n = vertices.shape[0]
    if not winding_is_consistent(faces, n):
        faces = consistent_winding(faces, n)
    adjacency = sp.coo_matrix((np.ones(faces.size), (faces.reshape(-1), np.roll(faces, 1, axis=1).reshape(-1))), shape=(n, n))
    count, label = connected_components(adjacency, directed=False)
    piece = label[faces[:, 0]]
    centre = np.zeros((count, 3))
    np.add.at(centre, label, vertices)
    centre /= np.maximum(np.bincount(label, minlength=count), 1)[:, None]
    corners = vertices[faces] - centre[piece][:, None, :]
    volume = np.bincount(piece, weights=np.linalg.det(corners), minlength=count)
    flip = volume[piece] < 0
    faces = faces.copy()
    faces[flip] = faces[flip][:, ::-1]
    return faces


#: :func:`shape_outward_faces` kept per shape, for as long as the shape lives.
_OUTWARD: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def shape_outward_faces(shape) -> np.ndarray:
    """:func:`outward_faces` of a :class:`~ib_addon.shape.Shape`'s mesh, worked out once per shape (the draft,
    the second estimate and every figure of a map need them)."""
    if shape not in _OUTWARD:
        _OUTWARD[shape] = outward_faces(shape.mesh.vertices, shape.mesh.faces)
    return _OUTWARD[shape]


#: :func:`shape_vertex_normals` kept per shape, for as long as the shape lives.
_NORMALS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def shape_vertex_normals(shape) -> np.ndarray:
    """:func:`vertex_normals` of a :class:`~ib_addon.shape.Shape` with its faces oriented outwards
    (:func:`shape_outward_faces`), worked out once per shape."""
    if shape not in _NORMALS:
        _NORMALS[shape] = vertex_normals(shape.mesh.vertices, shape_outward_faces(shape))
    return _NORMALS[shape]


def vertex_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Area-weighted vertex normals: the sum of the incident faces' ``(v1-v0)×(v2-v0)``, normalised."""
    cross = np.cross(vertices[faces[:, 1]] - vertices[faces[:, 0]], vertices[faces[:, 2]] - vertices[faces[:, 0]])
    normals = np.zeros_like(vertices)
    for c in range(3):
        np.add.at(normals, faces[:, c], cross)
    return normals / np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-300)


def orientation_score(
    source_vertices: np.ndarray,
    source_normals: np.ndarray,
    target_faces: np.ndarray,
    target_areas: np.ndarray,
    p2p: np.ndarray,
) -> float:
    """Share of the target's area whose image keeps its orientation, in [0, 1].

    A target triangle (a, b, c) goes to the source triangle
    ``(x_p2p[a], x_p2p[b], x_p2p[c])``; it keeps orientation when that
    triangle's normal agrees with the source surface normal there
    (the sum of the three vertex normals). Triangles collapsed to a segment
    or a point count for neither. A mirror-flipped map (left ↔ right) scores
    near 0, a correct one near 1.
    """
    corners = p2p[target_faces]
    x = source_vertices[corners]
    mapped = np.cross(x[:, 1] - x[:, 0], x[:, 2] - x[:, 0])
    reference = source_normals[corners].sum(axis=1)
    sign = np.sign(np.einsum("ij,ij->i", mapped, reference))
    kept = float(target_areas[sign > 0].sum())
    flipped = float(target_areas[sign < 0].sum())
    return kept / (kept + flipped) if kept + flipped > 0 else 0.5


def orientation_field(
    source_vertices: np.ndarray,
    source_normals: np.ndarray,
    target_vertices: np.ndarray,
    target_faces: np.ndarray,
    target_mass: np.ndarray,
    target_stiffness,
    p2p: np.ndarray,
    smoothing: float = 1e-3,
) -> np.ndarray:
    """Per target vertex, how much the point map keeps orientation around it, in [-1, 1].

    Each target triangle scores +1 (kept), -1 (reversed) or 0 (collapsed)
    as in :func:`orientation_score`; vertex v sums ``score · area / 3`` over
    its triangles (at most its lumped mass A_v in size), and the sums are
    smoothed by one implicit heat step ``(A + t W) u = s`` with
    ``t = smoothing`` (on a unit-area shape the radius is about √t). The
    field u is near -1 where a part is mirrored (a reflected head or
    hand), near +1 where the map is right and near 0 where it is noise.
    """
    import scipy.sparse.linalg as spla

    corners = p2p[target_faces]
    x = source_vertices[corners]
    mapped = np.cross(x[:, 1] - x[:, 0], x[:, 2] - x[:, 0])
    sign = np.sign(np.einsum("ij,ij->i", mapped, source_normals[corners].sum(axis=1)))
    t = target_vertices[target_faces]
    areas = 0.5 * np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1)
    scores = np.bincount(target_faces.reshape(-1), weights=np.repeat(sign * areas / 3.0, 3), minlength=target_mass.size)
    system = (sp.diags(target_mass) + smoothing * target_stiffness).tocsc()
    return spla.spsolve(system, scores)
