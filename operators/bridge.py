"""Blender data ⇄ numpy arrays: mesh geometry, vertex groups, color attributes.

Reading never changes the scene; writing happens only at the end of an
operator, after every check has passed.
"""

from __future__ import annotations

import hashlib
import json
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


def check_mesh_object(obj, *, writable: bool, modes: frozenset = frozenset({'OBJECT'})) -> None:
    """A mesh object, in one of ``modes`` (Object Mode), with faces; local data when it will be written to."""
    if obj is None:
        raise InputError("no active object; select a mesh")
    if obj.type != 'MESH':
        raise InputError(f"{describe(obj)} is not a mesh")
    if obj.mode not in modes:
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


#: Object custom property: JSON list of the color attributes this add-on wrote on the object.
COLORS_PROPERTY = "ib_color_attributes"


def write_color_attribute(obj, name: str, colors: np.ndarray, show: bool = True) -> None:
    """A point-domain float color attribute from (n, 4) RGBA, recorded as this add-on's.

    With ``show`` it becomes the active and render color; without, the
    mesh's own active and render colors stay what they were (a mesh that
    had none gets Blender's default, its only color attribute).
    """
    attributes = obj.data.color_attributes
    active = attributes.active_color_name if attributes.active_color is not None else None
    render = attributes[attributes.render_color_index].name if 0 <= attributes.render_color_index < len(attributes) else None
    existing = obj.data.attributes.get(name)
    if existing is not None:
        obj.data.attributes.remove(existing)
    attribute = attributes.new(name=name, type='FLOAT_COLOR', domain='POINT')
    if attribute is None:  # a name Blender refuses (checked before any write: options.check_outputs)
        raise InputError(f"Blender refused the color attribute name {name!r}")
    attribute.data.foreach_set("color", np.ascontiguousarray(colors, dtype=np.float32).reshape(-1))
    if show:
        attributes.active_color = attribute
        attributes.render_color_index = attributes.active_color_index
    else:
        restore_colors(obj, active if active != name else None, render if render != name else None)
    record_color(obj, name)
    obj.data.update()


def restore_colors(obj, active: str | None, render: str | None) -> None:
    """Make the named color attributes the active and the render color again (a missing name changes nothing)."""
    attributes = obj.data.color_attributes
    if active is not None and attributes.get(active) is not None:
        attributes.active_color = attributes[active]
    if render is not None and attributes.get(render) is not None:
        attributes.render_color_index = list(attributes.keys()).index(render)


def recorded_colors(obj) -> list[str]:
    """The color attributes this add-on wrote on ``obj`` (a rerun replaces them without Replace Existing)."""
    try:
        data = json.loads(obj.get(COLORS_PROPERTY, "[]"))
    except (TypeError, ValueError):
        return []
    return [name for name in data if isinstance(name, str)] if isinstance(data, list) else []


def record_color(obj, name: str) -> None:
    names = recorded_colors(obj)
    if name not in names:
        obj[COLORS_PROPERTY] = json.dumps(names + [name])


def show_in_viewports(screen) -> int:
    """Solid-mode 3D Viewports of ``screen`` show the active color attribute; returns how many were switched."""
    count = 0
    for area in getattr(screen, "areas", ()):
        if area.type != 'VIEW_3D':
            continue
        for space in area.spaces:
            if space.type == 'VIEW_3D' and space.shading.type == 'SOLID':
                space.shading.color_type = 'VERTEX'
                count += 1
    return count
