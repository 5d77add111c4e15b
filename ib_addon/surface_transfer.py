"""Surface transfer: weights onto a target that lies around part of the source (garments, parts, scans).

After Abdrashitov, Raichstat, Monsef, Saraiva, Jacobson, "Robust Skin
Weights Transfer via Weight Inpainting" (SIGGRAPH Asia 2023):

1. every target vertex takes the closest point of the source surface, as
   placed in space (:func:`closest_matches`);
2. the match is accepted where it is near (within ``distance`` times the
   source's bounding-box diagonal) and the normals agree (within
   ``angle`` degrees; a flipped normal counts as agreeing when
   ``flipped_normals`` is on) (:func:`accepted_matches`);
3. accepted vertices take the source's weights interpolated at their
   closest point; the others are inpainted by minimising a smoothness
   energy with the accepted ones fixed, one sparse solve per connected
   piece of the target (:func:`inpaint`); a piece with no accepted vertex
   keeps the closest points' weights;
4. optional smoothing passes over the inpainted vertices and their
   neighbours (:func:`smooth_inpainted`).

The energy's null space holds the constants, so rows that sum to one on the
accepted vertices sum to one on the inpainted ones as well (up to the
solver's precision): skin weights stay a partition of unity.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu

from .alignment import SurfaceIndex, SurfacePoints
from .errors import InputError
from .laplacian import cotangent_stiffness, lumped_mass
from .maps import barycentric_matrix
from .pieces import mesh_pieces
from .correspondence.orientation import outward_faces, vertex_normals

#: The paper's thresholds: distance as a share of the source's bounding-box diagonal, and normal angle in degrees.
DEFAULT_DISTANCE = 0.05
DEFAULT_ANGLE = 30.0

#: Below this share of the target's area accepted, the target does not lie on the source as placed: refused.
MIN_ACCEPTED_SHARE = 0.05

#: A face whose area is below this share of the median face area is left out of the inpainting's Laplacian
#: (its cotangents are unbounded; it adds no area).
DEGENERATE_FACE_SHARE = 1e-8


@dataclass(frozen=True)
class SurfaceOptions:
    """Parameters of the surface transfer.

    Attributes:
        distance: accept a closest point within this share of the source's bounding-box diagonal (the paper: 0.05).
        angle: … and whose normal makes at most this angle (degrees) with the target vertex's normal (the paper: 30).
        flipped_normals: a target piece wound the other way round has its normals turned back before the test.
        smoothing: smoothing passes over the inpainted vertices and their neighbours (0: none).
    """

    distance: float = DEFAULT_DISTANCE
    angle: float = DEFAULT_ANGLE
    flipped_normals: bool = True
    smoothing: int = 0

    def __post_init__(self):
        if not (0.0 < self.distance < float("inf")):
            raise InputError(f"the surface distance threshold must be a finite number > 0, got {self.distance}")
        if not (0.0 < self.angle <= 180.0):
            raise InputError(f"the surface normal angle must lie in (0, 180] degrees, got {self.angle}")
        if int(self.smoothing) != self.smoothing or self.smoothing < 0:
            raise InputError(f"smoothing passes must be an integer >= 0, got {self.smoothing}")


@dataclass
class SurfaceMatch:
    """Each active target vertex's closest source point and whether it was accepted.

    ``hit``: the closest points (source faces, barycentric weights, distances in input units);
    ``accepted``: (n_N,) bool; ``diagonal``: the source's bounding-box diagonal (input units);
    ``normal_agreement``: (n_N,) cosine of the angle between the normals (absolute with flipped normals).
    """

    hit: SurfacePoints
    accepted: np.ndarray
    diagonal: float
    normal_agreement: np.ndarray
    options: SurfaceOptions
    source_faces: np.ndarray

    def pull_back(self, source_count: int) -> sp.csr_matrix:
        """Π (n_N × n_M): the barycentric weights of each target vertex's closest point."""
        return barycentric_matrix(self.source_faces, self.hit.face, self.hit.weights, source_count)


def input_points(shape) -> np.ndarray:
    """A shape's active vertices in the input's own placement and units."""
    return shape.mesh.vertices / shape.mesh.scale


def bounding_diagonal(points: np.ndarray) -> float:
    """Length of the axis-aligned bounding box's diagonal: ``|max x - min x|``."""
    return float(np.linalg.norm(points.max(axis=0) - points.min(axis=0))) if points.size else 0.0


#: What this module computes once per shape (surface index, vertex normals), for as long as the shape lives.
_KEPT: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def kept(shape, name: str, build):
    """``build()`` computed once per shape and ``name``, then kept with the shape."""
    values = _KEPT.setdefault(shape, {})
    if name not in values:
        values[name] = build()
    return values[name]


def source_index(shape) -> SurfaceIndex:
    """The shape's surface in input units, prepared for closest-point queries, kept with the shape."""
    return kept(shape, "surface index", lambda: SurfaceIndex(input_points(shape), shape.mesh.faces))


def shape_normals(shape) -> np.ndarray:
    """Area-weighted vertex normals (input units) of the consistently wound faces (:func:`orientation.outward_faces`), kept."""
    def build():
        points = input_points(shape)
        return vertex_normals(points, outward_faces(points, shape.mesh.faces))
    return kept(shape, "vertex normals", build)


def closest_matches(source, target) -> SurfacePoints:
    """Closest point of the source surface to every active target vertex, as placed (input units)."""
    return source_index(source).closest(input_points(target))


def piece_labels(shape) -> np.ndarray:
    """Connected piece of each active vertex (:attr:`Shape.pieces`)."""
    return shape.pieces.label


def normal_agreement(source, target, hit: SurfacePoints, near: np.ndarray, flipped: bool) -> np.ndarray:
    """``cos θ = n_N(y) · n_M(p(y))`` per target vertex, with ``n_M(p)`` the source normals interpolated at the
    closest point ``p(y)``.

    With ``flipped``, a target piece wound the other way round is turned back first: its normals are
    negated when ``Σ_{y near} A_y cos θ(y) < 0`` over its ``near`` vertices (within the distance
    threshold). Only a whole piece flips, so a vertex facing the wrong surface (a trouser leg's inside
    pushed onto the other leg) is still told apart. A vertex without a usable normal on either side
    (a lone or cancelled normal) gets 1: the distance alone decides there.
    """
    source_normals = shape_normals(source)
    at_hit = np.einsum("ij,ijk->ik", hit.weights, source_normals[source.mesh.faces[hit.face]])
    length = np.linalg.norm(at_hit, axis=1)
    target_normals = shape_normals(target)
    usable = (length > 1e-6) & (np.linalg.norm(target_normals, axis=1) > 0.5)
    cosine = np.where(usable, np.einsum("ij,ij->i", target_normals, at_hit / np.maximum(length, 1e-300)[:, None]), 1.0)
    if flipped:
        labels = piece_labels(target)
        votes = np.bincount(labels, target.mass * cosine * (near & usable), minlength=labels.max() + 1)
        cosine = np.where(usable, cosine * np.where(votes[labels] < 0, -1.0, 1.0), 1.0)
    return cosine


def accepted_matches(distance: np.ndarray, agreement: np.ndarray, diagonal: float, options: SurfaceOptions) -> np.ndarray:
    """Accepted where ``d(y) ≤ distance · diag(M)`` and ``cos θ(y) ≥ cos(angle)`` (the paper's §4.1 test)."""
    return (distance <= options.distance * diagonal) & (agreement >= np.cos(np.radians(options.angle)) - 1e-12)


def match_surfaces(source, target, options: SurfaceOptions = SurfaceOptions(), hit: SurfacePoints | None = None) -> SurfaceMatch:
    """Closest points, normal agreement and acceptance (steps 1–2 of the module docstring)."""
    if hit is None:
        hit = closest_matches(source, target)
    diagonal = bounding_diagonal(input_points(source))
    near = hit.distance <= options.distance * diagonal
    agreement = normal_agreement(source, target, hit, near, options.flipped_normals)
    accepted = accepted_matches(hit.distance, agreement, diagonal, options)
    return SurfaceMatch(hit, accepted, diagonal, agreement, options, source.mesh.faces)


def usable_faces(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """The faces whose area is at least ``DEGENERATE_FACE_SHARE`` of the median face area."""
    cross = np.cross(vertices[faces[:, 1]] - vertices[faces[:, 0]], vertices[faces[:, 2]] - vertices[faces[:, 0]])
    area = np.linalg.norm(cross, axis=1)
    if area.size == 0:
        return faces
    return faces[area >= DEGENERATE_FACE_SHARE * max(float(np.median(area)), np.finfo(float).tiny)]


def smoothness_energy(vertices: np.ndarray, faces: np.ndarray) -> sp.csr_matrix:
    """``Q = -L + L M⁻¹ L`` (Abdrashitov et al. 2023, eq. 4), with ``L = -W`` the cotangent Laplacian.

    W is the positive semi-definite cotangent stiffness (:func:`laplacian.cotangent_stiffness`, eq. 4 of
    the indicator-basis paper) and M the lumped mass (a zero mass floored at 1e-12 of the mean), so
    ``Q = W + W M⁻¹ W``: a Dirichlet term and a Laplacian-energy term, positive semi-definite, with the
    constants in its null space (``Q 1 = 0``).
    """
    stiffness = cotangent_stiffness(vertices, faces)
    mass = lumped_mass(vertices, faces)
    mass = np.maximum(mass, 1e-12 * max(float(mass.mean()), np.finfo(float).tiny))
    return (stiffness + stiffness @ sp.diags(1.0 / mass) @ stiffness).tocsr()


def inpaint(energy: sp.spmatrix, known: np.ndarray, values: np.ndarray, labels: np.ndarray) -> np.ndarray:
    """Minimise ``trace(Xᵀ Q X)`` over the unknown rows with ``X[known] = values[known]``, one solve per piece.

    The minimiser solves ``Q_uu X_u = -Q_uk X_k`` (the paper's eq. 5) on each connected piece
    (``labels``) holding a known vertex; rows of a piece without one keep ``values``. Only the columns
    that are non-zero on a piece's known rows are solved (the others are 0 there).
    """
    out = np.array(values, dtype=np.float64, copy=True)
    energy = sp.csr_matrix(energy)
    unknown_all = ~known
    for piece in np.unique(labels[unknown_all]):
        members = labels == piece
        unknown = np.flatnonzero(members & unknown_all)
        fixed = np.flatnonzero(members & known)
        if fixed.size == 0:
            continue
        columns = np.flatnonzero(np.any(values[fixed] != 0, axis=0))
        out[unknown] = 0.0
        if columns.size == 0:
            continue
        q_uu = energy[unknown][:, unknown].tocsc()
        q_uk = energy[unknown][:, fixed]
        rhs = -(q_uk @ values[np.ix_(fixed, columns)])
        # a tiny diagonal shift keeps the factorisation defined where a piece is nearly singular
        shift = 1e-12 * max(float(np.abs(q_uu.diagonal()).max()), np.finfo(float).tiny)
        solved = splu((q_uu + shift * sp.identity(unknown.size, format="csc")).tocsc()).solve(np.asarray(rhs))
        out[np.ix_(unknown, columns)] = solved
    return out


def neighbour_matrix(faces: np.ndarray, count: int) -> sp.csr_matrix:
    """The uniform averaging operator: ``(A x)_i = mean of x over i's edge neighbours`` (identity on lone vertices)."""
    rows = np.concatenate([faces[:, 0], faces[:, 1], faces[:, 2], faces[:, 1], faces[:, 2], faces[:, 0]])
    cols = np.concatenate([faces[:, 1], faces[:, 2], faces[:, 0], faces[:, 0], faces[:, 1], faces[:, 2]])
    adjacency = sp.csr_matrix((np.ones(rows.size), (rows, cols)), shape=(count, count))
    adjacency.data[:] = 1.0
    degree = np.asarray(adjacency.sum(axis=1)).ravel()
    lone = degree == 0
    return (sp.diags(1.0 / np.maximum(degree, 1)) @ adjacency + sp.diags(lone.astype(float))).tocsr()


def smooth_inpainted(values: np.ndarray, faces: np.ndarray, inpainted: np.ndarray, passes: int, step: float = 0.5) -> np.ndarray:
    """``passes`` steps of ``x ← (1 - s) x + s · mean of neighbours`` with s = ``step``, on the inpainted
    vertices and their one-ring only (the paper's optional smoothing; row sums are kept)."""
    if passes <= 0 or not np.any(inpainted):
        return values
    average = neighbour_matrix(faces, values.shape[0])
    region = inpainted.copy()
    region[np.unique(faces[np.any(inpainted[faces], axis=1)])] = True
    out = values.copy()
    for _ in range(passes):
        moved = (1.0 - step) * out + step * (average @ out)
        out[region] = moved[region]
    return out


@dataclass
class SurfaceResult:
    """Weights per active target vertex and the figures of the run."""

    weights: np.ndarray
    accepted: np.ndarray
    figures: dict
    pulled: np.ndarray  # the closest points' weights, Π values


def surface_weights(source, target, values: np.ndarray, match: SurfaceMatch) -> SurfaceResult:
    """Weights on the target's active vertices from ``values`` on the source's active vertices (steps 3–4).

    Accepted rows: ``Π values`` (the closest point's barycentric interpolation). Rejected rows:
    :func:`inpaint` on the target with the energy of :func:`smoothness_energy` (degenerate faces left
    out, :func:`usable_faces`), then :func:`smooth_inpainted` passes.
    """
    pulled = match.pull_back(source.vertex_count) @ values
    accepted = match.accepted
    points = input_points(target)
    faces = usable_faces(points, target.mesh.faces)
    count = target.vertex_count
    labels = mesh_pieces(faces, count).label  # pieces joined by the usable faces only
    if np.all(accepted):
        out = pulled
    else:
        # a common length scale keeps the energy's entries O(1): the target at unit area
        scale = 1.0 / np.sqrt(max(float(lumped_mass(points, faces).sum()), np.finfo(float).tiny)) if faces.shape[0] else 1.0
        out = inpaint(smoothness_energy(points * scale, faces), accepted, pulled, labels)
        out = smooth_inpainted(out, faces, ~accepted, match.options.smoothing)
    mass = target.mass
    orphan = np.zeros(count, dtype=bool)
    for piece in np.unique(labels[~accepted]):
        if not np.any(accepted[labels == piece]):
            orphan |= labels == piece
    figures = {
        "accepted_share": round(float(mass @ accepted / mass.sum()), 4),
        "rejected_vertices": int(np.count_nonzero(~accepted)),
        "pieces": int(labels.max() + 1) if labels.size else 0,
        "pieces_without_accepted_vertex": int(np.unique(labels[orphan]).size),
        "distance_threshold": round(match.options.distance * match.diagonal, 6),
        "angle_threshold": match.options.angle,
    }
    return SurfaceResult(out, accepted, figures, pulled)
