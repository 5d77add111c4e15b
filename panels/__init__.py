"""Settings (``scene.ib_settings``), presets, the 3D Viewport sidebar tab and the menu entries."""

if "bpy" in locals():
    import importlib

    for _module in (presets, properties, drawing, sidebar, menus):  # noqa: F821
        importlib.reload(_module)

import bpy  # noqa: E402

from . import drawing, menus, presets, properties, sidebar  # noqa: E402


def register():
    properties.register()
    sidebar.register()


def unregister():
    sidebar.unregister()
    properties.unregister()


def register_menus():
    """After the operators: the menu entries name them."""
    menus.register()


def unregister_menus():
    menus.unregister()
