"""Pictures of meshes colored per vertex, rendered headless with Blender's Workbench.

Benchmark and demo only: imports ``bpy`` inside the functions.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np


def y_up_to_z_up(vertices: np.ndarray) -> np.ndarray:
    """(x, y, z) in a Y-up frame to Blender's Z-up frame: (x, -z, y)."""
    v = np.asarray(vertices, dtype=np.float64)
    return np.stack([v[:, 0], -v[:, 2], v[:, 1]], axis=1)


def mesh_object(name: str, vertices: np.ndarray, faces: np.ndarray, colors: np.ndarray | None = None):
    """A new Blender mesh object from arrays (Blender's Z-up frame), with an optional
    point-domain color attribute ``colors`` (n × 3 or n × 4, linear RGB) made active."""
    import bpy

    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(np.asarray(vertices, dtype=float).tolist(), [], np.asarray(faces, dtype=int).tolist())
    mesh.update()
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    if colors is not None:
        rgba = np.ones((len(vertices), 4), dtype=np.float32)
        rgba[:, : np.asarray(colors).shape[1]] = np.asarray(colors)[:, :4]
        attribute = mesh.color_attributes.new("segments", "FLOAT_COLOR", "POINT")
        attribute.data.foreach_set("color", rgba.ravel())
        mesh.color_attributes.active_color = attribute
    return obj


def render_row(meshes: list[tuple[np.ndarray, np.ndarray, np.ndarray]], path, spacing: float = 1.2, resolution=(1600, 900)) -> Path:
    """Render meshes (vertices Z-up, faces, per-vertex RGB) side by side to a PNG, front view."""
    import bpy

    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    offset, top = 0.0, 0.0
    for index, (vertices, faces, colors) in enumerate(meshes):
        v = np.asarray(vertices, dtype=float)
        v = v - [v[:, 0].min(), 0.0, v[:, 2].min()]
        mesh_object(f"mesh{index}", v + [offset, 0.0, 0.0], faces, colors)
        offset += np.ptp(v[:, 0]) + spacing * 0.25
        top = max(top, v[:, 2].max())
    width = offset - spacing * 0.25
    aspect = resolution[0] / resolution[1]
    camera_data = bpy.data.cameras.new("camera")
    camera_data.type = "ORTHO"
    camera_data.ortho_scale = 1.08 * max(width, top * aspect)
    camera = bpy.data.objects.new("camera", camera_data)
    scene.collection.objects.link(camera)
    camera.location = (width / 2.0, -10.0, top / 2.0)
    camera.rotation_euler = (np.pi / 2.0, 0.0, 0.0)
    scene.camera = camera
    scene.render.engine = "BLENDER_WORKBENCH"
    scene.display.shading.light = "STUDIO"
    scene.display.shading.color_type = "VERTEX"
    scene.render.resolution_x, scene.render.resolution_y = resolution
    scene.render.film_transparent = False
    scene.render.image_settings.file_format = "PNG"
    scene.render.filepath = str(Path(path).resolve())
    bpy.ops.render.render(write_still=True)
    return Path(path)
