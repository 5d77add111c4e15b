"""Test scenes built with bpy: spheres with groups, a bent copy, the bundled human and a posed copy."""

from __future__ import annotations

import hashlib
import sys
from pathlib import Path

import bpy
import numpy as np

REPO = Path(__file__).resolve().parents[2]
if str(REPO) not in sys.path:
    sys.path.append(str(REPO))  # the checkout's bench/, for the human test data


def clear_scene() -> None:
    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj)
    for mesh in list(bpy.data.meshes):
        bpy.data.meshes.remove(mesh)


def mesh_object(name: str, vertices: np.ndarray, faces, location=(0.0, 0.0, 0.0)):
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata([tuple(map(float, v)) for v in vertices], [], [tuple(map(int, f)) for f in faces])
    mesh.update()
    obj = bpy.data.objects.new(name, mesh)
    obj.location = location
    bpy.context.scene.collection.objects.link(obj)
    return obj


def positions(obj) -> np.ndarray:
    values = np.empty(len(obj.data.vertices) * 3, dtype=np.float32)
    obj.data.vertices.foreach_get("co", values)
    return values.reshape(-1, 3).astype(np.float64)


def set_positions(obj, values: np.ndarray) -> None:
    obj.data.vertices.foreach_set("co", np.ascontiguousarray(values, dtype=np.float32).reshape(-1))
    obj.data.update()


def add_group(obj, name: str, weights: np.ndarray) -> None:
    group = obj.vertex_groups.new(name=name)
    for index in np.flatnonzero(weights > 0):
        group.add([int(index)], float(weights[index]), 'REPLACE')


def group_weights(obj, name: str) -> np.ndarray:
    group = obj.vertex_groups[name]
    out = np.zeros(len(obj.data.vertices))
    for vertex in obj.data.vertices:
        for element in vertex.groups:
            if element.group == group.index:
                out[vertex.index] = element.weight
    return out


def sphere_groups(co: np.ndarray) -> dict[str, np.ndarray]:
    """Three caps and a soft band on the unit sphere, and two one-vertex landmarks."""
    north = np.zeros(len(co))
    north[np.argmax(co[:, 2])] = 1.0
    south = np.zeros(len(co))
    south[np.argmin(co[:, 2])] = 1.0
    return {
        "top": (co[:, 2] > 0.4).astype(float),
        "bottom": (co[:, 2] < -0.4).astype(float),
        "side": (co[:, 0] > 0.5).astype(float),
        "band": np.exp(-(co[:, 2] ** 2) / 0.05),
        "landmark_north": north,
        "landmark_south": south,
    }


def bend(co: np.ndarray) -> np.ndarray:
    """A smooth, non-rigid deformation (twist about z, stretch along z): same topology."""
    angle = 0.6 * co[:, 2]
    c, s = np.cos(angle), np.sin(angle)
    x = c * co[:, 0] - s * co[:, 1]
    y = s * co[:, 0] + c * co[:, 1]
    return np.stack([x * (1.0 + 0.2 * co[:, 2]), y, 1.3 * co[:, 2]], axis=1)


def sphere_scene(subdivisions: int = 4):
    """``Source`` (groups + landmarks), ``Target`` and ``Target2`` (bent copies without groups)."""
    clear_scene()
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=subdivisions, radius=1.0)
    source = bpy.context.active_object
    source.name = source.data.name = "Source"
    co = positions(source)
    for name, weights in sphere_groups(co).items():
        add_group(source, name, weights)
    faces = [tuple(p.vertices) for p in source.data.polygons]
    target = mesh_object("Target", bend(co), faces, location=(3.0, 0.0, 0.0))
    target2 = mesh_object("Target2", bend(bend(co)) * 0.5, faces, location=(6.0, 0.0, 0.0))
    for name in ("landmark_north", "landmark_south"):
        weights = sphere_groups(co)[name]
        add_group(target, name, weights)
        add_group(target2, name, weights)
    return source, target, target2


def icosphere(subdivisions: int) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and triangles of Blender's unit icosphere (the object is removed again)."""
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=subdivisions, radius=1.0)
    obj = bpy.context.active_object
    co, faces = positions(obj), np.array([tuple(p.vertices) for p in obj.data.polygons])
    mesh = obj.data
    bpy.data.objects.remove(obj)
    bpy.data.meshes.remove(mesh)
    return co, faces


def sphere_with_beads(count: int):
    """A unit icosphere (642 vertices, first) and ``count`` beads beside it (42 vertices each, far below 1 % of the area)."""
    clear_scene()
    body = icosphere(4)
    bead = icosphere(2)
    vertices = [body[0]] + [bead[0] * 0.05 + (1.2 + 0.15 * i, 0.0, 0.0) for i in range(count)]
    faces, offset = [body[1]], len(body[0])
    for i in range(count):
        faces.append(bead[1] + offset)
        offset += len(bead[0])
    return np.concatenate(vertices), np.concatenate(faces).tolist(), len(body[0])


def linked_copy(obj, library_path: str):
    """A copy of ``obj``'s mesh written to a library file and linked back into the scene (linked data)."""
    library = mesh_object("Library", positions(obj), [tuple(p.vertices) for p in obj.data.polygons])
    bpy.data.libraries.write(library_path, {library})
    bpy.data.objects.remove(library)
    with bpy.data.libraries.load(library_path, link=True) as (_, data_to):
        data_to.objects = ["Library"]
    linked = data_to.objects[0]
    bpy.context.scene.collection.objects.link(linked)
    return linked


def select(active, *others) -> None:
    bpy.context.view_layer.update()
    for obj in bpy.context.scene.objects:
        obj.select_set(False)
    for obj in (active, *others):
        obj.select_set(True)
    bpy.context.view_layer.objects.active = active


def human_scene(pose: str = "arms_down", reindex: bool = False):
    """``Human`` (the bundled MakeHuman body with its body-part groups and landmark groups)
    and ``Posed``, a copy posed by linear blend skinning; Blender's Z-up frame.

    With ``reindex`` the posed copy's vertices come in a random order (vertex i of ``Posed`` is vertex
    ``order[i]`` of ``Human``), so no map can be read from the vertex order. Returns the objects, the part
    names, the labels of ``Posed``'s vertices and ``order``.
    """
    from bench import makehuman
    from bench.render import y_up_to_z_up

    clear_scene()
    body = makehuman.load_body()
    names, labels, indicator = makehuman.body_part_segments(body)
    posed_vertices = makehuman.pose_body(body, makehuman.POSES[pose])
    count = len(body.vertices)
    order = np.random.default_rng(0).permutation(count) if reindex else np.arange(count)
    human = mesh_object("Human", y_up_to_z_up(body.vertices), body.faces)
    posed = mesh_object("Posed", y_up_to_z_up(posed_vertices)[order], np.argsort(order)[body.faces], location=(1.2, 0.0, 0.0))
    for j, name in enumerate(names):
        add_group(human, name, indicator[:, j])
    for name, vertex in makehuman.landmarks(body).items():
        marker = np.zeros(count)
        marker[vertex] = 1.0
        add_group(human, "landmark_" + name, marker)
        add_group(posed, "landmark_" + name, marker[order])
    return human, posed, names, labels[order], order


def weights_digest(obj) -> str:
    rows = sorted((v.index, g.group, round(g.weight, 6)) for v in obj.data.vertices for g in v.groups)
    return hashlib.sha1(repr(rows).encode()).hexdigest()


#: How each attribute type's values are read: the field, values per element, and the array type foreach_get takes.
ATTRIBUTE_FIELDS = {
    'FLOAT': ("value", 1, np.float32), 'INT': ("value", 1, np.int32), 'INT8': ("value", 1, np.int32),
    'BOOLEAN': ("value", 1, bool), 'FLOAT2': ("vector", 2, np.float32), 'FLOAT_VECTOR': ("vector", 3, np.float32),
    'FLOAT_COLOR': ("color", 4, np.float32), 'BYTE_COLOR': ("color", 4, np.float32),
}


def attribute_digest(attribute) -> str:
    """SHA-1 of an attribute's domain, type and values (types without a reader here: of their size alone)."""
    digest = hashlib.sha1(f"{attribute.domain};{attribute.data_type};{len(attribute.data)}".encode())
    if attribute.data_type in ATTRIBUTE_FIELDS and len(attribute.data):
        field, width, dtype = ATTRIBUTE_FIELDS[attribute.data_type]
        values = np.empty(len(attribute.data) * width, dtype=dtype)
        attribute.data.foreach_get(field, values)
        digest.update(values.tobytes())
    return digest.hexdigest()


def snapshot() -> dict:
    """Objects, their vertex groups (names, locks and weights), vertex positions, every attribute's values and the
    active and render colors: what a failed or cancelled operator must leave as it was."""
    objects = {}
    for obj in bpy.data.objects:
        entry = {"type": obj.type, "mode": obj.mode, "name": obj.name}
        if obj.type == 'MESH':
            mesh = obj.data
            entry.update(
                groups=[(g.name, g.lock_weight) for g in obj.vertex_groups],
                weights=weights_digest(obj),
                positions=hashlib.sha1(positions(obj).tobytes()).hexdigest(),
                attributes={a.name: attribute_digest(a) for a in mesh.attributes if not a.name.startswith(".")},
                active_color=mesh.color_attributes.active_color_name,
                render_color=mesh.color_attributes.render_color_index,
                vertices=len(mesh.vertices),
            )
        objects[obj.name] = entry
    return {"objects": objects, "meshes": len(bpy.data.meshes)}
