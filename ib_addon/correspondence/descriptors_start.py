"""The intrinsic estimate's start: descriptor-based functional maps at a small size k₀, both orientations.

Wave kernel signatures (and wave kernels about any landmarks) on both
shapes, their coefficients and commutativity and orientation operators,
and the orientation-preserving and -reversing maps that minimise the
descriptor energy (:mod:`ib_addon.descriptor_map`).
"""

from __future__ import annotations

import numpy as np

from ..descriptor_map import multiplication_operators, orientation_operators, solve_descriptor_maps
from ..descriptors import landmark_wave_kernels, log_energies, normalise_columns, wave_kernel_signature
from ..mesh import triangle_areas
from ..shape import Shape
from .options import IntrinsicOptions
from .refinement import search_cells


def spectral_descriptors(shape: Shape, k: int, landmarks: np.ndarray, options: IntrinsicOptions, energies: tuple) -> np.ndarray:
    """Wave kernel signatures and, per landmark, wave kernels centred there; columns mass-normalised.

    ``energies`` = (signature energies, landmark energies, σ of each), shared by both shapes.
    """
    spectrum = shape.spectrum(k)
    signature_energies, signature_sigma, landmark_energies, landmark_sigma = energies
    columns = [wave_kernel_signature(spectrum.eigenvalues, spectrum.eigenvectors, signature_energies, signature_sigma)]
    if landmarks.size:
        columns.append(
            landmark_wave_kernels(spectrum.eigenvalues, spectrum.eigenvectors, landmarks, landmark_energies, landmark_sigma)
        )
    return normalise_columns(np.concatenate(columns, axis=1), shape.mass)


def operator_columns(options: IntrinsicOptions, landmark_count: int) -> np.ndarray:
    """Descriptor columns that also give commutativity and orientation operators."""
    signature = np.arange(0, options.descriptor_count, options.operator_stride)
    per_landmark = np.arange(0, options.landmark_energies, options.operator_stride)
    landmark = (options.descriptor_count + np.arange(landmark_count)[:, None] * options.landmark_energies + per_landmark[None, :]).reshape(-1)
    return np.concatenate([signature, landmark])


def descriptor_terms(
    shape: Shape, landmarks: np.ndarray, faces: np.ndarray, size: int, k0: int, ops: np.ndarray,
    options: IntrinsicOptions, energies: tuple,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One side of the descriptor map's energy: the descriptors' coefficients ``Φᵀ A F`` (k₀ × descriptors),
    and the multiplication and orientation operators of the columns ``ops``.

    The operators are sums over vertices and triangles; on a shape of more
    than ``maps.THINNING_ABOVE_VERTICES`` vertices they are summed over a
    sample (:func:`operator_quadrature`), since the k₀ × k₀ operators of
    smooth functions need no more (the descriptor map only starts ZoomOut).
    """
    descriptors = spectral_descriptors(shape, size, landmarks, options, energies)
    phi = shape.spectrum(k0).eigenvectors
    rows, weights, chosen, face_scale = operator_quadrature(shape, faces)
    return (
        phi.T @ (shape.mass[:, None] * descriptors),
        multiplication_operators(phi[rows], weights, descriptors[rows][:, ops]),
        face_scale * orientation_operators(shape.mesh.vertices, chosen, phi, descriptors[:, ops]),
    )


def operator_quadrature(shape: Shape, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Vertices with weights, and triangles with a scale, over which :func:`descriptor_terms` sums its operators.

    Every vertex with its mass and every triangle (scale 1), up to
    ``maps.THINNING_ABOVE_VERTICES`` vertices. Above, a quadrature: the vertices of
    :func:`search_cells`, each weighted by the mass of its geodesic Voronoi
    cell, ``w_r = Σ_{v: nearest(v) = r} A_v`` (so the weights still sum to
    the area), and as many triangles as twice those vertices, drawn
    uniformly (seeded), their sum scaled by ``area(all) / area(drawn)``.
    """
    cells = search_cells(shape)
    if cells is None:
        return np.arange(shape.vertex_count), shape.mass, faces, 1.0
    rows, nearest = cells
    weights = np.bincount(np.searchsorted(rows, nearest), weights=shape.mass, minlength=rows.size)
    count = min(faces.shape[0], 2 * rows.size)
    chosen = faces[np.sort(np.random.default_rng(0).choice(faces.shape[0], size=count, replace=False))]
    # the lumped masses sum to the area of all triangles
    scale = float(shape.mass.sum() / triangle_areas(shape.mesh.vertices, chosen).sum())
    return rows, weights, chosen, scale


def intrinsic_candidates(
    source: Shape,
    target: Shape,
    size: int,
    landmarks: np.ndarray,
    options: IntrinsicOptions,
    source_faces: np.ndarray,
    target_faces: np.ndarray,
) -> list[tuple[str, np.ndarray]]:
    """The orientation-preserving and -reversing descriptor maps (k₀ × k₀), both solved.

    A shape mapped to itself (:func:`self_symmetry`) has the same
    descriptors and operators on both sides; they are computed once.
    """
    k0 = min(options.initial_size, size)
    values = (source.spectrum(size).eigenvalues, target.spectrum(size).eigenvalues)
    energies = (*log_energies(values, options.descriptor_count), *log_energies(values, options.landmark_energies))
    terms = (size, k0, operator_columns(options, landmarks.shape[0]), options, energies)
    a, dm, om = descriptor_terms(source, landmarks[:, 0], source_faces, *terms)
    itself = target is source and target_faces is source_faces and np.array_equal(landmarks[:, 0], landmarks[:, 1])
    b, dn, on = (a, dm, om) if itself else descriptor_terms(target, landmarks[:, 1], target_faces, *terms)
    lam_m, lam_n = source.spectrum(k0).eigenvalues, target.spectrum(k0).eigenvalues
    preserving, reversing = solve_descriptor_maps(a, b, lam_m, lam_n, dm, dn, om, on, options.weights)
    return [("preserving", preserving), ("reversing", reversing)]
