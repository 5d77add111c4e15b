"""The add-on's settings: ``scene.ib_settings`` and ``window_manager.ib_last_report``.

The settings of a transfer are defined once, in :func:`transfer_properties`,
and given both to the scene's settings and to the transfer operator, whose
own properties mirror them: the Adjust Last Operation panel (F9) then
changes the last run, and the scene remembers what was used.
"""

import bpy
from bpy.props import (
    BoolProperty,
    CollectionProperty,
    EnumProperty,
    FloatProperty,
    IntProperty,
    PointerProperty,
    StringProperty,
)

from ..ib_addon.correspondence import (
    AUTOMATIC_LANDMARK_VERTICES, BOTH_DIRECTIONS_VERTICES, EXTRINSIC_REFINEMENT_VERTICES, MAP_MODES, PROXY_ABOVE_VERTICES,
)
from ..ib_addon.settings import DEFAULT_GAMMA, DEFAULT_K, DEFAULT_MAX_SAMPLES, DEFAULT_RHO, DEFAULT_SAMPLE_RATIO
from ..ib_addon.surface_transfer import DEFAULT_ANGLE, DEFAULT_DISTANCE
from .presets import PRESET_ITEMS, PRESET_SETTINGS, preset_changed, setting_changed

MAP_MODE_ITEMS = [
    ("AUTO", "Automatic", "Choose the map from the meshes: identity when the topology matches, "
     "the surface below a garment lying around part of the source, by position where the surfaces overlap, "
     "else by shape"),
    ("IDENTITY", "Same Vertices", "Same vertex count and order (for example a posed or sculpted copy)"),
    ("SPATIAL", "By Position", "Match vertices by position in world space (meshes overlap, connectivity may differ)"),
    ("SURFACE", "Surface Below", "A target around part of the source (garment, accessory, body part, partial scan): "
     "closest points accepted by distance and normal angle, the rest inpainted"),
    ("INTRINSIC", "By Shape", "Match the shapes themselves, wherever they are (different poses and connectivity)"),
]

MIX_MODE_ITEMS = [
    ("REPLACE", "Replace", "The transferred weights replace the target's"),
    ("ADD", "Add", "Add the transferred weights, scaled by the factor, to the target's (at most 1)"),
    ("MULTIPLY", "Multiply", "Multiply the target's weights by the transferred ones (the factor blends towards the product)"),
    ("BLEND", "Blend", "Blend the target's weights towards the transferred ones by the factor"),
]

#: Settings that only the panel keeps (list cursors, the name for Mark Landmark).
PANEL_ONLY = ("taus_index", "group_list_index", "landmark_name", "source_object", "collection")


def switch_property(name: str, description: str, limit: int, auto: str, on: str, off: str, above: bool = False, options=None):
    """An Auto/On/Off choice of the shape-based map (default Auto: on for meshes up to ``limit`` vertices, or above it)."""
    reach = "above" if above else "up to"
    return EnumProperty(
        name=name,
        items=[("AUTO", "Auto", f"On for meshes {reach} {limit // 1000}K vertices: {auto}"), ("ON", "On", on), ("OFF", "Off", off)],
        default="AUTO",
        description=description,
        options=options,
    )


def default_map_mode() -> str:
    """``AUTO`` when the core offers it, else ``IDENTITY``."""
    return "AUTO" if "auto" in MAP_MODES else "IDENTITY"


class IB_PG_tau(bpy.types.PropertyGroup):
    """One spread of the spectral Gaussians."""

    value: FloatProperty(
        name="Spread",
        description="Spread of one family of spectral Gaussians (small: local functions, large: broad ones); must be > 0",
        default=0.005,
        min=0.0,
        soft_min=0.0001,
        soft_max=0.1,
        precision=4,
        step=0.01,
    )


class IB_PG_group_choice(bpy.types.PropertyGroup):
    """A vertex group name in the chosen list (the item's ``name``), on or off."""

    use: BoolProperty(name="Use", description="Process this group", default=True)


def transfer_properties(skip_save: bool) -> dict:
    """The settings of a transfer, as annotations: for the scene (``skip_save`` False) or the operator.

    The operator's copies are ``SKIP_SAVE``: a call without them takes the
    scene's values, not the last call's. Settings a preset sets reset the
    preset to Custom when edited by hand.
    """
    options = {'SKIP_SAVE'} if skip_save else {'ANIMATABLE'}

    def preset_update(key):
        return setting_changed if key in PRESET_SETTINGS else None

    def enum(key, **kwargs):
        return EnumProperty(options=options, update=preset_update(key), **kwargs)

    def boolean(key, **kwargs):
        return BoolProperty(options=options, update=preset_update(key), **kwargs)

    def number(key, **kwargs):
        return FloatProperty(options=options, update=preset_update(key), **kwargs)

    def integer(key, **kwargs):
        return IntProperty(options=options, update=preset_update(key), **kwargs)

    def text(key, **kwargs):
        return StringProperty(options=options, update=preset_update(key), **kwargs)

    return {
        "preset": EnumProperty(
            name="Preset",
            description="Set the map, the output and the finishing for a kind of transfer at once",
            items=PRESET_ITEMS,
            default='FROM_SELECTION',
            options=options,
            update=preset_changed,
        ),
        # Basis: the method's own parameters.
        "taus": CollectionProperty(type=IB_PG_tau, name="Spreads", options=options),
        "gamma": number(
            "gamma", name="Threshold",
            description="Where a normalised Gaussian is cut to make an indicator function, in (0, 1): "
            "larger gives smaller patches",
            default=DEFAULT_GAMMA, soft_min=0.05, soft_max=0.95,
        ),
        "sample_ratio": number(
            "sample_ratio", name="Sample Ratio",
            description="Share of vertices used as Gaussian centres (spread evenly over the surface), in (0, 1]",
            default=DEFAULT_SAMPLE_RATIO, soft_min=0.005, soft_max=0.5, precision=3,
        ),
        "max_samples": integer(
            "max_samples", name="Max Samples",
            description="At most this many Gaussian centres, for large meshes (0: no limit)",
            default=DEFAULT_MAX_SAMPLES, min=0, soft_max=10000,
        ),
        "k_source": integer(
            "k_source", name="Source Frequencies",
            description="How many vibration modes (eigenfunctions) of the source's surface the basis is built from",
            default=DEFAULT_K, min=2, soft_max=300,
        ),
        "k_target": integer(
            "k_target", name="Target Frequencies",
            description="How many vibration modes (eigenfunctions) of each target's surface the map uses",
            default=DEFAULT_K, min=2, soft_max=300,
        ),
        "coefficients": enum(
            "coefficients", name="Coefficients",
            description="How each group is written in the basis",
            items=[
                ("SPARSE", "Sparse", "Few basis functions per group (cleaner edges)"),
                ("LSTSQ", "Least Squares", "All basis functions, the closest fit"),
            ],
            default="SPARSE",
        ),
        "rho": number(
            "rho", name="Sparsity",
            description="Price of each basis function a group uses; larger means fewer functions",
            default=DEFAULT_RHO, min=0.0, soft_max=5.0,
        ),
        "seed": integer("seed", name="Seed", description="Where the spread of Gaussian centres starts", default=0, min=0),
        # Map.
        "map_mode": enum("map_mode", name="Mapping", items=MAP_MODE_ITEMS, default=default_map_mode(),
                         description="How each target vertex finds its place on the source"),
        "alignment": enum(
            "alignment", name="Alignment",
            items=[
                ("NONE", "None", "Use the meshes where they are"),
                ("RIGID", "Rigid", "First move the target onto the source by rotation and translation"),
                ("SIMILARITY", "Similarity", "Like Rigid, with a uniform scale as well"),
            ],
            default="NONE",
            description="Alignment before matching by position",
        ),
        "swap_sides": boolean(
            "swap_sides", name="Swap Sides",
            description="Swap left and right where the meshes' placement says matching by shape mirrored them "
            "(the parts a left/right warning names, or the whole match)",
            default=False,
        ),
        "use_landmarks": boolean(
            "use_landmarks", name="Landmarks",
            description="Use vertex groups named with the landmark prefix, matched by name between the meshes",
            default=True,
        ),
        "landmark_prefix": text(
            "landmark_prefix", name="Landmark Prefix",
            description="Vertex groups whose name starts with this mark one landmark each (its strongest vertex)",
            default="landmark",
        ),
        "automatic_landmarks": switch_property(
            "Automatic Landmarks",
            "Without landmark groups, matching by shape finds landmarks of its own at the meshes' extremities",
            AUTOMATIC_LANDMARK_VERTICES,
            auto="pair the meshes' extremities (head, hands, feet) through a first match, "
            "then match again with them as landmarks",
            on="At any size (it doubles the matching time)",
            off="One match, without automatic landmarks",
            options=options,
        ),
        "both_directions": switch_property(
            "Both Directions",
            "Matching by shape is also done the other way round, and the better of the two is used",
            BOTH_DIRECTIONS_VERTICES,
            auto="also match the target onto the source and keep that when it keeps distances clearly better "
            "(catches swapped limbs)",
            on="At any size (it doubles the matching time again)",
            off="Only the match from the target onto the source",
            options=options,
        ),
        "proxy": switch_property(
            "Coarse Copies",
            "Matching by shape is done on coarse copies of the meshes (about 15K vertices), then refined on the meshes",
            PROXY_ABOVE_VERTICES,
            auto="the coarse copies get the automatic landmarks and both directions, in about 0.6 of the time "
            "these take on the meshes",
            on="Whenever a mesh has more vertices than a coarse copy",
            off="Match the meshes themselves",
            above=True,
            options=options,
        ),
        "extrinsic_refinement": switch_property(
            "Refine by Position",
            "Matching by shape ends by fitting the source onto the target and matching again by shape and position "
            "together, which moves part boundaries to where the surfaces meet",
            EXTRINSIC_REFINEMENT_VERTICES,
            auto="between bodies of other proportions (remeshed, partial or posed), not for one body in two poses, "
            "whose match is already right",
            on="At any size and for every match (it needs 200 source vibration modes)",
            off="Keep the match by shape alone",
            options=options,
        ),
        "surface_distance": number(
            "surface_distance", name="Distance",
            description="Surface transfer: accept a closest point within this share of the source's bounding-box diagonal",
            default=DEFAULT_DISTANCE, min=0.0001, soft_max=0.5, precision=3,
        ),
        "surface_angle": number(
            "surface_angle", name="Normal Angle",
            description="Surface transfer: accept a closest point whose normal is within this many degrees of the vertex's",
            default=DEFAULT_ANGLE, min=0.1, max=180.0,
        ),
        "flipped_normals": boolean(
            "flipped_normals", name="Turn Back Flipped Pieces",
            description="Surface transfer: a target piece wound the other way round has its normals turned back first",
            default=True,
        ),
        "smoothing": integer(
            "smoothing", name="Smoothing", description="Surface transfer: smoothing passes over the inpainted vertices",
            default=0, min=0, soft_max=20,
        ),
        # Groups.
        "group_selection": enum(
            "group_selection", name="Groups",
            items=[
                ("ALL", "All", "Every vertex group except landmarks and earlier results"),
                ("LIST", "Chosen", "The groups ticked in the list"),
                ("FILTER", "Filter", "Groups whose name matches a pattern (* and ? wildcards), except landmarks and earlier results"),
            ],
            default="ALL",
        ),
        "group_list": CollectionProperty(type=IB_PG_group_choice, name="Chosen Groups", options=options),
        "group_filter": text("group_filter", name="Filter", description="Pattern matched against group names, e.g. *.L or upperarm*", default="*"),
        # Output.
        "keep_names": boolean(
            "keep_names", name="Keep Names",
            description="Give each result the source group's name (an Armature modifier finds skin weights by name); "
            "off: append the suffix",
            default=False,
        ),
        "deform_only": boolean(
            "deform_only", name="Deform Bones Only",
            description="With an armature on the source, transfer only the groups of its deforming bones",
            default=False,
        ),
        "copy_armature": boolean(
            "copy_armature", name="Copy Armature",
            description="Give each written target the source's Armature modifier (same armature object) and its parent",
            default=False,
        ),
        "output_suffix": text("output_suffix", name="Suffix", description="Appended to each group's name to name the result", default="_ib"),
        "replace_existing": boolean(
            "replace_existing", name="Replace Existing",
            description="Overwrite vertex groups and color attributes that already exist with the output names",
            default=False,
        ),
        "output_rule": enum(
            "output_rule", name="Weights From",
            description="How the target's weights are made",
            items=[
                ("HYBRID", "Map and Basis", "Copied through the vertex match where it is smooth, rebuilt from the basis where it tears"),
                ("IB", "Basis", "Rebuilt from the basis alone: smooth, never torn, a little blurred"),
                ("POINTMAP", "Map", "Copied through the vertex match alone: sharp, but speckled where the match is wrong"),
            ],
            default="HYBRID",
        ),
        "weight_mode": enum(
            "weight_mode", name="Weights",
            items=[
                ("SOFT", "Soft", "Weights in [0, 1]"),
                ("HARD", "Hard", "1 where the weight is at least 0.5, else 0"),
                ("PARTITION", "Partition", "Each vertex goes to its strongest group only"),
            ],
            default="SOFT",
        ),
        "partition": enum(
            "partition", name="Partition of Unity",
            description="Skin weights sum to one at every vertex; the transfer keeps that",
            items=[
                ("AUTO", "Auto", "Keep it when the source's groups sum to one at every vertex"),
                ("ON", "On", "The source's groups are skin weights: every target vertex's weights sum to one"),
                ("OFF", "Off", "Leave the rows as they come"),
            ],
            default="AUTO",
        ),
        "normalize": boolean(
            "normalize", name="Normalize",
            description="Scale each vertex's transferred weights to add up to 1, locked groups kept as they are",
            default=False,
        ),
        "limit_total": integer(
            "limit_total", name="Limit Total",
            description="At most this many groups per vertex, the strongest (0: no limit; game engines often take 4)",
            default=0, min=0, soft_max=8,
        ),
        "clean": number(
            "clean", name="Clean Below", description="Weights below this are removed (0: none)",
            default=0.0, min=0.0, max=0.99, precision=3,
        ),
        "mix_mode": enum("mix_mode", name="Mix Mode", items=MIX_MODE_ITEMS, default="REPLACE",
                         description="How the transferred weights combine with the target's groups of the same name"),
        "mix_factor": number(
            "mix_factor", name="Mix Factor", description="How much of the transferred weights is used",
            default=1.0, min=0.0, max=1.0, subtype='FACTOR',
        ),
        "mask_group": text(
            "mask_group", name="Only Group",
            description="A vertex group of the target: only its vertices receive weights, in proportion to its weight "
            "(empty: every vertex)",
            default="",
        ),
        "use_color_attribute": boolean(
            "use_color_attribute", name="Color Attribute",
            description="Write a color attribute showing the groups, each its own color", default=True,
        ),
        "color_attribute_name": text("color_attribute_name", name="Attribute", description="Name of the color attribute", default="IB Segments"),
        "show_colors": boolean(
            "show_colors", name="Show Colors",
            description="Make the color attribute the mesh's active and render color and show it in the viewport; "
            "off: the mesh's own active and render colors stay",
            default=True,
        ),
        "trust_preview": boolean(
            "trust_preview", name="Trust Preview",
            description="Write the temporary color attribute 'IB Map Trust': green where the vertex match is trusted, "
            "red where it is not",
            default=True,
        ),
        "stop_on_failure": boolean(
            "stop_on_failure", name="Stop at First Failure",
            description="Cancel the whole run when one target fails (off: report and skip it, transfer the others)",
            default=False,
        ),
        "mesh_source": enum(
            "mesh_source", name="Geometry",
            items=[
                ("BASE", "Base Mesh", "The mesh as stored, without modifiers"),
                ("EVALUATED", "Evaluated", "The mesh after modifiers (vertex count must not change)"),
            ],
            default="BASE",
        ),
    }


#: Names of the mirrored settings, in the order they are copied (the preset first).
MIRRORED = tuple(transfer_properties(False))


def is_mesh(_self, obj) -> bool:
    return obj.type == 'MESH'


class IB_PG_settings(bpy.types.PropertyGroup):
    """Everything the operators read; empty ``taus`` means the paper's 0.001, 0.005, 0.01."""

    __annotations__ = {
        **transfer_properties(False),
        "taus_index": IntProperty(name="Active Spread", default=0),
        "group_list_index": IntProperty(name="Active Chosen Group", default=0),
        "landmark_name": StringProperty(
            name="Landmark Name",
            description="Name for Mark Landmark: the selected vertex becomes the group prefix_name",
            default="head",
        ),
        "source_object": PointerProperty(
            type=bpy.types.Object, name="Source", poll=is_mesh,
            description="The mesh whose groups are transferred (empty: the active object, "
            "or in Weight Paint the other selected mesh)",
        ),
        "collection": PointerProperty(
            type=bpy.types.Collection, name="Target Collection",
            description="Every mesh in this collection is a target as well as the selected meshes",
        ),
    }


classes = (IB_PG_tau, IB_PG_group_choice, IB_PG_settings)

_register_classes, _unregister_classes = bpy.utils.register_classes_factory(classes)


def register():
    _register_classes()
    bpy.types.Scene.ib_settings = PointerProperty(type=IB_PG_settings)
    bpy.types.WindowManager.ib_last_report = StringProperty(
        name="Last Report",
        description="JSON report of the last Indicator Basis operator",
        default="",
    )
    bpy.types.WindowManager.ib_last_transfer = StringProperty(
        name="Last Transfer",
        description="JSON summary of the last transfer, per target, for the panel",
        default="",
    )


def unregister():
    del bpy.types.WindowManager.ib_last_transfer
    del bpy.types.WindowManager.ib_last_report
    del bpy.types.Scene.ib_settings
    _unregister_classes()
