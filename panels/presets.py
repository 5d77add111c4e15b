"""Presets: one choice that sets the map, the output and the finishing of a transfer at once.

Each preset names the situation an artist is in (the same mesh posed, a
remeshed copy, another body, a garment, masks or segments) and sets the
settings listed in :data:`PRESET_VALUES`. The method's own parameters (the
basis) are not part of any preset. The rigging presets finish the weights
through the core's skin-weight finishing (:class:`ib_addon.skin_weights.SkinOptions`:
partition of unity kept, lock-aware normalize, limit total, clean).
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
        "automatic_landmarks": 'AUTO', "both_directions": 'AUTO',
    },
    'CLOTHING': {**RIGGING, "map_mode": 'SPATIAL', "alignment": 'NONE'},
    'SEGMENTS': {
        "map_mode": 'AUTO',
        "keep_names": True,
        "replace_existing": True,
        "weight_mode": 'SOFT',
        "partition": 'AUTO',
        "normalize": False,
        "limit_total": 0,
        "clean": 0.0,
        "use_color_attribute": True,
        "color_attribute_name": "IB Segments",
        "show_colors": True,
        "mix_mode": 'REPLACE',
        "output_rule": 'HYBRID',
    },
}

PRESET_ITEMS = [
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
     "weights of the body surface below it; names kept, groups replaced, weights normalized"),
    ('SEGMENTS', "Masks or Segments",
     "Masks or body-part segments, shown at once as a color attribute; names kept, "
     "groups and the color attribute replaced on a rerun"),
]

#: Every setting some preset sets: changing one by hand makes the preset Custom.
PRESET_SETTINGS = sorted({name for values in PRESET_VALUES.values() for name in values})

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


def apply_preset(props, preset: str) -> None:
    """Write the preset's values onto ``props`` (the scene's settings or an operator's properties)."""
    with applying():
        for name, value in PRESET_VALUES.get(preset, {}).items():
            setattr(props, name, value)


def preset_changed(self, _context) -> None:
    """``update`` of the preset property."""
    if not _applying:
        apply_preset(self, self.preset)


def setting_changed(self, _context) -> None:
    """``update`` of a setting a preset sets: an edit by hand makes the preset Custom."""
    if not _applying and self.preset != 'CUSTOM':
        with applying():
            self.preset = 'CUSTOM'
