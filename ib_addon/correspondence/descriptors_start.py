"""The intrinsic estimate's start: descriptor-based functional maps at a small size k₀, both orientations.

Wave kernel signatures (and wave kernels about any landmarks) on both
shapes, their coefficients and commutativity and orientation operators,
and the orientation-preserving and -reversing maps that minimise the
descriptor energy (:mod:`ib_addon.descriptor_map`).
"""

from __future__ import annotations

import hashlib
import weakref

import numpy as np

from ..descriptor_map import multiplication_operators, orientation_operators, solve_descriptor_maps
from ..descriptors import landmark_wave_kernels, log_energies, normalise_columns, wave_kernel_signature
from ..mesh import triangle_areas
from ..shape import Shape
from .options import IntrinsicOptions
from .refinement import search_cells


def signature_descriptors(shape: Shape, k: int, energies: tuple) -> np.ndarray:
    """Wave kernel signatures at the shared energies, columns mass-normalised (``energies`` as in
    :func:`descriptor_terms`)."""
    spectrum = shape.spectrum(k)
    signature_energies, signature_sigma = energies[:2]
    return normalise_columns(
        wave_kernel_signature(spectrum.eigenvalues, spectrum.eigenvectors, signature_energies, signature_sigma), shape.mass
    )


def landmark_descriptors(shape: Shape, k: int, landmarks: np.ndarray, energies: tuple) -> np.ndarray:
    """Per landmark, wave kernels centred there at the shared landmark energies; columns mass-normalised."""
    spectrum = shape.spectrum(k)
    landmark_energies, landmark_sigma = energies[2:]
    return normalise_columns(
        landmark_wave_kernels(spectrum.eigenvalues, spectrum.eigenvectors, landmarks, landmark_energies, landmark_sigma),
        shape.mass,
    )


def column_terms(shape: Shape, descriptors: np.ndarray, ops: np.ndarray, k0: int, quadrature: tuple) -> tuple:
    """The descriptors' coefficients ``Φᵀ A F`` (k₀ × columns) and the multiplication and orientation operators
    of the columns ``ops``, summed over ``quadrature`` (:func:`operator_quadrature`). Column by column, so the
    terms of some columns and of the others, put side by side, are the terms of all."""
    phi = shape.spectrum(k0).eigenvectors
    rows, weights, chosen, face_scale = quadrature
    return (
        phi.T @ (shape.mass[:, None] * descriptors),
        multiplication_operators(phi[rows], weights, descriptors[rows][:, ops]),
        face_scale * orientation_operators(shape.mesh.vertices, chosen, phi, descriptors[:, ops]),
    )


#: :func:`signature_terms` kept per shape, for as long as the shape lives.
_SIGNATURE_TERMS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def signature_terms(shape: Shape, faces: np.ndarray, size: int, k0: int, options: IntrinsicOptions, energies: tuple) -> tuple:
    """:func:`column_terms` of the wave kernel signatures (:func:`signature_descriptors`), kept per shape, faces,
    sizes, options and energies: the second estimate of the automatic landmarks asks for them again (the same
    shapes and energies, only the landmark columns are new), as does a reverse estimate."""
    digest = hashlib.blake2b(np.ascontiguousarray(faces).tobytes(), digest_size=12).hexdigest()
    key = (digest, size, k0, options.descriptor_count, options.operator_stride, energies[0].tobytes(), float(energies[1]))
    kept = _SIGNATURE_TERMS.setdefault(shape, {})
    if key not in kept:
        ops = np.arange(0, options.descriptor_count, options.operator_stride)
        kept[key] = column_terms(shape, signature_descriptors(shape, size, energies), ops, k0, operator_quadrature(shape, faces))
    return kept[key]


def descriptor_terms(
    shape: Shape, landmarks: np.ndarray, faces: np.ndarray, size: int, k0: int,
    options: IntrinsicOptions, energies: tuple,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One side of the descriptor map's energy: the descriptors' coefficients ``Φᵀ A F`` (k₀ × descriptors),
    and the multiplication and orientation operators of the columns :func:`operator_columns` names.

    The descriptors are the wave kernel signatures (:func:`signature_terms`,
    kept per shape) and, per landmark, wave kernels centred there
    (:func:`landmark_descriptors`); ``energies`` = (signature energies,
    their σ, landmark energies, their σ), shared by both shapes. The
    operators are sums over vertices and triangles; on a shape of more
    than ``maps.THINNING_ABOVE_VERTICES`` vertices they are summed over a
    sample (:func:`operator_quadrature`), since the k₀ × k₀ operators of
    smooth functions need no more (the descriptor map only starts ZoomOut).
    """
    signature = signature_terms(shape, faces, size, k0, options, energies)
    if not landmarks.size:
        return signature
    per_landmark = np.arange(0, options.landmark_energies, options.operator_stride)
    ops = (np.arange(landmarks.shape[0])[:, None] * options.landmark_energies + per_landmark[None, :]).reshape(-1)
    around = column_terms(shape, landmark_descriptors(shape, size, landmarks, energies), ops, k0,
                          operator_quadrature(shape, faces))
    return (np.hstack([signature[0], around[0]]), np.concatenate([signature[1], around[1]]),
            np.concatenate([signature[2], around[2]]))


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
    terms = (size, k0, options, energies)
    a, dm, om = descriptor_terms(source, landmarks[:, 0], source_faces, *terms)
    itself = target is source and target_faces is source_faces and np.array_equal(landmarks[:, 0], landmarks[:, 1])
    b, dn, on = (a, dm, om) if itself else descriptor_terms(target, landmarks[:, 1], target_faces, *terms)
    lam_m, lam_n = source.spectrum(k0).eigenvalues, target.spectrum(k0).eigenvalues
    preserving, reversing = solve_descriptor_maps(a, b, lam_m, lam_n, dm, dn, om, on, options.weights)
    return [("preserving", preserving), ("reversing", reversing)]
