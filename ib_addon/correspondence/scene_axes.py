"""The scene's axes: a mesh's plane of symmetry, the frame it shows, and the turn between two placements.

Meshes in one scene share the scene's up and forward axes (turned, moved
and scaled, never reflected). A body at rest, sitting or with its arms up
shows them through its plane of symmetry (:func:`symmetric_plane`,
:func:`coordinate_frame`); a posed body through its torso's
(:func:`core_frame`). :func:`shared_frame` takes them from the two meshes,
and :func:`shared_turn` finds the proper turn, keeping those axes, that
places the target as its images are placed. :mod:`.symmetry` judges a
map's sides in that frame.
"""

from __future__ import annotations

import weakref
from typing import Callable

import numpy as np
from scipy.spatial import cKDTree

from .extremities import shape_average_geodesic_distance

#: The source's symmetry normal within this cosine of a coordinate axis: the scene's axes may be shared.
SHARED_AXIS_COS = 0.9
#: Correlations of the up and forward coordinates (target against images) a shared placement needs.
SHARED_UP_CORRELATION = 0.8
SHARED_FORWARD_CORRELATION = 0.3
#: Correlation of the forward components of the target's vertex normals and their images' that decides the
#: forward sign by itself (:func:`shared_turn`). Normals keep facing forward where a pose moves the points: with
#: the true maps of ``bench bodies --per-family 10`` (the 32 pairs with a shared frame) 0.82–0.99, where the
#: coordinates gave 0.20–0.99 (walking onto sitting 0.20, below ``SHARED_FORWARD_CORRELATION``).
SHARED_FORWARD_NORMAL_CORRELATION = 0.5
#: A mesh's plane of symmetry (:func:`symmetry_normal`) is taken for the scene's lateral axis only when reflecting
#: the mesh across it moves its points by at most this share of the square root of its area (mean distance to the
#: nearest vertex, :func:`symmetry_gap`): on ``bench bodies``' meshes 0.000–0.024 at rest, sitting and arms up,
#: 0.045–0.062 walking, waving or with the torso twisted, where the plane found is no plane of the body (8 of those
#: 22 named the forward axis lateral).
SYMMETRIC_GAP = 0.03
#: Source points sampled for the plane of symmetry.
SYMMETRY_SAMPLES = 3000
#: A posed body's core (:func:`core_frame`): this share of its area, the vertices of smallest average geodesic
#: distance (the torso, without the limbs and the head's top).
CORE_SHARE = 0.4
#: The core's reflections across the two coordinate planes that hold the up axis: the closer one names the
#: lateral axis when its gap is at most this share of the other's. A torso bent forward keeps its plane of
#: symmetry, so this decides there, where its horizontal extent does not (:data:`CORE_WIDTH_RATIO`). On the 20
#: subjects of ``bench bodies`` in the 13 poses of :mod:`bench.makehuman` no gap ratio at most 0.7 named a wrong
#: axis; of 200 random bodies in random poses turned up to 20° about up (:mod:`bench.random_poses`), 5 did between
#: 0.7 and 0.8 (docs/measurements.md).
CORE_GAP_RATIO = 0.7
#: A torso is wider than it is deep: where the gaps do not decide (a twisted torso, a body turned a little in the
#: scene), lateral is the coordinate axis nearest the core's major horizontal principal axis, when that axis's
#: variance is at least this multiple of the minor one's. On the meshes above where it decided, the right axis had
#: ratios 1.02–2.51 (those below 1.3 are left undecided, 5 of 164); 3 wrong ones, 2.11–2.36, had the shoulders
#: turned 42–58° in all.
CORE_WIDTH_RATIO = 1.3


def weighted_centre(points: np.ndarray, mass: np.ndarray) -> np.ndarray:
    """``c = Σ a_i x_i / Σ a_i``."""
    return mass @ points / mass.sum()


def mirror_neighbours(points: np.ndarray, mass: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each vertex, the distance from its mirror point ``x − 2 ((x − c)·n) n`` across the plane of symmetry
    (:func:`symmetry_normal`, through the centroid c) to the nearest vertex, and that vertex."""
    normal = symmetry_normal(points, mass)
    centred = points - weighted_centre(points, mass)
    distance, nearest = cKDTree(centred).query(centred - 2.0 * np.outer(centred @ normal, normal), k=1)
    return distance, nearest.astype(np.int64)


#: :func:`symmetric_plane` kept per (points, mass) arrays while both live: a map's checks ask for the source's
#: normal again and again (nine times on the 7K pair of ``bench bodies``).
_NORMALS: dict = {}


def symmetry_normal(points: np.ndarray, mass: np.ndarray, seed: int = 0) -> np.ndarray:
    """The normal of the shape's plane of (bilateral) symmetry (:func:`symmetric_plane`)."""
    return symmetric_plane(points, mass, seed)[0]


def symmetry_gap(points: np.ndarray, mass: np.ndarray, seed: int = 0) -> float:
    """How far the shape is from its mirror image across :func:`symmetry_normal`'s plane (:func:`symmetric_plane`)."""
    return symmetric_plane(points, mass, seed)[1]


def symmetric_plane(points: np.ndarray, mass: np.ndarray, seed: int = 0) -> tuple[np.ndarray, float]:
    """The normal e of the shape's plane of (bilateral) symmetry and its gap: of its three principal axes through
    the centroid c, the one whose reflection ``x ↦ x − 2 ((x − c)·e) e`` brings the sampled points closest to the
    shape, and that mean distance to the nearest vertex over ``sqrt(Σ a)``. Kept for the same two arrays (not
    copies of them)."""
    key = (id(points), id(mass), seed)
    kept = _NORMALS.get(key)
    if kept is not None and kept[0]() is points and kept[1]() is mass:
        return kept[2].copy(), kept[3]
    normal, gap = _symmetric_plane(points, mass, seed)
    for stale in [k for k, (p, m, _, _) in _NORMALS.items() if p() is None or m() is None]:
        del _NORMALS[stale]
    _NORMALS[key] = (weakref.ref(points), weakref.ref(mass), normal, gap)
    return normal.copy(), gap


def mirror_gap(tree: cKDTree, points: np.ndarray, normal: np.ndarray) -> float:
    """Mean distance from the points reflected across the plane through the origin with unit ``normal``,
    ``x − 2 (x·e) e``, to their nearest points in ``tree``."""
    return float(tree.query(points - 2.0 * np.outer(points @ normal, normal), k=1)[0].mean())


def _symmetric_plane(points: np.ndarray, mass: np.ndarray, seed: int) -> tuple[np.ndarray, float]:
    centred = points - weighted_centre(points, mass)
    _, _, axes = np.linalg.svd(centred * np.sqrt(mass / mass.sum())[:, None], full_matrices=False)
    rng = np.random.default_rng(seed)
    rows = rng.choice(len(points), size=min(SYMMETRY_SAMPLES, len(points)), replace=False)
    tree = cKDTree(centred)
    gaps = [mirror_gap(tree, centred[rows], e) for e in axes]
    best = int(np.argmin(gaps))
    return axes[best], float(gaps[best] / np.sqrt(max(float(mass.sum()), 1e-300)))


def coordinate_frame(source_points: np.ndarray, source_mass: np.ndarray) -> np.ndarray | None:
    """The source's (lateral, up, forward) as coordinate axes, rows of the identity, when its plane of
    symmetry is nearly a coordinate plane (normal within ``SHARED_AXIS_COS`` of an axis): lateral that axis,
    up the other axis of larger extent, forward the third. None otherwise."""
    normal = symmetry_normal(source_points, source_mass)
    lateral = int(np.argmax(np.abs(normal)))
    if abs(normal[lateral]) < SHARED_AXIS_COS:
        return None
    others = [axis for axis in range(3) if axis != lateral]
    extent = np.ptp(source_points, axis=0)
    up = max(others, key=lambda axis: extent[axis])
    forward = min(others, key=lambda axis: extent[axis])
    return np.eye(3)[[lateral, up, forward]]


def core_vertices(mass: np.ndarray, agd: np.ndarray) -> np.ndarray:
    """A body's core: the ``CORE_SHARE`` of its area with the smallest average geodesic distance ``agd`` (the
    torso: limbs, head and hands lie farther from everything)."""
    order = np.argsort(agd, kind="stable")
    return order[np.cumsum(mass[order]) <= CORE_SHARE * mass.sum()]


#: :func:`shape_core` kept per shape.
_CORES: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def shape_core(shape):
    """A shape's largest piece (:attr:`~ib_addon.shape.Shape.main_piece`), its vertices' indices in the shape, and
    that piece's core (:func:`core_vertices` of its average geodesic distance), kept for as long as the shape
    lives: the core frame (:func:`shape_core_frame`) and the limbs' roots (:func:`.symmetry.shape_limb_roots`)
    both read it."""
    if shape not in _CORES:
        piece, keep = shape.main_piece
        agd, _ = shape_average_geodesic_distance(piece)
        _CORES[shape] = (piece, keep, core_vertices(piece.mass, agd))
    return _CORES[shape]


def shape_core_rows(shape) -> np.ndarray:
    """The shape's core (:func:`shape_core`) as indices of the shape's own vertices."""
    _, keep, core = shape_core(shape)
    return keep[core]


def core_frame(points: np.ndarray, mass: np.ndarray, core: np.ndarray) -> np.ndarray | None:
    """A posed body's (lateral, up, forward) as coordinate axes, read off its core, or None.

    A posed body (walking, waving) has no plane of symmetry as a whole
    (:func:`symmetry_gap`), but its torso keeps one. The core is the
    ``CORE_SHARE`` of the area with the smallest average geodesic distance
    (``core``, :func:`core_vertices`): the torso, without the limbs, so
    that up is the coordinate axis of the core's largest extent (the whole
    body's can be lateral with the arms spread, or forward with the legs
    out in front). Of the two others, the lateral one is the axis whose
    coordinate plane through the core's centroid reflects the core closer
    onto itself, when its gap is at most ``CORE_GAP_RATIO`` of the other's;
    else (a twisted torso, or a body turned a little about up, whose plane
    is no coordinate plane) the axis nearest the major axis of the core's
    mass-weighted covariance across up, ``Σ a_v (x_v - c)(x_v - c)ᵀ`` in the
    two horizontal coordinates, when its eigenvalues differ by at least
    ``CORE_WIDTH_RATIO`` (the torso is wider than deep). Forward is the third.
    """
    if core.size < 4:
        return None
    centred = points[core] - weighted_centre(points[core], mass[core])
    up = int(np.argmax(np.ptp(centred, axis=0)))
    others = [axis for axis in range(3) if axis != up]
    tree = cKDTree(centred)
    gaps = [mirror_gap(tree, centred, np.eye(3)[axis]) for axis in others]
    if min(gaps) <= CORE_GAP_RATIO * max(gaps):
        lateral = others[int(np.argmin(gaps))]
    else:
        across = centred[:, others]
        variances, directions = np.linalg.eigh((across * mass[core, None]).T @ across)
        if variances[1] < CORE_WIDTH_RATIO * variances[0]:
            return None
        lateral = others[int(np.argmax(np.abs(directions[:, 1])))]
    forward = next(axis for axis in others if axis != lateral)
    return np.eye(3)[[lateral, up, forward]]


def weighted_cosine(a: np.ndarray, b: np.ndarray, mass: np.ndarray) -> float:
    """``Σ m a b / sqrt(Σ m a² Σ m b²)`` (0 when either column is zero)."""
    denominator = np.sqrt((mass @ a**2) * (mass @ b**2))
    return float(mass @ (a * b) / denominator) if denominator > 0 else 0.0


def weighted_correlation(a: np.ndarray, b: np.ndarray, mass: np.ndarray) -> float:
    """:func:`weighted_cosine` of the columns centred on their weighted means."""
    return weighted_cosine(a - mass @ a / mass.sum(), b - mass @ b / mass.sum(), mass)


def shared_frame(source_points: np.ndarray, source_mass: np.ndarray, target_points: np.ndarray,
                 target_mass: np.ndarray, cores: Callable[[], tuple] | None = None,
                 ) -> tuple[np.ndarray, np.ndarray] | None:
    """The scene's (lateral, up, forward) axes (:func:`coordinate_frame`) and the source's lateral direction.

    Meshes in one scene share their axes, and a body at rest, sitting or
    with its arms up shows them for both: the first of the source and the
    target that is symmetric (:func:`symmetry_gap` at most ``SYMMETRIC_GAP``)
    gives the frame, and the source's lateral direction is its own symmetry
    normal when it gave it, else the frame's lateral axis. When neither is
    symmetric (two posed bodies), ``cores()``, the (source, target)
    :func:`core_frame`, give it when both are found and name the same axes,
    the source's lateral direction that axis. None otherwise, or when the
    first symmetric mesh has no coordinate plane of symmetry (a body turned
    in the scene about another angle).
    """
    for points, mass in ((source_points, source_mass), (target_points, target_mass)):
        if symmetry_gap(points, mass) > SYMMETRIC_GAP:
            continue
        frame = coordinate_frame(points, mass)
        if frame is None:
            return None
        return frame, symmetry_normal(source_points, source_mass) if points is source_points else frame[0]
    if cores is not None:
        source_core, target_core = cores()
        if source_core is not None and target_core is not None and np.array_equal(source_core, target_core):
            return source_core, source_core[0]
    return None


def forward_sign(images: np.ndarray, target_points: np.ndarray, mass: np.ndarray, forward: np.ndarray,
                 image_normals: np.ndarray | None = None, target_normals: np.ndarray | None = None,
                 rows: np.ndarray | None = None) -> float:
    """Whether the target faces the way its images do along the ``forward`` axis: +1, −1, or 0 when the placement
    does not say.

    The vertex normals' forward components (:func:`weighted_cosine` ``ρ_n = Σ a n_t n_i / sqrt(Σ a n_t² Σ a n_i²)``,
    ``n_t`` the target's, ``n_i`` its images') decide when ``|ρ_n| ≥ SHARED_FORWARD_NORMAL_CORRELATION``, else the coordinates' weighted
    correlation ρ_f when ``|ρ_f| ≥ SHARED_FORWARD_CORRELATION``; two clear verdicts that disagree give 0. A mirror
    image keeps both: it changes only lateral components. ``rows``: only these target vertices count (the torso,
    :func:`shape_core`, whose front faces forward whatever the limbs do).
    """
    if rows is not None:
        images, target_points, mass = images[rows], target_points[rows], mass[rows]
        if image_normals is not None and target_normals is not None:
            image_normals, target_normals = image_normals[rows], target_normals[rows]
    rho = weighted_correlation(target_points @ forward, images @ forward, mass)
    by_points = float(np.sign(rho)) if abs(rho) >= SHARED_FORWARD_CORRELATION else 0.0
    if image_normals is None or target_normals is None:
        return by_points
    rho_n = weighted_cosine(target_normals @ forward, image_normals @ forward, mass)
    by_normals = float(np.sign(rho_n)) if abs(rho_n) >= SHARED_FORWARD_NORMAL_CORRELATION else 0.0
    if by_points and by_normals and by_points != by_normals:
        return 0.0
    return by_normals or by_points


def shared_turn(images: np.ndarray, target_points: np.ndarray, mass: np.ndarray, frame: np.ndarray,
                image_normals: np.ndarray | None = None, target_normals: np.ndarray | None = None,
                forward_rows: np.ndarray | None = None) -> np.ndarray | None:
    """The signs ``(s_u s_f, s_u, s_f)`` of the proper turn that keeps the frame's axes (the identity or a half
    turn about one of them) and best matches the target's up and forward directions to its images': ``s_u`` the
    sign of the up coordinates' weighted correlation ρ_u (:func:`weighted_correlation`), ``s_f``
    :func:`forward_sign` (from the vertex normals when given, over the target vertices ``forward_rows`` when
    given). The lateral coordinate, the one a mirror image changes, takes no part in the choice. None when the
    placement does not agree: ``|ρ_u| < SHARED_UP_CORRELATION`` or no forward sign (the target turned about
    another angle, or lying)."""
    rho_up = weighted_correlation(target_points @ frame[1], images @ frame[1], mass)
    if abs(rho_up) < SHARED_UP_CORRELATION:
        return None
    s_f = forward_sign(images, target_points, mass, frame[2], image_normals, target_normals, forward_rows)
    if not s_f:
        return None
    s_u = float(np.sign(rho_up))
    return np.array([s_u * s_f, s_u, s_f])


#: :func:`shape_core_frame` kept per shape.
_CORE_FRAMES: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def shape_core_frame(shape) -> np.ndarray | None:
    """:func:`core_frame` of a shape's largest piece and its core (:func:`shape_core`), kept for as long as the
    shape lives."""
    if shape not in _CORE_FRAMES:
        piece, _, core = shape_core(shape)
        _CORE_FRAMES[shape] = core_frame(piece.mesh.vertices, piece.mass, core)
    return _CORE_FRAMES[shape]
