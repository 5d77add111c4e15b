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
