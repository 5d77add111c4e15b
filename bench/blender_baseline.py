"""Blender's own Data Transfer, the spatial baseline we compare against.

Vertex group weights are copied from the source to the target by the
Data Transfer modifier with the mapping "Nearest Face Interpolated"
(``POLYINTERP_NEAREST``): each target vertex takes the weights interpolated
at the nearest point of the nearest source face, in space, as the meshes
are placed. Benchmark and demo only: imports ``bpy`` inside the function.
"""

from __future__ import annotations

import numpy as np

from .render import mesh_object


def write_vertex_groups(obj, groups: dict[str, np.ndarray]) -> None:
    """Add one vertex group per entry, each vertex with its weight (zeros left out)."""
    for name, weights in groups.items():
        group = obj.vertex_groups.new(name=name)
        weights = np.asarray(weights, dtype=np.float64)
        for value in np.unique(weights[weights > 0]):
            group.add(np.flatnonzero(weights == value).tolist(), float(value), "REPLACE")


def read_vertex_groups(mesh, obj, names: list[str]) -> np.ndarray:
    """(n, G) weights of the named vertex groups of an evaluated mesh."""
    column = {obj.vertex_groups[name].index: j for j, name in enumerate(names)}
    out = np.zeros((len(mesh.vertices), len(names)))
    for vertex in mesh.vertices:
        for element in vertex.groups:
            j = column.get(element.group)
            if j is not None:
                out[vertex.index, j] = element.weight
    return out


def data_transfer(
    source_vertices: np.ndarray,
    source_faces: np.ndarray,
    groups: dict[str, np.ndarray],
    target_vertices: np.ndarray,
    target_faces: np.ndarray,
    mapping: str = "POLYINTERP_NEAREST",
) -> np.ndarray:
    """Target weights (n_target × G) from Blender's Data Transfer modifier."""
    import bpy

    bpy.ops.wm.read_factory_settings(use_empty=True)
    source = mesh_object("dt_source", source_vertices, source_faces)
    write_vertex_groups(source, groups)
    target = mesh_object("dt_target", target_vertices, target_faces)
    for name in groups:
        target.vertex_groups.new(name=name)
    modifier = target.modifiers.new("transfer", "DATA_TRANSFER")
    modifier.object = source
    modifier.use_vert_data = True
    modifier.data_types_verts = {"VGROUP_WEIGHTS"}
    modifier.vert_mapping = mapping
    modifier.layers_vgroup_select_src = "ALL"
    modifier.layers_vgroup_select_dst = "NAME"
    depsgraph = bpy.context.evaluated_depsgraph_get()
    evaluated = target.evaluated_get(depsgraph)
    mesh = evaluated.to_mesh()
    try:
        return read_vertex_groups(mesh, target, list(groups))
    finally:
        evaluated.to_mesh_clear()
