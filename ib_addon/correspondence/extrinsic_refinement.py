"""An extrinsic refinement of the final point map: the source deformed onto the target, then matched in a product space.

Between bodies of other proportions the intrinsic map shifts part
boundaries by about a centimetre (docs/bodies.md, "Precision"): a heavy
body is not an isometry of a thin one, and the spectral embedding is a
fixed point of its own criterion there. Characters in one scene share a
frame, so the meshes' coordinates are a cue the spectral embedding lacks.
In the spirit of Smooth Shells (Eisenberger, Lähner, Cremers 2020) and of
non-rigid ICP, from the point map π (target vertex → source vertex):

1. a similarity ``x ↦ s R x + t`` of the source onto the target from the
   matched pairs (:func:`similarity_fit`);
2. a smooth deformation ``X' = s R X + t + Φ_M[:, :k_d] τ`` fitted to the
   matched pairs with the low frequencies free and the high ones held
   (:func:`fitted_deformation`);
3. each target vertex matched again to the nearest source vertex in the
   product space ``[α Φ_N, w X_N, w_n n_N]`` against
   ``[α Φ_M Cᵀ, w X', w_n n']`` (:func:`product_embeddings`): the spectral
   part keeps the map on its limb (an arm does not jump onto the torso it
   touches), the coordinates pull the boundaries to where the surfaces
   overlap, the normals keep facing sides apart;

steps 2–3 repeat with ``k_d`` growing (coarse to fine), landmarks fixed.

Beyond the paper; ``IntrinsicOptions.extrinsic_refinement = "auto"`` by
default, on meshes of up to ``extrinsic_refinement_vertices`` (measured on
the 20 pairs of ``bench bodies``: 0.961 → 0.970 with and without five
landmarks). ``"off"`` leaves every map; ``"on"`` refines every map; ``"auto"`` leaves out maps near an
isometry (one body in two poses), whose Laplacian commutativity defect
(:func:`commutativity_defect`) is below ``ISOMETRIC_DEFECT``: there the
intrinsic map is already right to a few vertices, and a smooth deformation
of 200 eigenfunctions cannot bend a limb at its joints as sharply as a pose
does (docs/bodies.md, "An extrinsic refinement").
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..maps import functional_map_from_p2p, nearest_on_surface, surface_patches
from ..shape import Shape
from .estimate import _present
from .options import IntrinsicOptions, switched_on
from .orientation import shape_outward_faces, shape_vertex_normals, vertex_normals

#: ``"auto"`` refines a map whose commutativity defect is at least this: measured on the twenty pairs of
#: ``bench bodies --per-family 4``, 0.054–0.103 for a body in two poses, 0.13–0.22 between bodies of other
#: proportions (remeshed, partial and in other poses included).
ISOMETRIC_DEFECT = 0.12


@dataclass(frozen=True)
class ExtrinsicSettings:
    """The refinement's parameters (module docstring).

    ``deformation_sizes``: k_d of each round (coarse to fine);
    ``regularisation``: μ of :func:`fitted_deformation`; ``spectral_size``:
    eigenfunctions of the product space's spectral part; ``spectral_weight``:
    α; ``coordinate_weight``: w (coordinates of the unit-area shapes);
    ``normal_weight``: w_n; ``plane_weight``: β of :func:`fitted_deformation`.
    Each size stays below both shapes' vertex counts.
    """

    deformation_sizes: tuple[int, ...] = (20, 50, 100, 200)
    regularisation: float = 1e-3
    spectral_size: int = 50
    spectral_weight: float = 1.0
    coordinate_weight: float = 100.0
    normal_weight: float = 3.0
    plane_weight: float = 10.0


@dataclass(frozen=True)
class ExtrinsicFigures:
    """What the refinement did: the map's commutativity ``defect`` (:func:`commutativity_defect`), whether it was
    ``refined`` (``"auto"`` leaves near-isometric maps), its rounds, the share of target area whose match moved,
    and the mass-weighted RMS distance (unit-area coordinates) between the matched pairs after the similarity
    and after the last deformation."""

    defect: float | None
    refined: bool
    rounds: int = 0
    moved_share: float = 0.0
    residual_aligned: float | None = None
    residual_deformed: float | None = None

    def as_dict(self) -> dict:
        return _present(self)


def similarity_fit(source_points: np.ndarray, target_points: np.ndarray, weights: np.ndarray):
    """The proper similarity ``(s, R, t)`` minimising ``Σ_y a_y |s R x_y + t − y|²`` over pairs ``(x_y, y)``
    (Umeyama 1991): with centred pairs ``x̃, ỹ`` and ``M = Σ a ỹ x̃ᵀ = U Σ Vᵀ``, ``R = U diag(1, 1, det UVᵀ) Vᵀ``
    (never a mirror image), ``s = tr(Σ D) / Σ a |x̃|²``, ``t = ȳ − s R x̄``."""
    w = weights / weights.sum()
    source_centre, target_centre = w @ source_points, w @ target_points
    xs, ys = source_points - source_centre, target_points - target_centre
    cross = (ys * w[:, None]).T @ xs
    u, sigma, vt = np.linalg.svd(cross)
    d = np.array([1.0, 1.0, np.sign(np.linalg.det(u @ vt)) or 1.0])
    rotation = (u * d) @ vt
    scale = float((sigma * d).sum() / (w @ (xs * xs).sum(axis=1)))
    return scale, rotation, target_centre - scale * rotation @ source_centre


def fitted_deformation(
    points: np.ndarray, basis: np.ndarray, eigenvalues: np.ndarray, p2p: np.ndarray, target_points: np.ndarray,
    target_mass: np.ndarray, regularisation: float, target_normals: np.ndarray | None = None, plane_weight: float = 0.0,
) -> np.ndarray:
    """Coefficients τ (k_d × 3) of the displacement ``Φ τ`` of the source ``points`` towards the target:

        min_τ Σ_y a_y |X(π y) + Φ(π y) τ − Y(y)|² + β Σ_y a_y (n_y · (X(π y) + Φ(π y) τ − Y(y)))²
              + μ Σ_i λ_i |τ_i|²

    (``basis`` Φ = Φ_M[:, :k_d], ``eigenvalues`` λ_i, β ``plane_weight``; the
    point-to-plane term lets the map slide along the target). Normal
    equations ``(Φ_πᵀ A Φ_π + μ Λ) τ = Φ_πᵀ A (Y − X_π)`` without the plane
    term, the 3 k_d × 3 k_d system of ``vec τ`` with it. μ is relative to
    the data term's scale (``tr Φ_πᵀ A Φ_π / k_d``, eigenvalues over their
    largest), so one μ means the same at every k_d.
    """
    phi = basis[p2p]
    residual = target_points - points[p2p]
    a = target_mass / target_mass.sum()
    k = phi.shape[1]
    trace = float(a @ np.einsum("ij,ij->i", phi, phi))  # tr Φ_πᵀ A Φ_π
    penalty = regularisation * trace / k * eigenvalues / max(float(eigenvalues.max()), 1e-12)
    if plane_weight <= 0 or target_normals is None:
        return np.linalg.solve(phi.T @ (a[:, None] * phi) + np.diag(penalty), phi.T @ (a[:, None] * residual))
    # vec τ ordered (coordinate, eigenfunction): block (c, c') of the plane term is Φ_πᵀ diag(β a n_c n_c') Φ_π,
    # formed once per pair c ≤ c' (six products of n × k by k × k instead of one of n × 3k by 3k × 3k)
    lhs = np.empty((3 * k, 3 * k))
    projected = np.einsum("ij,ij->i", target_normals, residual)
    rhs = np.empty(3 * k)
    for c in range(3):
        rows = slice(c * k, (c + 1) * k)
        rhs[rows] = phi.T @ (a * (residual[:, c] + plane_weight * target_normals[:, c] * projected))
        for d in range(c, 3):
            weight = plane_weight * a * target_normals[:, c] * target_normals[:, d]
            if c == d:
                weight = weight + a
            block = phi.T @ (weight[:, None] * phi)
            if c == d:
                block[np.diag_indices(k)] += penalty
            lhs[rows, d * k:(d + 1) * k] = block
            lhs[d * k:(d + 1) * k, rows] = block.T
    return np.linalg.solve(lhs, rhs).reshape(3, k).T


def product_embeddings(
    source_spectral: np.ndarray, target_spectral: np.ndarray, source_points: np.ndarray, target_points: np.ndarray,
    source_normals: np.ndarray, target_normals: np.ndarray, settings: ExtrinsicSettings,
) -> tuple[np.ndarray, np.ndarray]:
    """``[α Φ_M Cᵀ, w X', w_n n']`` and ``[α Φ_N, w X_N, w_n n_N]``: the rows a nearest-neighbour step compares."""
    alpha, w, wn = settings.spectral_weight, settings.coordinate_weight, settings.normal_weight
    source = np.hstack([alpha * source_spectral, w * source_points, wn * source_normals])
    target = np.hstack([alpha * target_spectral, w * target_points, wn * target_normals])
    return source, target


@dataclass(frozen=True)
class ExtrinsicMap:
    """The refined point map (target → source), its figures, and the product-space rows of its last match
    (``source_rows`` n_M × d, ``target_rows`` n_N × d: :func:`product_embeddings`), in which the pull-back
    into the source's triangles is found (:func:`~ib_addon.spectral_projection.refine_to_triangles`)."""

    p2p: np.ndarray
    figures: ExtrinsicFigures
    source_rows: np.ndarray
    target_rows: np.ndarray


def extrinsic_point_map(
    source: Shape, target: Shape, p2p: np.ndarray, landmarks: np.ndarray, settings: ExtrinsicSettings = ExtrinsicSettings(),
) -> ExtrinsicMap:
    """The point map ``p2p`` (target → source, connected shapes) after the extrinsic refinement (module docstring).

    ``landmarks`` are (source, target) pairs of the shapes' vertices; they stay fixed.
    """
    sizes = [min(k, source.vertex_count - 1) for k in settings.deformation_sizes]
    k_e = min(settings.spectral_size, source.vertex_count - 1, target.vertex_count - 1)
    spectrum = source.spectrum(max(max(sizes), k_e))
    phi_m = spectrum.eigenvectors
    phi_n = target.spectrum(k_e).eigenvectors
    source_faces = shape_outward_faces(source)
    target_points = target.mesh.vertices
    target_normals = shape_vertex_normals(target)  # of its outward faces, kept with the shape
    patches = surface_patches(source)
    start = p2p.copy()
    scale, rotation, shift = similarity_fit(source.mesh.vertices[p2p], target_points, target.mass)
    placed = scale * source.mesh.vertices @ rotation.T + shift
    aligned = rms(placed[p2p] - target_points, target.mass)
    deformed = placed
    for k_d in sizes:
        tau = fitted_deformation(placed, phi_m[:, :k_d], spectrum.eigenvalues[:k_d], p2p, target_points, target.mass,
                                 settings.regularisation, target_normals, settings.plane_weight)
        deformed = placed + phi_m[:, :k_d] @ tau
        normals = vertex_normals(deformed, source_faces)
        functional_map = functional_map_from_p2p(phi_n[:, :k_e], target.mass, phi_m[:, :k_e], p2p)
        points, queries = product_embeddings(phi_m[:, :k_e] @ functional_map.T, phi_n[:, :k_e], deformed, target_points,
                                             normals, target_normals, settings)
        p2p = nearest_on_surface(points, queries, patches, start=p2p)
        if landmarks.size:
            p2p[landmarks[:, 1]] = landmarks[:, 0]
    moved = float(target.mass[p2p != start].sum() / target.mass.sum())
    figures = ExtrinsicFigures(None, True, len(sizes), round(moved, 4), round(aligned, 5),
                               round(rms(deformed[p2p] - target_points, target.mass), 5))
    return ExtrinsicMap(p2p, figures, points, queries)


def commutativity_defect(source: Shape, target: Shape, p2p: np.ndarray, size: int) -> float:
    """``‖C Λ_M − Λ_N C‖_F / ‖Λ_N C‖_F`` with ``C = Φ_Nᵀ A_N Π Φ_M`` (eq. 10) at ``size``: 0 when C commutes with
    the Laplacians, as the map of an isometry does; large between bodies of other proportions."""
    spectrum_m, spectrum_n = source.spectrum(size), target.spectrum(size)
    functional_map = functional_map_from_p2p(spectrum_n.eigenvectors, target.mass, spectrum_m.eigenvectors, p2p)
    scaled = spectrum_n.eigenvalues[:, None] * functional_map
    return float(np.linalg.norm(functional_map * spectrum_m.eigenvalues[None, :] - scaled) / max(np.linalg.norm(scaled), 1e-300))


def refinement_spectrum_size(source: Shape, target: Shape, options: IntrinsicOptions,
                             settings: ExtrinsicSettings = ExtrinsicSettings()) -> int:
    """The source eigenpairs the refinement reads (the largest deformation size), 0 when ``options`` switch it off
    for these (connected) shapes. A source spectrum computed before the map with this many pairs serves the map
    and the refinement alike: one eigensolve instead of two (on the 7K pair of ``bench bodies``, k = 200 takes
    0.48 s, k = 100 0.22 s). ``"auto"`` decides on the map itself, so a body in two poses pays the larger
    solve and skips the refinement."""
    if not switched_on(options.extrinsic_refinement, source, target, options.extrinsic_refinement_vertices):
        return 0
    return min(max(settings.deformation_sizes), source.vertex_count - 1)


def extrinsic_refined_map(
    source: Shape, target: Shape, p2p: np.ndarray, size: int, landmarks: np.ndarray, options: IntrinsicOptions,
) -> tuple[np.ndarray, ExtrinsicFigures | None, ExtrinsicMap | None]:
    """The point map ``p2p`` (target → source, connected shapes, estimated at ``size``) as
    ``options.extrinsic_refinement`` asks (module docstring), its figures and the refinement itself:
    unchanged with no figures when ``"off"``, or ``"auto"`` on shapes of more than
    ``options.extrinsic_refinement_vertices``; unchanged with its defect when ``"auto"`` finds it near an
    isometry; else :func:`extrinsic_point_map`."""
    if not switched_on(options.extrinsic_refinement, source, target, options.extrinsic_refinement_vertices):
        return p2p, None, None
    defect = round(commutativity_defect(source, target, p2p, size), 4)
    if options.extrinsic_refinement == "auto" and defect < ISOMETRIC_DEFECT:
        return p2p, ExtrinsicFigures(defect, False), None
    refined = extrinsic_point_map(source, target, p2p, landmarks)
    return refined.p2p, replace(refined.figures, defect=defect), refined


def rms(differences: np.ndarray, mass: np.ndarray) -> float:
    """``sqrt(Σ a_y |d_y|² / Σ a_y)``."""
    return float(np.sqrt(mass @ (differences * differences).sum(axis=1) / mass.sum()))
