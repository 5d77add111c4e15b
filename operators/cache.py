"""Spectra and bases kept between operator runs, keyed by object name.

An entry is used only while the geometry's fingerprint is unchanged;
otherwise it is replaced. The spectrum and the last basis live in the
cached ``Shape`` (the spectrum computed once, reused for any k up to the
largest one asked for; the basis while its parameters are the same,
:func:`ib_addon.transfer.shape_basis`). Entries are plain Python data:
worker threads may use them.
"""

from __future__ import annotations

import threading

import bpy
from bpy.app.handlers import persistent

from ..ib_addon import IndicatorBasis, Settings, Shape
from ..ib_addon.transfer import kept_basis, shape_basis
from .bridge import MeshData
from .jobs import record_report

_lock = threading.Lock()
_shapes: dict[str, tuple[str, Shape]] = {}


def shape_for(mesh: MeshData) -> Shape:
    """The cached shape of this geometry, or a new one (replacing a stale entry)."""
    with _lock:
        entry = _shapes.get(mesh.object_name)
        if entry is not None and entry[0] == mesh.fingerprint:
            return entry[1]
        shape = Shape(mesh.vertices, mesh.triangles, name=mesh.object_name)
        _shapes[mesh.object_name] = (mesh.fingerprint, shape)
        return shape


def basis_for(mesh: MeshData, settings: Settings) -> tuple[IndicatorBasis, bool]:
    """The indicator basis for these settings, and whether it came from the cache (the shape keeps its last one)."""
    shape = shape_for(mesh)
    shape.spectrum(settings.k)
    cached = kept_basis(shape, settings.k, settings) is not None
    return shape_basis(shape, settings.k, settings), cached


def cached_objects() -> list[str]:
    with _lock:
        return sorted(_shapes)


def clear() -> int:
    """Drop every entry; returns how many meshes had one."""
    with _lock:
        count = len(_shapes)
        _shapes.clear()
    return count


class OBJECT_OT_ib_clear_cache(bpy.types.Operator):
    """Forget the cached spectra and bases of all meshes"""

    bl_idname = "object.ib_clear_cache"
    bl_label = "Clear Indicator Basis Cache"
    bl_options = {'REGISTER'}

    def execute(self, context):
        count = clear()
        message = f"Cleared the cached spectra and bases of {count} mesh(es)"
        self.report({'INFO'}, message)
        record_report(context, self.bl_idname, "FINISHED", [message], {"meshes": count})
        return {'FINISHED'}


@persistent
def clear_on_load(_scene, _data=None):
    """A newly loaded file starts with an empty cache."""
    clear()


classes = (OBJECT_OT_ib_clear_cache,)

_register_classes, _unregister_classes = bpy.utils.register_classes_factory(classes)


def register():
    _register_classes()
    bpy.app.handlers.load_post.append(clear_on_load)


def unregister():
    if clear_on_load in bpy.app.handlers.load_post:
        bpy.app.handlers.load_post.remove(clear_on_load)
    clear()
    _unregister_classes()
