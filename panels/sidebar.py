"""The "Indicator Basis" tab in the 3D Viewport sidebar (N panel).

Two levels: the main panel holds what an artist chooses (source, targets,
groups, preset, mapping, landmarks) and the Last Transfer figures; the
method's own parameters are in Basis, and everything else in Advanced,
both closed at first.
"""

import json

import bpy

from .presets import selection_summary
from .drawing import (
    draw_advanced, draw_basis, draw_essentials, draw_groups, draw_map_details, draw_output, draw_skin, split,
)


def settings_layout(layout, context):
    """A panel's layout with properties split into label and value, and the settings."""
    return split(layout), context.scene.ib_settings


class IBPanel:
    bl_space_type = 'VIEW_3D'
    bl_region_type = 'UI'
    bl_category = "Indicator Basis"


class IB_UL_taus(bpy.types.UIList):
    """The spreads, each editable in place."""

    def draw_item(self, context, layout, data, item, icon, active_data, active_propname, index):
        layout.prop(item, "value", text=f"Spread {index + 1}", emboss=False)


class IB_UL_groups(bpy.types.UIList):
    """Chosen groups: a tick and a name."""

    def draw_item(self, context, layout, data, item, icon, active_data, active_propname, index):
        row = layout.row(align=True)
        row.prop(item, "use", text="")
        row.label(text=item.name, icon='GROUP_VERTEX')


def who_is_who(context, props) -> tuple[str, list[str]]:
    """The source and target names a transfer would use now (for the panel's labels)."""
    active = context.active_object
    source = props.source_object
    if source is None and active is not None and active.mode == 'WEIGHT_PAINT':
        others = [o for o in context.selected_objects if o != active and o.type == 'MESH']
        source = others[0] if len(others) == 1 else None
    elif source is None:
        source = active
    if active is not None and active.mode == 'WEIGHT_PAINT' and active != source:
        return (source.name if source else ""), [active.name]
    targets = {o.name for o in context.selected_objects if o != source}
    if props.collection is not None:
        targets |= {o.name for o in props.collection.all_objects if o.type == 'MESH' and o != source}
    return (source.name if source else ""), sorted(targets)


class VIEW3D_PT_ib_main(IBPanel, bpy.types.Panel):
    bl_label = "Indicator Basis"

    def draw(self, context):
        layout, props = settings_layout(self.layout, context)
        layout.prop(props, "source_object")
        layout.prop(props, "collection")
        source, targets = who_is_who(context, props)
        col = layout.column(align=True)
        if source:
            col.label(text=f"From {source}", icon='OBJECT_DATA')
            shown = ", ".join(targets[:4]) + (f" and {len(targets) - 4} more" if len(targets) > 4 else "")
            col.label(text=f"To {shown}" if targets else "To: select the target meshes", icon='FORWARD')
        else:
            col.label(text="Select the target(s), then the source", icon='INFO')
        draw_essentials(layout, props)
        if props.preset == 'FROM_SELECTION':
            layout.label(text=selection_summary(bpy.data.objects.get(source) if source else None), icon='INFO')
        if props.use_landmarks and props.landmark_prefix:
            obj = context.active_object
            if obj is not None and obj.type == 'MESH':
                names = [g.name for g in obj.vertex_groups if g.name.startswith(props.landmark_prefix)]
                row = layout.row(align=True)
                row.label(text=f"{obj.name}: {len(names)} landmark(s)")
                row.prop(props, "landmark_name", text="")
                row.operator("object.ib_mark_landmark", text="", icon='ADD').landmark_name = props.landmark_name
        draw_groups(layout, props)
        layout.operator("object.ib_transfer_groups", icon='MOD_DATA_TRANSFER')


def last_transfer(context) -> dict | None:
    raw = getattr(context.window_manager, "ib_last_transfer", "")
    try:
        return json.loads(raw) if raw else None
    except ValueError:
        return None


def percent(value) -> str:
    return "–" if value is None else f"{100 * value:.0f} %"


class VIEW3D_PT_ib_result(IBPanel, bpy.types.Panel):
    bl_label = "Last Transfer"
    bl_parent_id = "VIEW3D_PT_ib_main"

    @classmethod
    def poll(cls, context):
        return last_transfer(context) is not None

    def draw(self, context):
        layout = self.layout
        summary = last_transfer(context)
        layout.label(text=f"From {summary['source']}")
        for row in summary["targets"]:
            box = layout.box()
            col = box.column(align=True)
            if row["status"] != "done":
                col.label(text=f"{row['target']}: skipped", icon='ERROR')
                col.label(text=row["reason"][:120])
                continue
            col.label(text=row["target"], icon='CHECKMARK')
            mode = {"identity": "Same vertices", "spatial": "By position", "surface": "Surface below", "intrinsic": "By shape"}.get(row["map_mode"], row["map_mode"])
            col.label(text=f"Mapping: {mode}" + (f" (Automatic: {row['why']})" if row["why"] else ""))
            col.label(text=f"Received weights: {percent(row['received'])}   Trusted: {percent(row['trusted'])}")
            if row["coverage"] is not None or row["stretch"] is not None:
                stretch = "–" if row["stretch"] is None else f"{row['stretch']:.2f}"
                col.label(text=f"Source reached: {percent(row['coverage'])}   Stretch: {stretch}")
            for warning in row["warnings"]:
                col.label(text=warning[:120], icon='ERROR')
        col = layout.column(align=True)
        col.operator("object.ib_show_trust", icon='SHADING_RENDERED')
        col.operator("object.ib_select_untrusted", icon='RESTRICT_SELECT_OFF')
        col.operator("object.ib_clear_trust", icon='X')


class VIEW3D_PT_ib_basis(IBPanel, bpy.types.Panel):
    bl_label = "Basis"
    bl_parent_id = "VIEW3D_PT_ib_main"
    bl_options = {'DEFAULT_CLOSED'}

    def draw(self, context):
        layout, props = settings_layout(self.layout, context)
        draw_basis(layout, props)
        col = layout.column(align=True)
        col.label(text="Try the basis on the active mesh")
        col.operator("object.ib_approximate_groups", icon='GROUP_VERTEX')
        row = col.row(align=True)
        row.operator("object.ib_compute_basis", icon='PLAY')
        row.operator("object.ib_clear_cache", text="", icon='TRASH')


class VIEW3D_PT_ib_advanced(IBPanel, bpy.types.Panel):
    bl_label = "Advanced"
    bl_parent_id = "VIEW3D_PT_ib_main"
    bl_options = {'DEFAULT_CLOSED'}

    def draw(self, context):
        layout, props = settings_layout(self.layout, context)
        draw_advanced(layout, props)
        shading = getattr(context.space_data, "shading", None)
        if shading is not None and shading.type == 'SOLID':
            layout.prop(shading, "color_type", text="Viewport Color")


class VIEW3D_PT_ib_groups(IBPanel, bpy.types.Panel):
    bl_label = "Output"
    bl_parent_id = "VIEW3D_PT_ib_advanced"

    def draw(self, context):
        layout, props = settings_layout(self.layout, context)
        draw_output(layout, props)


class VIEW3D_PT_ib_map(IBPanel, bpy.types.Panel):
    bl_label = "Mapping and Landmarks"
    bl_parent_id = "VIEW3D_PT_ib_advanced"

    def draw(self, context):
        layout, props = settings_layout(self.layout, context)
        draw_map_details(layout, props)


class VIEW3D_PT_ib_skin(IBPanel, bpy.types.Panel):
    bl_label = "Skin Weights"
    bl_parent_id = "VIEW3D_PT_ib_advanced"

    def draw(self, context):
        layout, props = settings_layout(self.layout, context)
        draw_skin(layout, props)


classes = (
    IB_UL_taus, IB_UL_groups, VIEW3D_PT_ib_main, VIEW3D_PT_ib_result, VIEW3D_PT_ib_basis,
    VIEW3D_PT_ib_advanced, VIEW3D_PT_ib_groups, VIEW3D_PT_ib_map, VIEW3D_PT_ib_skin,
)

register, unregister = bpy.utils.register_classes_factory(classes)
