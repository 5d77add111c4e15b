"""Presets: one choice that sets the map, the output and the finishing of a transfer at once.

Each preset names the situation an artist is in (the same mesh posed, a
remeshed copy, another body, a garment, masks or segments) and sets the
settings listed in :data:`PRESET_VALUES`. The method's own parameters (the
basis) are not part of any preset. The rigging presets finish the weights
through the core's skin-weight finishing (:class:`ib_addon.skin_weights.SkinOptions`:
partition of unity kept, lock-aware normalize, limit total, clean), and turn
Deform Bones Only and Copy Armature on exactly when the source has an
armature (:func:`rigged_source`), so a rigged body's weights arrive with
their armature and an unrigged source still runs.

Clothing takes the ``surface`` map rather than ``auto``: auto takes the
surface transfer only when at least 97 % of the garment's area lies within
the distance threshold of the body, and a looser garment then falls to the
spatial or the intrinsic map, which on the loose shirt of ``bench garments``
has a TV distance of 0.92 against the surface transfer's 0.02. The surface
mode inpaints the far part instead. Changing a setting that a preset sets
turns the preset back to Custom, so the panel never shows a preset whose
values were changed afterwards.

From Selection, the first-run choice, is decided at each run from the
source (:func:`selection_values`): the suffix that would hide skin weights
from the Armature modifier is used only for a source without an armature,
and existing groups are replaced only when Replace Existing is on.
"""

from __future__ import annotations

from contextlib import contextmanager

#: Output settings shared by the rigging presets: the source's group names
#: kept (the Armature modifier finds them), existing groups replaced, the
#: weights finished as skin weights, colors written but not shown.
RIGGING = {
    "keep_names": True,
    "replace_existing": True,
    "weight_mode": 'SOFT',
    "partition": 'AUTO',
    "normalize": True,
    "limit_total": 4,
    "clean": 0.01,
    "use_color_attribute": True,
    "color_attribute_name": "IB Weights",
    "show_colors": False,
    "mix_mode": 'REPLACE',
    "output_rule": 'HYBRID',
}

PRESET_VALUES: dict[str, dict] = {
    'SAME_MESH': {**RIGGING, "map_mode": 'IDENTITY'},
    'REMESHED': {**RIGGING, "map_mode": 'SPATIAL', "alignment": 'NONE'},
    'OTHER_BODY': {
        **RIGGING, "map_mode": 'INTRINSIC', "use_landmarks": True,
        "automatic_landmarks": 'AUTO', "both_directions": 'AUTO', "extrinsic_refinement": 'AUTO',
    },
    'CLOTHING': {**RIGGING, "map_mode": 'SURFACE'},
    'SEGMENTS': {
        "map_mode": 'AUTO',
        "keep_names": True,
        "replace_existing": True,
        "weight_mode": 'SOFT',
        "partition": 'AUTO',
        "normalize": False,
        "limit_total": 0,
        "clean": 0.0,
        "deform_only": False,
        "copy_armature": False,
        "use_color_attribute": True,
        "color_attribute_name": "IB Segments",
        "show_colors": True,
        "mix_mode": 'REPLACE',
        "output_rule": 'HYBRID',
    },
}

#: Output settings of From Selection for a rigged source: the rigging presets' without replacing
#: existing groups (a group of the same name stops the run with a message unless Replace Existing is on).
SELECTION_RIGGED = {**RIGGING, "replace_existing": False}

PRESET_ITEMS = [
    ('FROM_SELECTION', "From Selection",
     "Chosen from the source at each run: a source deformed by an armature gets skin-weight settings "
     "(names kept, weights normalized and limited to 4 bones, its armature copied; groups that already exist "
     "are replaced only with Replace Existing), any other source the defaults (results named with the suffix)"),
    ('CUSTOM', "Custom", "Every setting as chosen below"),
    ('SAME_MESH', "Same Mesh",
     "Skin weights between copies of one mesh (same vertices in the same order, any pose or sculpt): "
     "names kept, groups replaced, weights normalized"),
    ('REMESHED', "Remeshed",
     "Skin weights onto a remeshed or retopologized copy lying on the same surface: "
     "vertices matched by position; names kept, groups replaced, weights normalized"),
    ('OTHER_BODY', "Other Pose or Body",
     "Skin weights onto another body or pose, matched by shape (use landmarks for hard cases): "
     "names kept, groups replaced, weights normalized"),
    ('CLOTHING', "Clothing",
     "Skin weights from the body onto a garment worn over it: each garment vertex takes the "
     "weights of the body surface below it, the rest filled in smoothly; names kept, groups replaced, "
     "weights normalized"),
    ('SEGMENTS', "Masks or Segments",
     "Masks or body-part segments, shown at once as a color attribute; names kept, "
     "groups and the color attribute replaced on a rerun"),
]

#: Presets that bring the source's armature along when it has one (Deform Bones Only, Copy Armature).
RIGGING_PRESETS = frozenset({'SAME_MESH', 'REMESHED', 'OTHER_BODY', 'CLOTHING'})

#: Every setting some preset sets: changing one by hand makes the preset Custom.
PRESET_SETTINGS = sorted({name for values in (*PRESET_VALUES.values(), SELECTION_RIGGED) for name in values}
                         | {"deform_only", "copy_armature"})

_applying = False


@contextmanager
def applying():
    """While a preset (or a copy of settings) is written, edits do not reset the preset."""
    global _applying
    before, _applying = _applying, True
    try:
        yield
    finally:
        _applying = before


def selection_values(rigged: bool) -> dict:
    """The values From Selection sets: :data:`SELECTION_RIGGED` with Deform Bones Only and Copy Armature for a
    ``rigged`` source, else the same settings' defaults."""
    if rigged:
        return {**SELECTION_RIGGED, "deform_only": True, "copy_armature": True}
    from .properties import transfer_properties

    declared = transfer_properties(False)
    return {name: declared[name].keywords["default"] for name in (*SELECTION_RIGGED, "deform_only", "copy_armature")}


def apply_preset(props, preset: str, rigged: bool = False, keep=frozenset()) -> None:
    """Write the preset's values onto ``props`` (the scene's settings or an operator's properties), except ``keep``.

    A rigging preset turns Deform Bones Only and Copy Armature on when the source is ``rigged``, off otherwise;
    From Selection sets :func:`selection_values`.
    """
    values = selection_values(rigged) if preset == 'FROM_SELECTION' else dict(PRESET_VALUES.get(preset, {}))
    if preset in RIGGING_PRESETS:
        values["deform_only"] = values["copy_armature"] = rigged
    with applying():
        for name, value in values.items():
            if name not in keep:
                setattr(props, name, value)


def preset_source(props, context):
    """The source a transfer would take now: the Source field (or an operator's ``source``), else the active object."""
    source = getattr(props, "source_object", None)
    name = getattr(props, "source", "")
    if source is None and isinstance(name, str) and name:
        import bpy

        source = bpy.data.objects.get(name)
    active = getattr(context, "active_object", None) if context is not None else None
    if source is None and active is not None and active.mode == 'WEIGHT_PAINT':
        others = [o for o in context.selected_objects if o != active and o.type == 'MESH']
        return others[0] if len(others) == 1 else None
    return source if source is not None else active


def rigged_source(source) -> bool:
    """Whether ``source`` is a mesh deformed by an armature (an Armature modifier with an object, or an armature parent)."""
    from ..operators.groups import source_armature

    return source is not None and source.type == 'MESH' and source_armature(source) is not None


def preset_changed(self, context) -> None:
    """``update`` of the preset property."""
    if not _applying:
        apply_preset(self, self.preset, rigged_source(preset_source(self, context)))


def setting_changed(self, _context) -> None:
    """``update`` of a setting a preset sets: an edit by hand makes the preset Custom."""
    if not _applying and self.preset != 'CUSTOM':
        with applying():
            self.preset = 'CUSTOM'


def selection_summary(source) -> str:
    """What From Selection will use for ``source``, in a line for the panel."""
    from ..operators.groups import source_armature

    armature = source_armature(source) if source is not None and source.type == 'MESH' else None
    if armature is not None:
        return f"Skin weights: {armature.name} deforms {source.name}, names kept"
    return "Default settings: no armature deforms the source"
