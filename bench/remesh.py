"""Remeshed copies of a mesh with headless Blender, with ground truth.

``bpy`` is imported inside the functions, so importing this module does not
need Blender. Coordinates pass through unchanged (no axis conversion: voxel
remeshing and decimation do not depend on which axis is up).
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from .makehuman import closest_vertex_map


def _new_object(vertices: np.ndarray, faces: np.ndarray, name: str):
    """A Blender mesh object built from arrays and linked to the scene."""
    import bpy

    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(np.asarray(vertices, dtype=np.float64).tolist(), [], np.asarray(faces).tolist())
    mesh.validate()
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    return obj


def _triangles_of(mesh) -> tuple[np.ndarray, np.ndarray]:
    """Vertex positions and triangulated faces of a Blender mesh."""
    vertices = np.empty(3 * len(mesh.vertices))
    mesh.vertices.foreach_get("co", vertices)
    mesh.calc_loop_triangles()
    triangles = np.empty(3 * len(mesh.loop_triangles), dtype=np.int64)
    mesh.loop_triangles.foreach_get("vertices", triangles)
    return vertices.reshape(-1, 3), triangles.reshape(-1, 3)


def _add_modifier(obj, mode: str, voxel_size: float, ratio: float) -> None:
    """Add a voxel Remesh or a collapse Decimate modifier to ``obj``."""
    if mode == "voxel":
        modifier = obj.modifiers.new("remesh", "REMESH")
        modifier.mode = "VOXEL"
        modifier.voxel_size = voxel_size
        modifier.adaptivity = 0.0
    elif mode == "decimate":
        modifier = obj.modifiers.new("decimate", "DECIMATE")
        modifier.decimate_type = "COLLAPSE"
        modifier.ratio = ratio
    else:
        raise ValueError(f"mode must be 'voxel' or 'decimate', not {mode!r}")


def remesh(
    vertices: np.ndarray,
    faces: np.ndarray,
    mode: str = "voxel",
    voxel_size: float = 0.015,
    ratio: float = 0.5,
) -> tuple[np.ndarray, np.ndarray]:
    """Voxel-remesh (``voxel_size``, scene units) or decimate (``ratio``) a mesh.

    The modifier is evaluated through the dependency graph and the result
    triangulated; the temporary Blender object and meshes are removed.
    Returns ``(vertices (n, 3), triangles (m, 3))``.
    """
    import bpy

    obj = _new_object(vertices, faces, "ib_remesh_source")
    try:
        _add_modifier(obj, mode, voxel_size, ratio)
        evaluated = obj.evaluated_get(bpy.context.evaluated_depsgraph_get())
        result = _triangles_of(evaluated.to_mesh())
        evaluated.to_mesh_clear()
    finally:
        mesh = obj.data
        bpy.data.objects.remove(obj)
        bpy.data.meshes.remove(mesh)
    return result


def _component_labels(n_vertices: int, faces: np.ndarray) -> np.ndarray:
    """Connected-component label of every vertex of a triangle mesh."""
    rows = faces.ravel()
    cols = faces[:, [1, 2, 0]].ravel()
    graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n_vertices, n_vertices))
    return connected_components(graph, directed=False)[1]


def component_count(n_vertices: int, faces: np.ndarray) -> int:
    """Number of connected components of a triangle mesh (used vertices only)."""
    faces = np.asarray(faces)
    return len(np.unique(_component_labels(n_vertices, faces)[faces]))


def largest_component(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The connected component with most vertices, re-indexed in order."""
    faces = np.asarray(faces)
    labels = _component_labels(len(vertices), faces)
    keep = labels == np.argmax(np.bincount(labels[np.unique(faces)], minlength=labels.max() + 1))
    new_index = np.cumsum(keep) - 1
    kept_faces = faces[keep[faces[:, 0]]]
    return np.asarray(vertices)[keep], new_index[kept_faces]


def genus(n_vertices: int, faces: np.ndarray) -> int:
    """Genus of a closed connected triangle mesh, from its Euler characteristic."""
    faces = np.asarray(faces)
    edges = np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    n_edges = len(np.unique(edges, axis=0))
    return (2 - (n_vertices - n_edges + len(faces))) // 2


def remeshed_copy(
    vertices: np.ndarray,
    faces: np.ndarray,
    mode: str = "voxel",
    voxel_size: float = 0.015,
    ratio: float = 0.5,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A remeshed copy (see :func:`remesh`) and its ground truth to the source.

    Voxel remeshing leaves a few tiny islands (8-16 vertices at fingertips
    thinner than a voxel); only the largest component is kept.
    ``p2p[i]`` is the source vertex for new vertex ``i``: the nearest corner
    of the source triangle holding the closest surface point.
    Returns ``(vertices, triangles, p2p)``.
    """
    new_vertices, new_faces = largest_component(*remesh(vertices, faces, mode, voxel_size, ratio))
    p2p, _ = closest_vertex_map(new_vertices, vertices, faces)
    return new_vertices, new_faces, p2p
