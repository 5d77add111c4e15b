"""Maps known as point maps: the identity of two meshes with the same topology, and a given point map."""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..maps import functional_map_from_p2p, validate_p2p
from ..shape import Shape
from .estimate import MapEstimate


def active_p2p(
    source: Shape, target: Shape, p2p_input: np.ndarray, name: str = "the point map", hint: str = ""
) -> np.ndarray:
    """A point map over input vertices restricted to active vertices of both shapes.

    Target vertices that are loose are dropped by the restriction; a target
    vertex mapped to a loose source vertex is an error. ``name`` names the
    map in messages, ``hint`` ends the one about loose source vertices.
    """
    p2p_input = validate_p2p(p2p_input, target.input_vertex_count, source.input_vertex_count)
    chosen = target.from_input(p2p_input)
    if np.any(chosen < 0):
        raise InputError(f"{name} leaves some target vertices that lie on faces unmapped (-1)")
    mapped = source.mesh.active_of_input[chosen]
    if np.any(mapped < 0):
        count = int(np.count_nonzero(mapped < 0))
        raise InputError(f"{name} sends {count} target vertices on faces to loose source vertices{hint}")
    return mapped


def with_input_indices(source: Shape, target: Shape, estimate: MapEstimate) -> MapEstimate:
    """The estimate with its point map also over input vertices (:func:`input_p2p`), when it has one and not yet that."""
    if estimate.p2p is None and estimate.point_map is not None:
        estimate.p2p = input_p2p(source, target, estimate.point_map)
    return estimate


def input_p2p(source: Shape, target: Shape, active: np.ndarray) -> np.ndarray:
    """A point map over active vertices spread to the target's *input* vertices.

    Values are source *input* vertex indices (the first input vertex of each
    active source vertex); a loose target vertex (no face, no weight in any
    output) gets -1.
    """
    first_input = np.full(source.vertex_count, -1, dtype=np.int64)
    used = np.flatnonzero(source.mesh.active_of_input >= 0)
    first_input[source.mesh.active_of_input[used[::-1]]] = used[::-1]
    return target.to_input(first_input[active], fill=-1)


def map_from_p2p(source: Shape, target: Shape, p2p_input: np.ndarray, k_source: int, k_target: int, mode: str = "p2p") -> MapEstimate:
    """C from a known point map: ``C = Φ_Nᵀ A_N Π Φ_M``, built when first read (:class:`MapEstimate`).

    The point map is checked at once.
    """
    if mode == "identity":
        mapped = active_p2p(
            source, target, p2p_input, "the identity map", " (the meshes' loose vertices differ: use map mode spatial or intrinsic)"
        )
    else:
        mapped = active_p2p(source, target, p2p_input)

    def build() -> np.ndarray:
        phi_m = source.spectrum(k_source).eigenvectors
        phi_n = target.spectrum(k_target).eigenvectors
        return functional_map_from_p2p(phi_n, target.mass, phi_m, mapped)

    return MapEstimate(build, mode, p2p=np.asarray(p2p_input, dtype=np.int64), point_map=mapped)


def same_topology(source: Shape, target: Shape) -> bool:
    """Same input vertex count, same welding and the same triangles: the identity applies."""
    return (
        source.input_vertex_count == target.input_vertex_count
        and np.array_equal(source.mesh.active_of_input, target.mesh.active_of_input)
        and np.array_equal(source.mesh.faces, target.mesh.faces)
    )
