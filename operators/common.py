"""Steps shared by the operators that write groups: finding objects again, writing results."""

from __future__ import annotations

import numpy as np

import bpy

from ..ib_addon import InputError
from ..ib_addon.colors import segment_colors
from ..ib_addon.weights import finish_weights
from .bridge import check_mesh_object, write_color_attribute, write_groups
from .groups import record_outputs
from .options import Options


def shaped_output(weights: np.ndarray, options: Options) -> tuple[np.ndarray, np.ndarray | None]:
    """Weights in the chosen mode, and segment colors when the attribute is wanted."""
    final = finish_weights(weights, options.weight_mode)
    colors = segment_colors(final) if options.color_attribute is not None else None
    return final, colors


def basis_words(size: int, piece_atoms: int = 0) -> str:
    """``basis of N functions``, and how many of them are small pieces' own atoms."""
    pieces = f", {piece_atoms} of them small pieces" if piece_atoms else ""
    return f"basis of {size} functions{pieces}"


def object_again(name: str, vertex_count: int, pointer: int = 0):
    """The object read before the computation, still a local mesh with the same vertex count.

    ``pointer`` (``obj.as_pointer()`` when it was read) tells it from another
    object given its name meanwhile.
    """
    obj = bpy.data.objects.get(name)
    if obj is None or (pointer and obj.as_pointer() != pointer):
        raise InputError(f"{name!r} was removed or renamed during the computation; nothing was changed")
    check_mesh_object(obj, writable=True)
    if len(obj.data.vertices) != vertex_count:
        raise InputError(f"{name!r} changed during the computation; nothing was changed")
    return obj


def write_result(obj, inputs: list[str], names: list[str], weights: np.ndarray, colors, options: Options) -> None:
    """Write the output groups ``names`` (made from the groups ``inputs``) and the color attribute."""
    write_groups(obj, {name: weights[:, j] for j, name in enumerate(names)})
    record_outputs(obj, dict(zip(names, inputs)))
    if colors is not None:
        write_color_attribute(obj, options.color_attribute, colors)

