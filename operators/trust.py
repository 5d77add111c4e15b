"""The map-trust preview: a temporary color attribute, and selecting the vertices where the map is not trusted.

A transfer writes, per target vertex, the trust ``w ∈ [0, 1]`` in the point
map (``ib_addon.output_rules.map_trust``) as the color attribute
:data:`TRUST_ATTRIBUTE`: green where ``w = 1``, red where ``w = 0``. It
does not become the mesh's active color; Show Map Trust shows it, Clear Map
Trust removes it and gives the mesh its own active color back, and Select
Untrusted Vertices selects the red ones in Edit Mode, so that landmarks or a
manual fix go where they are needed.
"""

from __future__ import annotations

import numpy as np

import bpy
from bpy.props import FloatProperty

from ..ib_addon import InputError
from .bridge import is_local, restore_colors, show_in_viewports
from .jobs import record_report

TRUST_ATTRIBUTE = "IB Map Trust"

#: Object custom property: the active color attribute before Show Map Trust.
PREVIOUS_COLOR_PROPERTY = "ib_color_before_trust"


def trust_colors(trust: np.ndarray) -> np.ndarray:
    """(n, 4) linear RGBA ``(1 - w, w, 0, 1)`` for the trust ``w`` of each vertex."""
    w = np.clip(np.asarray(trust, dtype=np.float64), 0.0, 1.0)
    return np.stack([1.0 - w, w, np.zeros_like(w), np.ones_like(w)], axis=1)


def read_trust(obj) -> np.ndarray:
    """The trust per vertex from the attribute (its green channel); InputError when the mesh has none."""
    if obj is None or obj.type != 'MESH':
        raise InputError("make a mesh the active object")
    attribute = obj.data.color_attributes.get(TRUST_ATTRIBUTE)
    if attribute is None or attribute.domain != 'POINT':
        raise InputError(f"{obj.name!r} has no map trust yet: transfer groups onto it with Trust Preview on")
    colors = np.empty(len(attribute.data) * 4, dtype=np.float32)
    attribute.data.foreach_get("color", colors)
    return colors.reshape(-1, 4)[:, 1].astype(np.float64)


class TrustOperator:
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        obj = context.active_object
        if obj is None or obj.type != 'MESH' or obj.data.color_attributes.get(TRUST_ATTRIBUTE) is None:
            cls.poll_message_set("The active mesh has no map trust: transfer groups onto it first")
            return False
        return True

    def fail(self, context, message: str):
        self.report({'ERROR'}, message)
        record_report(context, self.bl_idname, "CANCELLED", [message], {})
        return {'CANCELLED'}

    def done(self, context, message: str, details: dict):
        self.report({'INFO'}, message)
        record_report(context, self.bl_idname, "FINISHED", [message], details)
        return {'FINISHED'}


class OBJECT_OT_ib_select_untrusted(TrustOperator, bpy.types.Operator):
    """Select the vertices of the active mesh where the last transfer's vertex match is not trusted, in Edit Mode"""

    bl_idname = "object.ib_select_untrusted"
    bl_label = "Select Untrusted Vertices"

    threshold: FloatProperty(
        name="Below", description="Select the vertices whose trust is below this (0: not trusted at all, 1: fully)",
        default=0.5, min=0.0, max=1.0, subtype='FACTOR',
    )

    def execute(self, context):
        obj = context.active_object
        try:
            if obj is not None and obj.type == 'MESH' and not is_local(obj):
                raise InputError(f"{obj.name!r} uses linked library data, which cannot be changed; make it local first")
            if obj.mode == 'EDIT':
                bpy.ops.object.mode_set(mode='OBJECT')
            trust = read_trust(obj)
        except InputError as error:
            return self.fail(context, str(error))
        chosen = trust < self.threshold
        mesh = obj.data
        mesh.vertices.foreach_set("select", chosen)
        edge_flags = np.zeros(len(mesh.edges) * 2, dtype=np.int32)
        mesh.edges.foreach_get("vertices", edge_flags)
        mesh.edges.foreach_set("select", chosen[edge_flags.reshape(-1, 2)].all(axis=1))
        if len(mesh.polygons):
            loop_vertices = np.empty(len(mesh.loops), dtype=np.int32)
            mesh.loops.foreach_get("vertex_index", loop_vertices)
            starts = np.empty(len(mesh.polygons), dtype=np.int32)
            mesh.polygons.foreach_get("loop_start", starts)
            order = np.argsort(starts)  # reduceat needs rising starts
            inside = np.minimum.reduceat(chosen[loop_vertices].astype(np.int8), starts[order])
            face_select = np.zeros(len(starts), dtype=bool)
            face_select[order] = inside.astype(bool)
            mesh.polygons.foreach_set("select", face_select)
        mesh.update()
        bpy.ops.object.mode_set(mode='EDIT')
        context.tool_settings.mesh_select_mode = (True, False, False)
        count = int(chosen.sum())
        return self.done(
            context,
            f"{count} of {len(chosen)} vertices of {obj.name!r} have a trust below {self.threshold:.2f}",
            {"object": obj.name, "selected": count, "vertices": len(chosen)},
        )


class OBJECT_OT_ib_show_trust(TrustOperator, bpy.types.Operator):
    """Show the map trust of the last transfer on the active mesh: green trusted, red not"""

    bl_idname = "object.ib_show_trust"
    bl_label = "Show Map Trust"

    def execute(self, context):
        obj = context.active_object
        attributes = obj.data.color_attributes
        active = attributes.active_color_name if attributes.active_color is not None else ""
        if active != TRUST_ATTRIBUTE:
            obj[PREVIOUS_COLOR_PROPERTY] = active
        attributes.active_color = attributes[TRUST_ATTRIBUTE]
        show_in_viewports(context.screen)
        obj.data.update()
        return self.done(context, f"Showing the map trust of {obj.name!r}", {"object": obj.name})


class OBJECT_OT_ib_clear_trust(TrustOperator, bpy.types.Operator):
    """Remove the map-trust color attribute of the active mesh; its own active color is shown again"""

    bl_idname = "object.ib_clear_trust"
    bl_label = "Clear Map Trust"

    def execute(self, context):
        obj = context.active_object
        if not is_local(obj):
            return self.fail(context, f"{obj.name!r} uses linked library data, which cannot be changed")
        previous = obj.get(PREVIOUS_COLOR_PROPERTY, "") or None
        obj.data.attributes.remove(obj.data.attributes[TRUST_ATTRIBUTE])
        restore_colors(obj, previous, None)
        if PREVIOUS_COLOR_PROPERTY in obj:
            del obj[PREVIOUS_COLOR_PROPERTY]
        obj.data.update()
        return self.done(context, f"Removed the map trust of {obj.name!r}", {"object": obj.name})


classes = (OBJECT_OT_ib_select_untrusted, OBJECT_OT_ib_show_trust, OBJECT_OT_ib_clear_trust)
register, unregister = bpy.utils.register_classes_factory(classes)
