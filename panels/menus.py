"""Where artists look for a transfer: Object → Link/Transfer Data, and Weight Paint → Weights."""

import bpy


def draw_link_transfer(self, context):
    """Object → Link/Transfer Data: the active mesh's groups to the selected meshes."""
    self.layout.separator()
    self.layout.operator("object.ib_transfer_groups", text="Transfer Groups (Indicator Basis)", icon='MOD_DATA_TRANSFER')


def draw_weights(self, context):
    """Weight Paint → Weights: the selected mesh's groups to the one being painted, as Transfer Weights does."""
    self.layout.separator()
    self.layout.operator("object.ib_transfer_groups", text="Transfer Weights (Indicator Basis)", icon='MOD_DATA_TRANSFER')
    self.layout.operator("object.ib_select_untrusted", text="Select Untrusted Vertices")


#: (menu class name, draw function) pairs appended on register.
MENUS = (("VIEW3D_MT_make_links", draw_link_transfer), ("VIEW3D_MT_paint_weight", draw_weights))


def register():
    for menu, draw in MENUS:
        getattr(bpy.types, menu).append(draw)


def unregister():
    for menu, draw in MENUS:
        getattr(bpy.types, menu).remove(draw)
