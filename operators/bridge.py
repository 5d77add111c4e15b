"""Blender data ⇄ numpy arrays: mesh geometry, vertex groups, color attributes.

Reading never changes the scene; writing happens only at the end of an
operator, after every check has passed.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass

import numpy as np

from ..ib_addon import InputError


@dataclass
class MeshData:
    """An object's geometry as arrays, with what is needed to find it again."""

    object_name: str
    vertices: np.ndarray  # (n, 3) world-space positions
    triangles: np.ndarray  # (m, 3) vertex indices
    fingerprint: str
    pointer: int = 0  # ``obj.as_pointer()``: the same object, not another one given its name

    @property
    def vertex_count(self) -> int:
        return int(self.vertices.shape[0])


def describe(obj) -> str:
    return f"{obj.type.title()} {obj.name!r}"


def check_mesh_object(obj, *, writable: bool) -> None:
    """A mesh object, in Object Mode, with faces; local data when it will be written to."""
    if obj is None:
        raise InputError("no active object; select a mesh")
    if obj.type != 'MESH':
        raise InputError(f"{describe(obj)} is not a mesh")
    if obj.mode != 'OBJECT':
        raise InputError(f"{obj.name!r} is in {obj.mode.replace('_', ' ').title()} Mode; switch to Object Mode first")
    if writable and not is_local(obj):
        raise InputError(f"{obj.name!r} uses linked library data, which cannot be changed; make it local first")
    if len(obj.data.polygons) == 0:
        raise InputError(f"{obj.name!r} has no faces")


def is_local(obj) -> bool:
    """True when the object and its mesh belong to this file and can be edited."""
    return all(
        data.library is None and getattr(data, "is_editable", True) for data in (obj, obj.data)
    )


def fingerprint(vertices: np.ndarray, triangles: np.ndarray) -> str:
    """A digest of the geometry: equal digests mean equal positions and triangles."""
    digest = hashlib.blake2b(digest_size=16)
    for array in (vertices, triangles):
        digest.update(str(array.shape).encode())
        digest.update(np.ascontiguousarray(array).tobytes())
    return digest.hexdigest()


def mesh_triangles(mesh) -> np.ndarray:
    """(m, 3) vertex indices of the mesh's loop triangles."""
    mesh.calc_loop_triangles()
    triangles = np.empty(len(mesh.loop_triangles) * 3, dtype=np.int32)
    mesh.loop_triangles.foreach_get("vertices", triangles)
    return triangles.reshape(-1, 3).astype(np.int64)


def mesh_positions(mesh) -> np.ndarray:
    """(n, 3) vertex positions in object space."""
    positions = np.empty(len(mesh.vertices) * 3, dtype=np.float32)
    mesh.vertices.foreach_get("co", positions)
    return positions.reshape(-1, 3).astype(np.float64)


def to_world(positions: np.ndarray, matrix_world) -> np.ndarray:
    """Apply the object's 4 × 4 world matrix to (n, 3) positions."""
    matrix = np.array(matrix_world, dtype=np.float64)
    return positions @ matrix[:3, :3].T + matrix[:3, 3]


def read_mesh(obj, depsgraph, use_evaluated: bool) -> MeshData:
    """World-space geometry of a mesh object, with or without its modifiers.

    The evaluated mesh is used only when the modifiers keep the vertex count,
    because vertex groups are stored per base vertex.
    """
    if use_evaluated:
        evaluated = obj.evaluated_get(depsgraph)
        mesh = evaluated.to_mesh()
        try:
            if len(mesh.vertices) != len(obj.data.vertices):
                raise InputError(
                    f"{obj.name!r} has {len(mesh.vertices)} vertices after modifiers but "
                    f"{len(obj.data.vertices)} in its mesh, so groups cannot be matched to vertices; "
                    "use the base mesh or apply the modifiers"
                )
            positions = mesh_positions(mesh)
            triangles = mesh_triangles(mesh)
            matrix = evaluated.matrix_world
        finally:
            evaluated.to_mesh_clear()
    else:
        positions = mesh_positions(obj.data)
        triangles = mesh_triangles(obj.data)
        matrix = obj.matrix_world
    if triangles.shape[0] == 0:
        raise InputError(f"{obj.name!r} has no faces")
    vertices = to_world(positions, matrix)
    return MeshData(obj.name, vertices, triangles, fingerprint(vertices, triangles), obj.as_pointer())


def read_groups(obj, names: list[str]) -> dict[str, np.ndarray]:
    """Weights of the named vertex groups, one value per vertex (0 where a vertex is not in the group)."""
    column = {obj.vertex_groups[name].index: j for j, name in enumerate(names)}
    weights = np.zeros((len(obj.data.vertices), len(names)))
    for vertex in obj.data.vertices:
        for element in vertex.groups:
            j = column.get(element.group)
            if j is not None:
                weights[vertex.index, j] = element.weight
    return {name: weights[:, j] for j, name in enumerate(names)}


def write_groups(obj, groups: dict[str, np.ndarray]) -> None:
    """Create or overwrite vertex groups; vertices with weight 0 are left out of the group.

    Vertices sharing a weight are added in one call (one call in all for hard
    and partition weights).
    """
    vertex_count = len(obj.data.vertices)
    for name, weights in groups.items():
        group = obj.vertex_groups.get(name)
        if group is None:
            group = obj.vertex_groups.new(name=name)
        else:
            group.remove(range(vertex_count))
        members = np.flatnonzero(weights > 0)
        values, which = np.unique(weights[members], return_inverse=True)
        order = np.argsort(which, kind="stable")
        bounds = np.searchsorted(which[order], np.arange(len(values) + 1))
        for j, value in enumerate(values):
            group.add(members[order[bounds[j]:bounds[j + 1]]].tolist(), float(value), 'REPLACE')


def write_color_attribute(obj, name: str, colors: np.ndarray) -> None:
    """A point-domain float color attribute from (n, 4) RGBA, made the active and render color."""
    existing = obj.data.attributes.get(name)
    if existing is not None:
        obj.data.attributes.remove(existing)
    attributes = obj.data.color_attributes
    attribute = attributes.new(name=name, type='FLOAT_COLOR', domain='POINT')
    if attribute is None:  # a name Blender refuses (checked before any write: options.check_outputs)
        raise InputError(f"Blender refused the color attribute name {name!r}")
    attribute.data.foreach_set("color", np.ascontiguousarray(colors, dtype=np.float32).reshape(-1))
    attributes.active_color = attribute
    attributes.render_color_index = attributes.active_color_index
    obj.data.update()
