"""The add-on's operators: compute basis, approximate, transfer, map trust, clear cache, list editing, mark landmarks."""

if "bpy" in locals():
    import importlib

    for _module in (bridge, jobs, options, groups, finishing, trust, targets, request, cache, common, basis, approximate, transfer, lists, landmarks):  # noqa: F821
        importlib.reload(_module)

import bpy  # noqa: E402

from . import (  # noqa: E402
    approximate, basis, bridge, cache, common, finishing, groups, jobs, landmarks, lists, options, request, targets, transfer, trust,
)

_modules = (cache, basis, approximate, transfer, trust, lists, landmarks)


def register():
    for module in _modules:
        module.register()


def unregister():
    for module in reversed(_modules):
        module.unregister()
