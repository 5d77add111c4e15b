"""The source's own reflection (ib_addon.correspondence.reflections)."""

import numpy as np

from ib_addon.correspondence import IntrinsicOptions
from ib_addon.correspondence.orientation import outward_faces
from ib_addon.shape import Shape

from map_shapes import lumpy_sphere


def test_the_source_reflection_is_computed_once_per_shape(monkeypatch):
    from ib_addon.correspondence import reflections

    vertices, faces = lumpy_sphere(3, mirror_symmetric=True)
    shape = Shape(vertices, faces)
    oriented = outward_faces(shape.mesh.vertices, shape.mesh.faces)
    calls = []
    original = reflections.self_symmetry
    monkeypatch.setattr(reflections, "self_symmetry", lambda *args: calls.append(1) or original(*args))
    # the sphere is mirror-symmetric as placed: its mirror points give the reflection, no estimate runs
    placed = reflections.source_reflection(shape, 30, IntrinsicOptions(weights=(0.1, 0.001, 1.0, 0.5)), oriented)
    assert not calls
    positions = shape.mesh.vertices
    assert np.mean(placed == np.arange(shape.vertex_count)) < 0.2
    assert np.median(np.linalg.norm(positions[placed[placed]] - positions, axis=1)) < 0.1
    # a shape not symmetric as placed gets the estimate, once per shape and size
    monkeypatch.setattr(reflections, "placed_reflection", lambda shape: None)
    first = reflections.source_reflection(shape, 30, IntrinsicOptions(), oriented)
    again = reflections.source_reflection(shape, 30, IntrinsicOptions(), oriented)
    assert len(calls) == 1 and again is first
    reflections.source_reflection(shape, 20, IntrinsicOptions(), oriented)  # another size: computed
    assert len(calls) == 2
    # a reflection: mostly not the identity, and applied twice it comes back near the start
    assert np.mean(first == np.arange(shape.vertex_count)) < 0.2
    assert np.median(np.linalg.norm(positions[first[first]] - positions, axis=1)) < 0.1
