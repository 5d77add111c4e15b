"""Drawing the settings: shared by the sidebar and the transfer's Adjust Last Operation panel (F9).

Each function draws one level onto a layout from ``props``, which is the
scene's settings in the sidebar and the operator itself in F9: the two have
the same properties (:func:`properties.transfer_properties`).
"""

from __future__ import annotations


def split(layout):
    layout.use_property_split = True
    layout.use_property_decorate = False
    return layout


def draw_groups(layout, props, *, lists: bool = True) -> None:
    """Which groups: all, a ticked list, or a name pattern."""
    layout.prop(props, "group_selection")
    if props.group_selection == 'LIST' and lists:
        row = layout.row()
        row.template_list("IB_UL_groups", "", props, "group_list", props, "group_list_index", rows=4)
        row.operator("scene.ib_group_list_load", text="", icon='FILE_REFRESH')
    elif props.group_selection == 'FILTER':
        layout.prop(props, "group_filter")


def draw_essentials(layout, props) -> None:
    """What an artist chooses: the preset, the mapping, landmarks (the groups and meshes are drawn by the caller)."""
    layout.prop(props, "preset")
    layout.prop(props, "map_mode")
    layout.prop(props, "use_landmarks")


def draw_output(layout, props) -> None:
    """Names, replacement, the mix with the target's groups, the mask and the colors."""
    sub = layout.column()
    sub.active = not props.keep_names  # Keep Names is with the skin weights
    sub.prop(props, "output_suffix")
    layout.prop(props, "replace_existing")
    layout.prop(props, "mix_mode")
    sub = layout.column()
    sub.active = props.mix_mode != 'REPLACE'
    sub.prop(props, "mix_factor")
    layout.prop(props, "mask_group")
    layout.prop(props, "weight_mode")
    col = layout.column(heading="Colors")
    col.prop(props, "use_color_attribute")
    sub = col.column()
    sub.active = props.use_color_attribute
    sub.prop(props, "color_attribute_name")
    sub.prop(props, "show_colors")
    col.prop(props, "trust_preview")


def draw_skin(layout, props) -> None:
    """Skin weights: the bones' names, their deforming groups, the armature, and the finishing the core applies."""
    layout.prop(props, "keep_names")
    layout.prop(props, "deform_only")
    layout.prop(props, "copy_armature")
    layout.prop(props, "partition")
    layout.prop(props, "normalize")
    layout.prop(props, "limit_total")
    layout.prop(props, "clean")


def draw_advanced(layout, props) -> None:
    """The rest: how weights are made, the geometry read, batches."""
    layout.prop(props, "output_rule")
    layout.prop(props, "stop_on_failure")


def draw_map_details(layout, props) -> None:
    """The geometry read, alignment, landmark prefix and the switches of matching by shape."""
    layout.prop(props, "mesh_source")
    sub = layout.column()
    sub.active = props.map_mode in {'SPATIAL', 'AUTO'}
    sub.prop(props, "alignment")
    sub = layout.column()
    sub.active = props.map_mode in {'INTRINSIC', 'AUTO'}
    sub.prop(props, "automatic_landmarks")
    sub.prop(props, "both_directions")
    sub.prop(props, "proxy")
    sub.prop(props, "extrinsic_refinement")
    sub.prop(props, "swap_sides")
    sub = layout.column()
    sub.active = props.map_mode in {'SURFACE', 'AUTO'}
    sub.label(text="The surface below (garments, parts, scans)")
    sub.prop(props, "surface_distance")
    sub.prop(props, "surface_angle")
    sub.prop(props, "flipped_normals")
    sub.prop(props, "smoothing")
    sub = layout.column()
    sub.active = props.use_landmarks
    sub.prop(props, "landmark_prefix")


def draw_basis(layout, props, *, lists: bool = True) -> None:
    """The method's own parameters."""
    if lists:
        layout.label(text="Spreads")
        row = layout.row()
        row.template_list("IB_UL_taus", "", props, "taus", props, "taus_index", rows=3)
        buttons = row.column(align=True)
        buttons.operator("scene.ib_tau_add", text="", icon='ADD')
        buttons.operator("scene.ib_tau_remove", text="", icon='REMOVE')
        buttons.separator()
        buttons.operator("scene.ib_taus_reset", text="", icon='LOOP_BACK')
        if not props.taus:
            layout.label(text="Empty: 0.001, 0.005 and 0.01", icon='INFO')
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


def draw_redo(layout, operator, context) -> None:
    """The transfer's Adjust Last Operation panel: the essentials, the output, and the basis on request."""
    layout = split(layout)
    layout.prop_search(operator, "source", context.blend_data, "objects")
    layout.prop_search(operator, "collection", context.blend_data, "collections")
    draw_essentials(layout, operator)
    draw_groups(layout, operator, lists=False)
    draw_output(layout, operator)
    draw_skin(layout, operator)
    draw_advanced(layout, operator)
    draw_map_details(layout, operator)
    layout.prop(operator, "show_basis")
    if operator.show_basis:
        draw_basis(layout, operator, lists=False)
