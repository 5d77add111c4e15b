"""The descriptor maps the intrinsic estimate starts from (ib_addon.correspondence.descriptors_start)."""

import numpy as np

from ib_addon.correspondence import IntrinsicOptions
from ib_addon.correspondence.descriptors_start import intrinsic_candidates
from ib_addon.correspondence.orientation import outward_faces
from ib_addon.shape import Shape

from map_shapes import lumpy_sphere


def test_descriptor_maps_of_a_shape_onto_itself_reuse_one_side():
    vertices, faces = lumpy_sphere(3, mirror_symmetric=True)
    shape, twin = Shape(vertices, faces), Shape(vertices, faces)
    oriented = outward_faces(shape.mesh.vertices, shape.mesh.faces)
    none = np.zeros((0, 2), dtype=np.int64)
    options = IntrinsicOptions()
    reused = intrinsic_candidates(shape, shape, 30, none, options, oriented, oriented)  # one side computed
    separate = intrinsic_candidates(shape, twin, 30, none, options, oriented, oriented.copy())  # both sides
    for (name, a), (other, b) in zip(reused, separate):
        assert name == other
        assert np.allclose(a, b, rtol=0, atol=1e-9 * np.abs(b).max())
    # every term vanishes at C = I for a self-map: the orientation term is weighed by traces,
    # and the maps are the identity and a reflection (diagonal ±1 on this symmetric sphere)
    preserving, reversing = reused[0][1], reused[1][1]
    assert np.allclose(preserving[:10, :10], np.eye(10), atol=1e-3)
    diagonal = np.diag(reversing)[:10]
    assert np.allclose(np.abs(diagonal), 1.0, atol=0.05) and np.any(diagonal < 0)


def test_the_kept_signature_terms_with_landmark_columns_are_the_terms_of_all_columns():
    """A second estimate takes the signature's terms kept from the first and adds the landmark columns: the
    same coefficients and operators as those of all descriptor columns computed together."""
    from ib_addon.correspondence.descriptors_start import (
        column_terms, descriptor_terms, landmark_descriptors, operator_quadrature, signature_descriptors,
    )
    from ib_addon.descriptors import log_energies

    vertices, faces = lumpy_sphere(3)
    shape = Shape(vertices, faces)
    oriented = outward_faces(shape.mesh.vertices, shape.mesh.faces)
    options = IntrinsicOptions()
    values = (shape.spectrum(30).eigenvalues,) * 2
    energies = (*log_energies(values, options.descriptor_count), *log_energies(values, options.landmark_energies))
    none = np.zeros(0, dtype=np.int64)
    first = descriptor_terms(shape, none, oriented, 30, 20, options, energies)  # kept
    landmarks = np.array([3, 50, 120])
    split = descriptor_terms(shape, landmarks, oriented, 30, 20, options, energies)
    together = np.hstack([signature_descriptors(shape, 30, energies), landmark_descriptors(shape, 30, landmarks, energies)])
    signature_ops = np.arange(0, options.descriptor_count, options.operator_stride)
    landmark_ops = (options.descriptor_count + np.arange(3)[:, None] * options.landmark_energies
                    + np.arange(0, options.landmark_energies, options.operator_stride)[None, :]).reshape(-1)
    whole = column_terms(shape, together, np.concatenate([signature_ops, landmark_ops]), 20,
                         operator_quadrature(shape, oriented))
    assert split[0].shape == (20, options.descriptor_count + 3 * options.landmark_energies)
    assert first[1].shape[0] == signature_ops.size and split[1].shape[0] == signature_ops.size + landmark_ops.size
    for part, reference in zip(split, whole):
        assert np.allclose(part, reference, rtol=0, atol=1e-10 * np.abs(reference).max())
