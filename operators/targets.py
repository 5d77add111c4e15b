"""Who takes part in a transfer: the source, the targets, and what is read from each target besides its mesh.

Blender's conventions: in Object Mode the active mesh is the source and the
other selected meshes (and the Target Collection's meshes) are the
targets; in Weight Paint Mode, as for Transfer Weights, the selected mesh is
the source and the active one, being painted, the target. The Source field,
when set, names the source in either mode.
"""

from __future__ import annotations

import numpy as np

import bpy

from ..ib_addon import InputError
from .bridge import read_groups


def find_source(context, props):
    """The source: the Source field, else in Weight Paint the one other selected mesh, else the active object."""
    name = props.source.strip()
    active = context.active_object
    if name:
        source = bpy.data.objects.get(name)
        if source is None:
            raise InputError(f"there is no object named {name!r} to use as the source")
        return source
    if active is not None and active.mode == 'WEIGHT_PAINT':
        others = [obj for obj in context.selected_objects if obj != active and obj.type == 'MESH']
        if len(others) != 1:
            raise InputError(
                "in Weight Paint Mode, select the source mesh, then the mesh to paint (active), "
                f"or set the Source field ({len(others)} other meshes are selected)"
            )
        return others[0]
    return active


def find_targets(context, source, collection: str) -> list:
    """Targets: the active mesh in Weight Paint, else the selected objects and the collection's meshes, without the source."""
    active = context.active_object
    if active is not None and active.mode == 'WEIGHT_PAINT' and active != source:
        return [active]
    chosen = [obj for obj in context.selected_objects if obj != source]
    if collection:
        group = bpy.data.collections.get(collection)
        if group is None:
            raise InputError(f"there is no collection named {collection!r}")
        chosen += [obj for obj in group.all_objects if obj.type == 'MESH' and obj != source]
    unique = {obj.name: obj for obj in chosen}
    return [unique[name] for name in sorted(unique)]


def existing_weights(obj, outputs: list[str]) -> np.ndarray:
    """(n, g) the target's weights of the output groups (0 for a group it does not have)."""
    present = [name for name in outputs if obj.vertex_groups.get(name) is not None]
    values = read_groups(obj, present) if present else {}
    zeros = np.zeros(len(obj.data.vertices))
    return np.stack([values.get(name, zeros) for name in outputs], axis=1)


def mask_weights(obj, name: str) -> np.ndarray:
    if obj.vertex_groups.get(name) is None:
        raise InputError(f"{obj.name!r} has no vertex group {name!r} to limit the transfer to (Only Group)")
    return read_groups(obj, [name])[name]
