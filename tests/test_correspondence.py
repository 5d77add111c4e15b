"""The map estimate's dispatch (ib_addon.correspondence.estimate_map): the automatic mode and bad input."""

import pytest

from ib_addon.correspondence import estimate_map, same_topology
from ib_addon.errors import InputError
from ib_addon.shape import Shape

from map_shapes import bend, lumpy_sphere, permuted


def test_auto_picks_identity_spatial_or_intrinsic():
    vertices, faces = lumpy_sphere(3)
    source = Shape(vertices, faces)
    same = Shape(vertices * 1.01, faces)
    assert same_topology(source, same)
    assert estimate_map(source, same, 30, 30, "auto").mode == "identity"
    new_vertices, new_faces, _ = permuted(vertices, faces)
    overlapping = Shape(new_vertices, new_faces)
    assert estimate_map(source, overlapping, 30, 30, "auto").mode == "spatial"
    bent_vertices, bent_faces, _ = permuted(bend(vertices) + [0, 0, 2.0], faces)
    apart = Shape(bent_vertices, bent_faces)
    estimate = estimate_map(source, apart, 30, 30, "auto")
    assert estimate.mode == "intrinsic" and estimate.quality.auto.reason == "surfaces apart"

def test_unknown_mode_and_bad_landmarks_are_input_errors():
    vertices, faces = lumpy_sphere(2)
    shape = Shape(vertices, faces)
    with pytest.raises(InputError, match="unknown map mode"):
        estimate_map(shape, shape, 10, 10, "magic")
    with pytest.raises(InputError, match="landmark"):
        estimate_map(shape, shape, 10, 10, "intrinsic", landmarks=[[0, len(vertices) + 3]])
    with pytest.raises(InputError, match="alignment"):
        estimate_map(shape, shape, 10, 10, "spatial", align="wobbly")
