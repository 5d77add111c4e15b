# SPDX-License-Identifier: GPL-3.0-or-later
"""Indicator Basis Transfer: approximate and transfer vertex groups between meshes.

The numerical work lives in the ``ib_addon`` package (no Blender needed);
``operators`` and ``panels`` convert between Blender data and arrays.
Blender imports this file as the package ``bl_ext.<repository>.<id>``.
Tools that import it as a plain module (pytest does, for the checkout's
root) find no parent package, and then nothing is imported.
"""

if __package__:
    if "operators" in locals():
        import importlib

        panels = importlib.reload(panels)  # noqa: F821  (first: the operators use its property groups)
        operators = importlib.reload(operators)  # noqa: F821
    else:
        from . import operators, panels


def register():
    panels.register()
    operators.register()
    panels.register_menus()


def unregister():
    panels.unregister_menus()
    operators.unregister()
    panels.unregister()
