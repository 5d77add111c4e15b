"""Editing the spreads (τ) list and the chosen-groups list of ``scene.ib_settings``."""

import bpy

from ..ib_addon.settings import DEFAULT_TAUS


def fill_default_taus(props) -> None:
    props.taus.clear()
    for tau in DEFAULT_TAUS:
        props.taus.add().value = tau


class SCENE_OT_ib_tau_add(bpy.types.Operator):
    """Add a spread (an empty list first takes the values 0.001, 0.005 and 0.01)"""

    bl_idname = "scene.ib_tau_add"
    bl_label = "Add Spread"
    bl_options = {'REGISTER', 'UNDO'}

    def execute(self, context):
        props = context.scene.ib_settings
        if not props.taus:
            fill_default_taus(props)
        else:
            props.taus.add().value = props.taus[-1].value * 2.0
        props.taus_index = len(props.taus) - 1
        return {'FINISHED'}


class SCENE_OT_ib_tau_remove(bpy.types.Operator):
    """Remove the selected spread"""

    bl_idname = "scene.ib_tau_remove"
    bl_label = "Remove Spread"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        return len(context.scene.ib_settings.taus) > 0

    def execute(self, context):
        props = context.scene.ib_settings
        props.taus.remove(min(props.taus_index, len(props.taus) - 1))
        props.taus_index = max(0, min(props.taus_index, len(props.taus) - 1))
        return {'FINISHED'}


class SCENE_OT_ib_taus_reset(bpy.types.Operator):
    """Set the spreads to 0.001, 0.005 and 0.01"""

    bl_idname = "scene.ib_taus_reset"
    bl_label = "Reset Spreads"
    bl_options = {'REGISTER', 'UNDO'}

    def execute(self, context):
        fill_default_taus(context.scene.ib_settings)
        return {'FINISHED'}


class SCENE_OT_ib_group_list_load(bpy.types.Operator):
    """Fill the chosen list with the active mesh's vertex groups (ticks are kept for names already listed)"""

    bl_idname = "scene.ib_group_list_load"
    bl_label = "Load Groups from Active"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        obj = context.active_object
        return obj is not None and obj.type == 'MESH'

    def execute(self, context):
        props = context.scene.ib_settings
        ticked = {item.name: item.use for item in props.group_list}
        props.group_list.clear()
        for group in context.active_object.vertex_groups:
            item = props.group_list.add()
            item.name = group.name
            item.use = ticked.get(group.name, True)
        return {'FINISHED'}


classes = (SCENE_OT_ib_tau_add, SCENE_OT_ib_tau_remove, SCENE_OT_ib_taus_reset, SCENE_OT_ib_group_list_load)
register, unregister = bpy.utils.register_classes_factory(classes)
