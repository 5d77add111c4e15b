"""``object.ib_mark_landmark``: the active mesh's selected vertex becomes a landmark group.

A landmark is a vertex group named with the landmark prefix that holds one
vertex (``ib_addon.landmarks.landmarks_from_groups`` reads its strongest
vertex); the same name on the source and on a target pairs the two
vertices. This operator writes such a group from the vertex selected in
Edit Mode (or selected before leaving it), so an artist marks the head top,
the hands and the feet on both meshes without making groups by hand.
"""

from __future__ import annotations

import numpy as np

import bpy
from bpy.props import StringProperty

from ..ib_addon import InputError
from .bridge import is_local, read_groups
from .jobs import record_report
from .groups import MAX_NAME_BYTES


def landmark_group_name(name: str, prefix: str) -> str:
    """``prefix_name`` (the name as it stands when it already starts with the prefix), checked."""
    if not prefix:
        raise InputError("the landmark prefix is empty; set one in the Map panel")
    name = name.strip()
    if not name:
        raise InputError("give the landmark a name (for example head, hand_l, foot_r)")
    full = name if name.startswith(prefix) else f"{prefix}_{name}"
    if len(full.encode()) > MAX_NAME_BYTES:
        raise InputError(f"the group name {full!r} is longer than Blender allows ({MAX_NAME_BYTES} bytes)")
    return full


def selected_vertices(obj) -> np.ndarray:
    """Indices of the mesh's selected vertices (Edit Mode's selection when the object is in it)."""
    if obj.mode == 'EDIT':
        obj.update_from_editmode()
    mesh = obj.data
    flags = np.zeros(len(mesh.vertices), dtype=bool)
    mesh.vertices.foreach_get("select", flags)
    return np.flatnonzero(flags)


def check_landmark(obj, name: str, prefix: str) -> int:
    """The vertex to mark on ``obj`` as landmark ``name``; raises InputError for anything that would go wrong."""
    if obj is None or obj.type != 'MESH':
        raise InputError("the active object is not a mesh; select a mesh and one of its vertices")
    if obj.mode not in {'OBJECT', 'EDIT'}:
        raise InputError(f"{obj.name!r} is in {obj.mode.replace('_', ' ').title()} Mode; use Edit Mode or Object Mode")
    if not is_local(obj):
        raise InputError(f"{obj.name!r} uses linked library data, which cannot be changed; make it local first")
    chosen = selected_vertices(obj)
    if chosen.size != 1:
        raise InputError(
            f"select exactly one vertex of {obj.name!r} for the landmark ({chosen.size} are selected)"
        )
    vertex = int(chosen[0])
    existing = obj.vertex_groups.get(name)
    if existing is not None and existing.lock_weight:
        raise InputError(f"the vertex group {name!r} of {obj.name!r} is locked; unlock it to mark the landmark again")
    # other landmark groups this vertex belongs to: does one of them mark it (its strongest vertex)?
    names = [obj.vertex_groups[e.group].name for e in obj.data.vertices[vertex].groups if e.weight > 0]
    names = [n for n in names if n != name and n.startswith(prefix)]
    for other, weights in read_groups(obj, names).items() if names else ():
        if int(np.argmax(weights)) == vertex:
            raise InputError(f"vertex {vertex} of {obj.name!r} is already landmark {other!r}; give each landmark its own vertex")
    return vertex


def write_landmark(obj, name: str, vertex: int) -> None:
    """The group ``name`` holds ``vertex`` alone, at weight 1 (Object Mode for the write, the mode restored)."""
    mode = obj.mode
    if mode == 'EDIT':
        bpy.ops.object.mode_set(mode='OBJECT')
    try:
        group = obj.vertex_groups.get(name) or obj.vertex_groups.new(name=name)
        group.remove(range(len(obj.data.vertices)))
        group.add([vertex], 1.0, 'REPLACE')
    finally:
        if mode == 'EDIT':
            bpy.ops.object.mode_set(mode='EDIT')


class OBJECT_OT_ib_mark_landmark(bpy.types.Operator):
    """Make the selected vertex of the active mesh a landmark: a one-vertex group named with the landmark prefix.
    Mark the same name on the other mesh to pair the two vertices"""

    bl_idname = "object.ib_mark_landmark"
    bl_label = "Mark Landmark"
    bl_options = {'REGISTER', 'UNDO'}

    landmark_name: StringProperty(
        name="Name",
        description="The landmark's name (the group is named prefix_name); empty: the name in the Map panel",
        default="",
    )

    @classmethod
    def poll(cls, context):
        obj = context.active_object
        if obj is None or obj.type != 'MESH':
            cls.poll_message_set("Make a mesh active and select one of its vertices")
            return False
        return True

    def execute(self, context):
        props = context.scene.ib_settings
        obj = context.active_object
        try:
            name = landmark_group_name(self.landmark_name or props.landmark_name, props.landmark_prefix)
            vertex = check_landmark(obj, name, props.landmark_prefix)
            write_landmark(obj, name, vertex)
        except InputError as error:
            self.report({'ERROR'}, str(error))
            record_report(context, self.bl_idname, "CANCELLED", [str(error)], {})
            return {'CANCELLED'}
        others = [o.name for o in context.selected_objects if o is not obj and o.type == 'MESH' and o.vertex_groups.get(name)]
        line = f"Landmark {name!r} marks vertex {vertex} of {obj.name!r}" + (
            f" (also marked on {', '.join(map(repr, others))})" if others else "; mark the same name on the other mesh"
        )
        self.report({'INFO'}, line)
        record_report(context, self.bl_idname, "FINISHED", [line], {"object": obj.name, "group": name, "vertex": vertex, "also_on": others})
        return {'FINISHED'}


classes = (OBJECT_OT_ib_mark_landmark,)
register, unregister = bpy.utils.register_classes_factory(classes)
