"""The "Indicator Basis" tab in the 3D Viewport sidebar (N panel)."""

import bpy


def settings_layout(layout, context):
    """A panel's layout with properties split into label and value, and the settings."""
    layout.use_property_split = True
    layout.use_property_decorate = False
    return layout, context.scene.ib_settings


class IBPanel:
    bl_space_type = 'VIEW_3D'
    bl_region_type = 'UI'
    bl_category = "Indicator Basis"


class IB_UL_taus(bpy.types.UIList):
    """The τ values, each editable in place."""

    def draw_item(self, context, layout, data, item, icon, active_data, active_propname, index):
        layout.prop(item, "value", text=f"τ {index + 1}", emboss=False)


class IB_UL_groups(bpy.types.UIList):
    """Chosen groups: a tick and a name."""

    def draw_item(self, context, layout, data, item, icon, active_data, active_propname, index):
        row = layout.row(align=True)
        row.prop(item, "use", text="")
        row.label(text=item.name, icon='GROUP_VERTEX')


class VIEW3D_PT_ib_main(IBPanel, bpy.types.Panel):
    bl_label = "Indicator Basis"

    def draw(self, context):
        layout = self.layout
        obj = context.active_object
        others = [o for o in context.selected_objects if o != obj]
        col = layout.column(align=True)
        if obj is not None:
            col.label(text=f"Source: {obj.name}", icon='OBJECT_DATA')
            col.label(text=f"Targets: {', '.join(o.name for o in others) if others else 'select other meshes'}")
        else:
            col.label(text="Select the target(s), then the source", icon='INFO')
        col = layout.column(align=True)
        col.operator("object.ib_transfer_groups", icon='MOD_DATA_TRANSFER')
        col.operator("object.ib_approximate_groups", icon='GROUP_VERTEX')
        row = col.row(align=True)
        row.operator("object.ib_compute_basis", icon='PLAY')
        row.operator("object.ib_clear_cache", text="", icon='TRASH')
        shading = getattr(context.space_data, "shading", None)
        if shading is not None and shading.type == 'SOLID':
            layout.prop(shading, "color_type", text="Viewport Color")


class VIEW3D_PT_ib_basis(IBPanel, bpy.types.Panel):
    bl_label = "Basis"
    bl_parent_id = "VIEW3D_PT_ib_main"

    def draw(self, context):
        layout, props = settings_layout(self.layout, context)
        layout.label(text="τ Values")
        row = layout.row()
        row.template_list("IB_UL_taus", "", props, "taus", props, "taus_index", rows=3)
        buttons = row.column(align=True)
        buttons.operator("scene.ib_tau_add", text="", icon='ADD')
        buttons.operator("scene.ib_tau_remove", text="", icon='REMOVE')
        buttons.separator()
        buttons.operator("scene.ib_taus_reset", text="", icon='LOOP_BACK')
        if not props.taus:
            layout.label(text="Empty: the paper's 0.001, 0.005, 0.01", icon='INFO')
        col = layout.column(align=True)
        col.prop(props, "gamma")
        col.prop(props, "sample_ratio")
        col.prop(props, "max_samples")
        col = layout.column(align=True)
        col.prop(props, "k_source")
        col.prop(props, "k_target")
        col = layout.column(align=True)
        col.prop(props, "coefficients")
        sub = col.column()
        sub.active = props.coefficients == 'SPARSE'
        sub.prop(props, "rho")
        layout.prop(props, "seed")
        layout.prop(props, "mesh_source")


class VIEW3D_PT_ib_map(IBPanel, bpy.types.Panel):
    bl_label = "Map"
    bl_parent_id = "VIEW3D_PT_ib_main"

    def draw(self, context):
        layout, props = settings_layout(self.layout, context)
        layout.prop(props, "map_mode")
        sub = layout.column()
        sub.active = props.map_mode in {'SPATIAL', 'AUTO'}
        sub.prop(props, "alignment")
        sub = layout.column()
        sub.active = props.map_mode in {'INTRINSIC', 'AUTO'}
        sub.prop(props, "automatic_landmarks")
        sub.prop(props, "both_directions")
        sub.prop(props, "proxy")
        sub.prop(props, "swap_sides")
        sub = layout.column()
        sub.active = props.map_mode in {'SURFACE', 'AUTO'}
        sub.label(text="Surface transfer (garments, parts, scans)")
        sub.prop(props, "surface_distance")
        sub.prop(props, "surface_angle")
        sub.prop(props, "flipped_normals")
        sub.prop(props, "smoothing")
        layout.prop(props, "use_landmarks")
        sub = layout.column()
        sub.active = props.use_landmarks
        sub.prop(props, "landmark_prefix")
        row = sub.row(align=True)
        row.prop(props, "landmark_name", text="Mark")
        row.operator("object.ib_mark_landmark", text="", icon='ADD').landmark_name = props.landmark_name
        obj = context.active_object
        if obj is not None and obj.type == 'MESH' and props.landmark_prefix:
            names = [g.name for g in obj.vertex_groups if g.name.startswith(props.landmark_prefix)]
            sub.label(text=f"{obj.name}: {len(names)} landmark(s)" + (f": {', '.join(names[:4])}" if names else ""))
            if len(names) > 4:
                sub.label(text=f"… and {len(names) - 4} more")


class VIEW3D_PT_ib_groups(IBPanel, bpy.types.Panel):
    bl_label = "Groups and Output"
    bl_parent_id = "VIEW3D_PT_ib_main"

    def draw(self, context):
        layout, props = settings_layout(self.layout, context)
        layout.prop(props, "group_selection")
        if props.group_selection == 'LIST':
            row = layout.row()
            row.template_list("IB_UL_groups", "", props, "group_list", props, "group_list_index", rows=4)
            row.operator("scene.ib_group_list_load", text="", icon='FILE_REFRESH')
        elif props.group_selection == 'FILTER':
            layout.prop(props, "group_filter")
        layout.separator()
        layout.prop(props, "output_suffix")
        layout.prop(props, "replace_existing")
        layout.prop(props, "output_rule")
        layout.prop(props, "weight_mode")
        layout.prop(props, "use_color_attribute")
        sub = layout.column()
        sub.active = props.use_color_attribute
        sub.prop(props, "color_attribute_name")


class VIEW3D_PT_ib_skin(IBPanel, bpy.types.Panel):
    bl_label = "Skin Weights"
    bl_parent_id = "VIEW3D_PT_ib_main"
    bl_options = {'DEFAULT_CLOSED'}

    def draw(self, context):
        layout, props = settings_layout(self.layout, context)
        layout.prop(props, "keep_names")
        layout.prop(props, "deform_only")
        layout.prop(props, "copy_armature")
        layout.prop(props, "partition")
        layout.prop(props, "normalize")
        layout.prop(props, "limit_total")
        layout.prop(props, "clean")


classes = (IB_UL_taus, IB_UL_groups, VIEW3D_PT_ib_main, VIEW3D_PT_ib_basis, VIEW3D_PT_ib_map, VIEW3D_PT_ib_groups,
           VIEW3D_PT_ib_skin)

register, unregister = bpy.utils.register_classes_factory(classes)
