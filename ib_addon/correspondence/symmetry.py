"""Left and right: whether a point map swaps the sides of a nearly symmetric shape (the warning and the swap that
undoes it: :mod:`.side_warnings`).

A map between two bodies is judged intrinsically (descriptors, orientation)
everywhere else; left and right of a bilaterally symmetric body are alike
intrinsically, and an intrinsic estimate can take one for the other. The
**placement** of the two meshes is a cue that does not share that
blindness: meshes in one scene are placed by proper motions (turned,
moved, scaled, never reflected), so a right map, whatever the poses, keeps
the handedness of the placement, and a mirrored one reverses it.

- **Whole map** (:func:`handedness`): the mass-weighted cross-covariance
  ``M = Σ_t a_t (x_π(t) − c_M)(x_t − c_N)ᵀ`` of the target's vertices and
  their images; a proper placement and a right map give ``det M > 0``, a
  mirror image ``det M < 0``. The margin is the smallest singular value
  over their sum, ``h = sign(det M) σ₃ / (σ₁ + σ₂ + σ₃)``: the Kabsch fits
  with and without a reflection differ by ``2 σ₃``, so |h| says how much
  the better of the two wins by. It is read over the target's torso
  (:func:`.scene_axes.shape_core`) and its images: limbs in other poses
  fit neither a proper motion nor a reflection, the torso keeps its shape.
- **Parts** (:func:`check_sides`): the target placed in the source's frame,
  by the scene's shared axes when the meshes agree on them
  (:mod:`.scene_axes`: read from whichever mesh is symmetric, else from
  two posed bodies' cores), else by the best proper rotation (Kabsch) of
  the torsos, about the source torso's plane of symmetry; each
  vertex's side against its image's, a vertex counting by its limb's root
  on the body's core (:func:`limb_roots`: a hand folded across the chest
  keeps its shoulder's side); connected target regions where both are
  clearly off the plane and on opposite sides (:func:`.target_regions.flagged_regions`)
  are parts that may be mirrored (a left hand mapped onto the right one),
  and those whose images are torn from their surroundings'
  (:func:`detached_regions`) are the ones the automatic mode may swap.

When the placement says nothing (the whole-map margin below
``PLACEMENT_MARGIN``: nearly flat or isotropic clouds), the check says so
and judges nothing (the fallback is the intrinsic estimate's own
orientation term and reflection repair).
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

from .orientation import shape_vertex_normals
from .target_regions import flagged_regions, nearest_gap, region_ring
from .scene_axes import (shape_core, shape_core_frame, shape_core_rows, shared_frame, shared_turn, symmetry_normal,
                         weighted_centre)

#: |h| (:func:`handedness`) below this: the placement does not decide the side.
PLACEMENT_MARGIN = 0.004
#: A vertex counts for the parts' check when its lateral coordinate and its image's are both beyond this share
#: of the source's half width.
LATERAL_SHARE = 0.25
#: Smallest share of the target's area a disagreeing region needs to be reported.
REGION_AREA = 0.01
#: A doubted region is torn from its surroundings (:func:`detached_regions`) when the mean distance from the images of
#: the target vertices around it to the nearest image of the region is above this share of the source's half
#: width. On the bundled body: a hand or an arm mapped onto its twin 0.47–1.65; arms folded across the plane
#: (:data:`bench.makehuman.ARMS_FOLDED`), mapped right and judged by their points, 0.013–0.014.
DETACHED_GAP = 0.1


@dataclass(frozen=True)
class SideCheck:
    """What the placement says of a map's sides.

    ``handedness``: h of :func:`handedness` (over the target's torso and its images when it is known,
    :func:`check_sides`); ``decided``: the axes are shared or |h| ≥ ``PLACEMENT_MARGIN``;
    ``shared_axes``: the meshes as placed share their coordinate axes (:func:`.scene_axes.shared_turn`);
    ``whole_mirrored``: most of the off-plane area disagrees, or, without shared axes, decided and h < 0;
    ``regions``: target (active) vertex sets whose side disagrees with their images'; ``mirrored_share``: their
    share of the target's area;
    ``source_lateral`` and ``target_lateral``: every source and target vertex's lateral coordinate in the
    source's frame (:class:`LateralFrame`; of its root with roots, :func:`check_sides`), whose sign is the
    side of the plane it counts on; ``half_width``: the source's largest lateral coordinate.
    """

    handedness: float
    decided: bool
    whole_mirrored: bool
    regions: list[np.ndarray] = field(default_factory=list)
    mirrored_share: float = 0.0
    shared_axes: bool = False
    source_lateral: np.ndarray | None = field(default=None, repr=False, compare=False)
    target_lateral: np.ndarray | None = field(default=None, repr=False, compare=False)
    half_width: float = 0.0

    @property
    def suspect(self) -> bool:
        return self.whole_mirrored or bool(self.regions)

    def suspect_vertices(self, count: int) -> np.ndarray:
        """The target vertices the check doubts (all of them for a whole mirror image)."""
        if self.whole_mirrored:
            return np.arange(count)
        return np.unique(np.concatenate(self.regions)) if self.regions else np.zeros(0, dtype=np.int64)


def cross_covariance(source_images: np.ndarray, target_points: np.ndarray, mass: np.ndarray) -> np.ndarray:
    """``M = Σ_t a_t (y_t − c_y)(x_t − c_x)ᵀ`` (3 × 3), ``y_t`` the image of target vertex ``x_t``."""
    y = source_images - weighted_centre(source_images, mass)
    x = target_points - weighted_centre(target_points, mass)
    return (y * mass[:, None]).T @ x


def handedness(source_images: np.ndarray, target_points: np.ndarray, mass: np.ndarray) -> float:
    """``h = sign(det M) σ₃ / (σ₁ + σ₂ + σ₃)`` of the cross-covariance M (module docstring)."""
    matrix = cross_covariance(source_images, target_points, mass)
    singular = np.linalg.svd(matrix, compute_uv=False)
    if singular.sum() <= 0:
        return 0.0
    return float(np.sign(np.linalg.det(matrix)) * singular[-1] / singular.sum())


def proper_rotation(source_images: np.ndarray, target_points: np.ndarray, mass: np.ndarray) -> np.ndarray:
    """Kabsch: the rotation R (det +1) minimising ``Σ a_t |R(x_t − c_x) − (y_t − c_y)|²``; ``R = U diag(1, 1, d) Vᵀ``
    with ``M = U S Vᵀ`` and ``d = sign det(U Vᵀ)``."""
    u, _, vt = np.linalg.svd(cross_covariance(source_images, target_points, mass))
    d = np.sign(np.linalg.det(u @ vt)) or 1.0
    return u @ np.diag([1.0, 1.0, d]) @ vt


@dataclass(frozen=True)
class LateralFrame:
    """Where the source's plane of symmetry lies, and the target placed against it: the lateral coordinate of
    a source point is ``(y − c_M)·n``, of a target point ``(x − c_N)·a``, with n the source's lateral direction
    and a the target's axis that the placement turns onto it. ``shared``: the scene's shared axes placed the
    target (:func:`.scene_axes.shared_turn`), else the best proper rotation did."""

    source_centre: np.ndarray
    normal: np.ndarray
    target_centre: np.ndarray
    target_axis: np.ndarray
    shared: bool

    def source(self, points: np.ndarray) -> np.ndarray:
        return (points - self.source_centre) @ self.normal

    def target(self, points: np.ndarray) -> np.ndarray:
        return (points - self.target_centre) @ self.target_axis


def torso_rows(core: np.ndarray | None) -> slice | np.ndarray:
    """The rows a torso's figures are read on: the core's vertex indices, or every row without a core (or one of
    fewer than four vertices)."""
    return slice(None) if core is None or len(core) < 4 else core


def lateral_frame(source_points: np.ndarray, source_mass: np.ndarray, target_points: np.ndarray,
                  target_mass: np.ndarray, p2p: np.ndarray, normals: tuple[np.ndarray, np.ndarray] | None = None,
                  cores: Callable[[], tuple] | None = None, target_core: np.ndarray | None = None,
                  source_core: np.ndarray | None = None) -> LateralFrame:
    """The :class:`LateralFrame` of a map: the shared coordinate axes (:func:`.scene_axes.shared_frame` with the
    two posed bodies' ``cores``, :func:`.scene_axes.shared_turn` with the (source, target) vertex ``normals``
    when given, its forward sign over the target vertices ``target_core`` when given) place the target; else the
    best proper rotation R (:func:`proper_rotation`, the fallback) does, about the source's symmetry normal n
    (``a = Rᵀ n``). The fallback reads both off the torsos when ``target_core`` and ``source_core`` (vertex
    indices, :func:`.scene_axes.shape_core_rows`) are given: R fitted on the target's torso and its images, n the
    normal of the source torso's plane of symmetry. A body in another pose fits no rotation as a whole, and a
    posed body's plane of symmetry as a whole can be any of its principal planes (on random:8432 → random:8433,
    whose poses differ, the whole source's normal lay 89° from its torso's)."""
    images = source_points[p2p]
    found = shared_frame(source_points, source_mass, target_points, target_mass, cores)
    if found is not None:
        frame, normal = found
    else:
        rows = torso_rows(source_core)
        frame, normal = None, symmetry_normal(source_points[rows], source_mass[rows])
    image_normals, target_normals = (None, None) if normals is None else (normals[0][p2p], normals[1])
    signs = None if frame is None else shared_turn(images, target_points, target_mass, frame, image_normals,
                                                   target_normals, target_core)
    if signs is not None:  # the symmetry normal's sign is arbitrary: measure the target along it too
        axis = signs[0] * np.sign(normal @ frame[0]) * frame[0]
    else:
        rows = torso_rows(target_core)
        axis = proper_rotation(images[rows], target_points[rows], target_mass[rows]).T @ normal
    return LateralFrame(weighted_centre(source_points, source_mass), normal,
                        weighted_centre(target_points, target_mass), axis, signs is not None)


def check_sides(source_points: np.ndarray, source_mass: np.ndarray, target_points: np.ndarray,
                target_mass: np.ndarray, target_faces: np.ndarray, p2p: np.ndarray,
                normals: tuple[np.ndarray, np.ndarray] | None = None, cores: Callable[[], tuple] | None = None,
                roots: tuple[np.ndarray, np.ndarray] | None = None, target_core: np.ndarray | None = None,
                source_core: np.ndarray | None = None) -> SideCheck:
    """The placement's verdict on the map ``p2p`` (target active vertex → source active vertex).

    A target vertex and its image both clearly off the source's plane of
    symmetry (beyond ``LATERAL_SHARE`` of its half width) and whose sides
    differ disagree; connected regions of them are parts that may be
    mirrored, and the whole map counts as mirrored when more than half of
    the off-plane area disagrees. A vertex's side is that of its point,
    or, with ``roots`` (the (source, target) points where each vertex's
    limb joins the body, :func:`shape_limb_roots`), that of its root where
    the root is clearly off the plane (beyond ``LATERAL_SHARE`` of the
    roots' half width), and such a vertex counts as off the plane: a hand
    folded across the chest keeps the side of its shoulder, while the legs,
    which join the core near the groin, keep their points'. With shared
    axes the target is placed by :func:`.scene_axes.shared_turn`
    (``normals``: the (source, target) outward vertex normals, which decide
    its forward sign, over the target's torso when ``target_core`` names
    its vertices: limbs raised or stretched forward turn their normals and
    points with them; ``cores``: gives the two posed bodies'
    :func:`.scene_axes.core_frame`, asked for only when neither mesh is
    symmetric); without, by the best proper rotation, under which a whole
    mirror image looks turned half a revolution: then the handedness says
    it. With ``target_core`` the handedness is the torso's (its vertices
    and their images), and says it whatever the regions: limbs in other
    poses blur a whole body's, the torso keeps its shape. Over the true
    maps of 90 pairs of bodies in other poses (``python -m bench
    side_check``: 50 of random bodies and poses, 40 of subjects and poses
    drawn at random), the whole bodies' h was below ``PLACEMENT_MARGIN``
    for 8 right maps and above zero for 14 mirror images; the torsos' was
    at least +0.065 for every right map and at most −0.061 for every
    mirror image. ``source_core``: the source's torso (vertex
    indices), on which the fallback reads the source's plane of symmetry
    (:func:`lateral_frame`).
    """
    rows = torso_rows(target_core)
    h = handedness(source_points[p2p[rows]], target_points[rows], target_mass[rows])
    frame = lateral_frame(source_points, source_mass, target_points, target_mass, p2p, normals, cores, target_core,
                          source_core)
    source_lateral, target_lateral = frame.source(source_points), frame.target(target_points)
    half_width = float(np.abs(source_lateral).max())
    source_side, target_side = source_lateral, target_lateral
    source_clear = np.abs(source_lateral) > LATERAL_SHARE * half_width
    target_clear = np.abs(target_lateral) > LATERAL_SHARE * half_width
    if roots is not None:  # a vertex whose root is clearly off the plane takes the root's side
        source_roots, target_roots = frame.source(roots[0]), frame.target(roots[1])
        root_width = float(np.abs(source_roots).max())
        source_rooted = np.abs(source_roots) > LATERAL_SHARE * root_width
        target_rooted = np.abs(target_roots) > LATERAL_SHARE * root_width
        source_side = np.where(source_rooted, source_roots, source_lateral)
        target_side = np.where(target_rooted, target_roots, target_lateral)
        source_clear, target_clear = source_clear | source_rooted, target_clear | target_rooted
    off_plane = source_clear[p2p] & target_clear
    flags = off_plane & (np.sign(source_side[p2p]) != np.sign(target_side))
    regions = flagged_regions(flags, target_faces, target_mass, REGION_AREA)
    off_area = target_mass[off_plane].sum()
    disagreeing = target_mass[flags].sum() / off_area if off_area > 0 else 0.0
    shared = frame.shared
    decided = shared or abs(h) >= PLACEMENT_MARGIN
    # without shared axes a clearly negative h tells a whole mirror image, which the rotation's frame cannot;
    # the whole bodies' h (no torso) is weaker, so there regions found take precedence
    with_torso = not isinstance(rows, slice)
    whole = disagreeing > 0.5 or (not shared and decided and h < 0 and (with_torso or not regions))
    share = 1.0 if whole else float(sum(target_mass[r].sum() for r in regions) / target_mass.sum())
    return SideCheck(h, decided, bool(whole), [] if whole else regions, share, shared, source_side, target_side,
                     half_width)


#: :func:`shape_limb_roots` kept per shape.
_ROOTS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def limb_roots(graph: sp.csr_matrix, core: np.ndarray) -> np.ndarray:
    """Each vertex's root: the core vertex nearest to it along the edges (itself on the core), -1 where no path
    reaches (one multi-source Dijkstra from the core)."""
    _, _, nearest = dijkstra(graph, directed=False, indices=core, min_only=True, return_predecessors=True)
    return nearest


def shape_limb_roots(shape) -> np.ndarray:
    """The point of each active vertex's root (:func:`limb_roots`) on its largest piece's core
    (:func:`.scene_axes.shape_core`: the torso); a vertex off that piece is its own root. Kept for as long as
    the shape lives."""
    if shape not in _ROOTS:
        piece, keep, core = shape_core(shape)
        nearest = limb_roots(piece.graph, core)
        points = shape.mesh.vertices.copy()
        reached = nearest >= 0
        points[keep[reached]] = shape.mesh.vertices[keep[nearest[reached]]]
        _ROOTS[shape] = points
    return _ROOTS[shape]


def detached_regions(check: SideCheck, p2p: np.ndarray, source_points: np.ndarray,
                     target_faces: np.ndarray) -> list[np.ndarray]:
    """The check's doubted regions whose images are torn from their surroundings': the mean distance from the
    images ``π(r)`` of the ring r (target vertices next to the region, outside it) to the nearest image of the
    region is above ``DETACHED_GAP`` times the source's half width; a region with no ring counts as torn.

    A part mapped onto its twin is cut from the limb it hangs on, whose images stay on the other side. A limb
    that crosses the plane (arms folded, a hand on the other hip) disagrees with the placement as well, but
    a right map carries its surroundings along: the placement cannot tell it from a mirrored part, the tear
    can. Only torn regions are swapped or matched again by the automatic mode (:mod:`.placed_sides`).
    """
    if not check.regions or check.source_lateral is None:
        return []
    detached = []
    for region in check.regions:
        ring = region_ring(region, target_faces, len(p2p))
        if ring.size == 0:
            detached.append(region)
            continue
        if nearest_gap(source_points[p2p[region]], source_points[p2p[ring]]) > DETACHED_GAP * check.half_width:
            detached.append(region)
    return detached


def shape_sides(source, target, p2p: np.ndarray) -> SideCheck:
    """:func:`check_sides` of a point map over two shapes' active vertices, with their outward vertex normals,
    their :func:`.scene_axes.shape_core_frame`, their limbs' roots (:func:`shape_limb_roots`) and their cores
    (:func:`.scene_axes.shape_core`)."""
    normals = (shape_vertex_normals(source), shape_vertex_normals(target))
    return check_sides(source.mesh.vertices, source.mass, target.mesh.vertices, target.mass, target.mesh.faces, p2p,
                       normals, lambda: (shape_core_frame(source), shape_core_frame(target)),
                       (shape_limb_roots(source), shape_limb_roots(target)), shape_core_rows(target),
                       shape_core_rows(source))


def estimate_check(source, target, estimate) -> SideCheck | None:
    """:func:`check_sides` of an intrinsic estimate's point map on the shapes' active vertices (None for the
    other modes, which follow the geometry and cannot swap sides, or without a point map)."""
    if estimate.mode != "intrinsic" or estimate.point_map is None:
        return None
    p2p = estimate.point_map
    if np.any(p2p < 0):
        return None
    return shape_sides(source, target, p2p)


#: The forward intrinsic estimate needs no reverse one when it keeps orientation on at least this share of the
#: target (``map_quality``'s ``orientation``) and the placement settles its sides (:func:`forward_settled`). On the
#: 33 pairs of ``bench bodies --per-family 10``, 0.8 instead of 0.9: the same means (0.9694 without and with five
#: landmarks) for a third less nearest-neighbour work (docs/measurements.md).
SETTLED_ORIENTATION = 0.8


def forward_settled(source, target, p2p: np.ndarray, quality, check: SideCheck | None = None) -> bool:
    """Whether a forward point map (active vertices of two connected shapes) leaves nothing for the reverse
    estimate to catch: it keeps orientation (``quality.orientation ≥ SETTLED_ORIENTATION``), and the meshes'
    shared axes (:func:`.scene_axes.shared_turn`) find no side in doubt. The reverse estimate is there to catch swapped
    limbs; without shared axes (the fallback) it still runs. ``check``: :func:`shape_sides` of ``p2p`` when
    already at hand."""
    if (quality.orientation or 0.0) < SETTLED_ORIENTATION:
        return False
    if check is None:
        check = shape_sides(source, target, p2p)
    return check.shared_axes and not check.suspect
