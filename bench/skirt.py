"""A skirt around both legs of the bundled body, and the scores a rigger needs where it bridges the legs.

The skirt is one surface from the hips down to about the knees. At each
height its cross-section is the convex loop around the body's section there
(the pelvis, then both thighs): below the crotch it spans the gap between
the legs, front and back, where no body point lies under it. The loop is
sampled at ``ANGLES`` directions about its centre (its own connectivity, a
quad grid split into triangles) and pushed out along its horizontal normal
by the garment's offset (tight or loose, as the other garments).

Truth exists only where the unpushed loop lies on the body (within
``ON_BODY`` of it): there it is the body's skin weights at the closest
point, scored like every garment. Over the bridge (the rest) a rigger needs
weights that move the skirt with the legs without tearing it; scored there,
for every method alike, over the deformation poses:

- ``stretch``: the mean relative change of the skirt's edge lengths,
  ``mean_e |ℓ'_e / ℓ_e - 1|``, over the whole skirt (a hard seam between a
  left-leg and a right-leg half tears open when the legs part);
- ``seam``: the largest weight jump across one edge, ``max_e ½ Σ_b |w_b(i) - w_b(j)|``
  at rest (a seam is a jump of nearly 1 between neighbours);
- ``bridge_gap``: the mean change of the bridge vertices' distance to the
  body, ``mean |d(x', posed body) - d(x, rest body)|`` in mm: a skirt
  that follows the legs keeps its distance to them;
- ``blend_tv`` and ``blend_mm``: the TV distance of the bridge's weight
  rows, and the mean distance of the bridge skinned with them over the
  poses, against a reference a rigger might paint (:func:`ring_blend`):
  along each ring, the weights blend linearly, by arc length, from where
  the skirt leaves the body on one side of the gap to where it meets it on
  the other.
"""

from __future__ import annotations

import numpy as np
import trimesh
from scipy.spatial import ConvexHull

from ib_addon.alignment import SurfaceIndex

#: Body parts whose section the skirt encloses.
PARTS = ("abdomen", "pelvis", "thigh.L", "thigh.R")
#: From the hips (metres, the body's Y axis) down to just above the knees, and the rings between.
TOP, BOTTOM, RINGS = 0.08, -0.36, 45
#: Directions sampled around each loop.
ANGLES = 128
#: A skirt point lies on the body (and has a true weight row) within this distance of it (metres).
ON_BODY = 0.004


def loop_at(points_2d: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """The convex hull of ``points_2d`` sampled along rays from its centroid c at ``angles``:
    ``c + t(θ) (cos θ, sin θ)`` with ``t(θ)`` where the ray meets the hull's boundary."""
    hull = points_2d[ConvexHull(points_2d).vertices]
    centre = hull.mean(axis=0)
    start, edge = hull - centre, np.roll(hull, -1, axis=0) - hull
    direction = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    # centre + t d = hull_i + s e_i  →  t d - s e_i = start_i, solved per (ray, edge) by Cramer's rule
    det = direction[:, None, 0] * -edge[None, :, 1] + edge[None, :, 0] * direction[:, None, 1]
    safe = np.where(np.abs(det) < 1e-15, 1e-15, det)
    t = (start[None, :, 0] * -edge[None, :, 1] + edge[None, :, 0] * start[None, :, 1]) / safe
    s = (direction[:, None, 0] * start[None, :, 1] - direction[:, None, 1] * start[None, :, 0]) / safe
    t = np.where((s >= -1e-9) & (s <= 1 + 1e-9) & (t > 0), t, np.inf)
    return centre + t.min(axis=1)[:, None] * direction


def skirt_surface(body, part_names: list[str], strongest: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unpushed skirt vertices (RINGS × ANGLES, ring by ring), triangles, and horizontal outward normals."""
    chosen = np.isin(strongest, [part_names.index(p) for p in PARTS])
    enclosed = trimesh.Trimesh(body.vertices, body.faces[np.any(chosen[body.faces], axis=1)], process=False)
    angles = np.linspace(0.0, 2 * np.pi, ANGLES, endpoint=False)
    rings, normals = [], []
    for height in np.linspace(TOP, BOTTOM, RINGS):
        section = trimesh.intersections.mesh_plane(enclosed, (0.0, 1.0, 0.0), (0.0, height, 0.0))
        loop = loop_at(section.reshape(-1, 3)[:, [0, 2]], angles)
        tangent = np.roll(loop, -1, axis=0) - np.roll(loop, 1, axis=0)
        normal = np.stack([tangent[:, 1], -tangent[:, 0]], axis=1)  # counter-clockwise loop: outward
        normal /= np.linalg.norm(normal, axis=1, keepdims=True)
        rings.append(np.column_stack([loop[:, 0], np.full(ANGLES, height), loop[:, 1]]))
        normals.append(np.column_stack([normal[:, 0], np.zeros(ANGLES), normal[:, 1]]))
    vertices, normal = np.vstack(rings), np.vstack(normals)
    ring, step = np.arange(RINGS - 1)[:, None] * ANGLES, np.arange(ANGLES)[None, :]
    a, b = ring + step, ring + (step + 1) % ANGLES
    c, d = a + ANGLES, b + ANGLES
    faces = np.vstack([np.stack([a, c, b], axis=-1).reshape(-1, 3), np.stack([b, c, d], axis=-1).reshape(-1, 3)])
    # wind the faces outward: their normal along the pushing direction
    cross = np.cross(vertices[faces[:, 1]] - vertices[faces[:, 0]], vertices[faces[:, 2]] - vertices[faces[:, 0]])
    if np.einsum("ij,ij->", cross, normal[faces].mean(axis=1)) < 0:
        faces = faces[:, ::-1]
    return vertices, faces, normal


def skirt(body, part_names, strongest, offset_of, kind: str):
    """``(vertices, faces, truth, on_body)``: the skirt pushed out by ``offset_of(kind, points)``; truth rows
    (the body's weights at the closest point) and ``on_body`` where the unpushed loop lies on the body."""
    vertices, faces, normal = skirt_surface(body, part_names, strongest)
    hit = SurfaceIndex(body.vertices, body.faces).closest(vertices)
    truth = np.einsum("ij,ijk->ik", hit.weights, body.bone_weights[body.faces[hit.face]])
    return vertices + offset_of(kind, vertices)[:, None] * normal, faces, truth, hit.distance <= ON_BODY


def ring_blend(vertices: np.ndarray, truth: np.ndarray, on_body: np.ndarray) -> np.ndarray:
    """The reference rows of the whole skirt: ``truth`` on the body; on a bridge vertex at arc length s between
    the ring's on-body vertices a (at s_a) and b (at s_b) on either side, ``((s_b - s) w_a + (s - s_a) w_b) /
    (s_b - s_a)``. Rings are ``ANGLES`` consecutive vertices (:func:`skirt_surface`); a ring with no vertex on
    the body keeps ``truth``."""
    reference = truth.copy()
    for start in range(0, len(vertices), ANGLES):
        ring = slice(start, start + ANGLES)
        points, rows, known = vertices[ring], truth[ring], on_body[ring]
        if known.all() or not known.any():
            continue
        step = np.linalg.norm(np.roll(points, -1, axis=0) - points, axis=1)
        arc = np.concatenate([[0.0], np.cumsum(step)])  # arc[i]: from vertex 0 to vertex i, arc[ANGLES]: the loop
        anchors = np.flatnonzero(known)
        # the anchors unrolled once more, so every bridge vertex lies between two of them
        position = np.concatenate([arc[anchors] - arc[-1], arc[anchors], arc[anchors] + arc[-1]])
        anchor_rows = np.concatenate([rows[anchors]] * 3)
        for i in np.flatnonzero(~known):
            after = np.searchsorted(position, arc[i])
            s_a, s_b = position[after - 1], position[after]
            share = (arc[i] - s_a) / max(s_b - s_a, 1e-12)
            reference[start + i] = (1.0 - share) * anchor_rows[after - 1] + share * anchor_rows[after]
    return reference


def edges_of(faces: np.ndarray) -> np.ndarray:
    """Unique undirected edges (i < j)."""
    edges = np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    return np.unique(edges, axis=0)


def bridge_scores(body, vertices, faces, weights, on_body, poses, skinned, posed_body, reference_rows) -> dict:
    """``stretch``, ``seam``, ``bridge_gap_mm``, ``blend_tv`` and ``blend_mm`` of the module docstring, for
    ``weights`` on the skirt (``reference_rows``: its truth rows, read on the body only)."""
    edges = edges_of(faces)
    rest_length = np.linalg.norm(vertices[edges[:, 0]] - vertices[edges[:, 1]], axis=1)
    bridge = ~on_body
    rest_gap = SurfaceIndex(body.vertices, body.faces).closest(vertices[bridge]).distance
    reference = ring_blend(vertices, reference_rows, on_body)
    blend_tv = 0.5 * np.abs(weights[bridge] - reference[bridge]).sum(axis=1)
    stretch, gap, blend = [], [], []
    for pose in poses:
        moved = skinned(body, vertices, weights, pose)
        blend.append(np.mean(np.linalg.norm(moved[bridge] - skinned(body, vertices, reference, pose)[bridge], axis=1)))
        length = np.linalg.norm(moved[edges[:, 0]] - moved[edges[:, 1]], axis=1)
        stretch.append(np.mean(np.abs(length / rest_length - 1.0)))
        posed = SurfaceIndex(posed_body(pose), body.faces).closest(moved[bridge]).distance
        gap.append(np.mean(np.abs(posed - rest_gap)))
    jump = 0.5 * np.abs(weights[edges[:, 0]] - weights[edges[:, 1]]).sum(axis=1)
    return {"stretch": float(np.mean(stretch)), "seam": float(jump.max()), "bridge_gap_mm": float(1000 * np.mean(gap)),
            "blend_tv": float(np.mean(blend_tv)), "blend_mm": float(1000 * np.mean(blend))}
