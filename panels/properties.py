"""The add-on's settings: ``scene.ib_settings`` and ``window_manager.ib_last_report``."""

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

from ..ib_addon.correspondence import MAP_MODES, IntrinsicOptions

#: The core's defaults, whose size thresholds the Auto choices name.
MAP_DEFAULTS = IntrinsicOptions()
from ..ib_addon.settings import DEFAULT_GAMMA, DEFAULT_K, DEFAULT_MAX_SAMPLES, DEFAULT_RHO, DEFAULT_SAMPLE_RATIO
from ..ib_addon.surface_transfer import DEFAULT_ANGLE, DEFAULT_DISTANCE

MAP_MODE_ITEMS = [
    ("AUTO", "Automatic", "Choose the map from the meshes: identity when the topology matches, else spatial or intrinsic"),
    ("IDENTITY", "Identity", "Same vertex count and order (for example a posed or sculpted copy)"),
    ("SPATIAL", "Spatial", "Match vertices by position in world space (meshes overlap, connectivity may differ)"),
    ("SURFACE", "Surface", "A target around part of the source (garment, accessory, body part, partial scan): closest points "
     "accepted by distance and normal angle, the rest inpainted"),
    ("INTRINSIC", "Intrinsic", "Match the shapes' intrinsic geometry (different poses and connectivity)"),
]


def switch_property(name: str, description: str, limit: int, auto: str, on: str, off: str, above: bool = False):
    """An Auto/On/Off choice of the intrinsic map (default Auto: on for meshes up to ``limit`` vertices, or above it)."""
    reach = "above" if above else "up to"
    return EnumProperty(
        name=name,
        items=[("AUTO", "Auto", f"On for meshes {reach} {limit // 1000}K vertices: {auto}"), ("ON", "On", on), ("OFF", "Off", off)],
        default="AUTO",
        description=description,
    )


def default_map_mode() -> str:
    """``AUTO`` when the core offers it, else ``IDENTITY``."""
    return "AUTO" if "auto" in MAP_MODES else "IDENTITY"


class IB_PG_tau(bpy.types.PropertyGroup):
    """One spread τ of the spectral Gaussians."""

    value: FloatProperty(
        name="τ",
        description="Spread of a spectral Gaussian (eq. 6); must be > 0",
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


class IB_PG_settings(bpy.types.PropertyGroup):
    """Everything the operators read; empty ``taus`` means the paper's 0.001, 0.005, 0.01."""

    # Basis.
    taus: CollectionProperty(type=IB_PG_tau, name="τ Values")
    taus_index: IntProperty(name="Active τ", default=0)
    gamma: FloatProperty(
        name="γ",
        description="Binarisation threshold of the normalised Gaussians, in (0, 1)",
        default=DEFAULT_GAMMA,
        soft_min=0.05,
        soft_max=0.95,
    )
    sample_ratio: FloatProperty(
        name="Sample Ratio",
        description="Share of vertices used as Gaussian centres (farthest-point samples), in (0, 1]",
        default=DEFAULT_SAMPLE_RATIO,
        soft_min=0.005,
        soft_max=0.5,
        precision=3,
    )
    max_samples: IntProperty(
        name="Max Samples",
        description="At most this many Gaussian centres, for large meshes (0: no limit, the paper's rule)",
        default=DEFAULT_MAX_SAMPLES,
        min=0,
        soft_max=10000,
    )
    k_source: IntProperty(
        name="k Source",
        description="Eigenpairs of the source's Laplace–Beltrami operator",
        default=DEFAULT_K,
        min=2,
        soft_max=300,
    )
    k_target: IntProperty(
        name="k Target",
        description="Eigenpairs of each target's Laplace–Beltrami operator",
        default=DEFAULT_K,
        min=2,
        soft_max=300,
    )
    coefficients: EnumProperty(
        name="Coefficients",
        items=[
            ("SPARSE", "Sparse (Batch-OMP)", "Few basis functions per group (eq. 9)"),
            ("LSTSQ", "Least Squares", "Minimum-norm least squares (eq. 8)"),
        ],
        default="SPARSE",
    )
    rho: FloatProperty(
        name="ρ",
        description="Price of one basis function in the sparse coding (eq. 9); larger means sparser",
        default=DEFAULT_RHO,
        min=0.0,
        soft_max=5.0,
    )
    seed: IntProperty(name="Seed", description="Seed of the first farthest-point sample", default=0, min=0)

    # Map.
    map_mode: EnumProperty(name="Map", items=MAP_MODE_ITEMS, default=default_map_mode())
    alignment: EnumProperty(
        name="Alignment",
        items=[
            ("NONE", "None", "Use the meshes where they are"),
            ("RIGID", "Rigid", "First move the target onto the source by rotation and translation (ICP)"),
            ("SIMILARITY", "Similarity", "Like Rigid, with a uniform scale as well"),
        ],
        default="NONE",
        description="Alignment before the spatial map",
    )
    swap_sides: BoolProperty(
        name="Swap Sides",
        description="Swap left and right where the meshes' placement says the intrinsic map mirrored them "
        "(the parts a mirror warning names, or the whole map)",
        default=False,
    )
    use_landmarks: BoolProperty(
        name="Landmarks",
        description="Use vertex groups named with the landmark prefix, matched by name between the meshes",
        default=True,
    )
    landmark_prefix: StringProperty(
        name="Landmark Prefix",
        description="Vertex groups whose name starts with this mark one landmark each (its strongest vertex)",
        default="landmark",
    )
    automatic_landmarks: switch_property(
        "Automatic Landmarks",
        "Without landmark groups, the intrinsic map finds landmarks of its own at the meshes' extremities",
        MAP_DEFAULTS.automatic_landmark_vertices,
        auto="pair the meshes' extremities (head, hands, feet) through a first intrinsic map, "
        "then map again with them as landmarks (always, on the coarse copies, where Proxies are used)",
        on="At any size (it doubles the intrinsic map's time)",
        off="One intrinsic map, without automatic landmarks",
    )
    both_directions: switch_property(
        "Both Directions",
        "The intrinsic map is also estimated the other way round, and the better of the two is used",
        MAP_DEFAULTS.both_directions_vertices,
        auto="also map the target onto the source and use the inverse of that map when it keeps distances "
        "on the surface clearly better (catches swapped limbs; always, on the coarse copies, where Proxies are used)",
        on="At any size (it doubles the intrinsic map's time again)",
        off="Only the map from the target onto the source",
    )
    proxy: switch_property(
        "Proxies",
        "The intrinsic map is estimated on coarse copies of the meshes (about 15K vertices), then refined on the meshes",
        MAP_DEFAULTS.proxy_above_vertices,
        auto="the coarse copies get the automatic landmarks and both directions, in about 0.6 of the time "
        "these take on the meshes",
        on="Whenever a mesh has more vertices than a coarse copy",
        off="The intrinsic map on the meshes themselves",
        above=True,
    )
    surface_distance: FloatProperty(
        name="Distance",
        description="Surface transfer: accept a closest point within this share of the source's bounding-box diagonal",
        default=DEFAULT_DISTANCE, min=0.0001, soft_max=0.5, precision=3,
    )
    surface_angle: FloatProperty(
        name="Normal Angle",
        description="Surface transfer: accept a closest point whose normal is within this many degrees of the vertex's",
        default=DEFAULT_ANGLE, min=0.1, max=180.0,
    )
    flipped_normals: BoolProperty(
        name="Turn Back Flipped Pieces",
        description="Surface transfer: a target piece wound the other way round has its normals turned back first",
        default=True,
    )
    smoothing: IntProperty(
        name="Smoothing", description="Surface transfer: smoothing passes over the inpainted vertices", default=0, min=0, soft_max=20,
    )

    # Skin weights.
    keep_names: BoolProperty(
        name="Keep Names",
        description="Write the groups under the source's names, without the suffix, replacing groups of those names",
        default=False,
    )
    deform_only: BoolProperty(
        name="Deform Bones Only",
        description="With an armature on the source, transfer only the groups of its deforming bones",
        default=False,
    )
    copy_armature: BoolProperty(
        name="Copy Armature",
        description="Give each target the source's Armature modifier (same armature object) and its parent",
        default=False,
    )
    partition: EnumProperty(
        name="Partition of Unity",
        items=[
            ("AUTO", "Auto", "Keep it when the source's groups sum to one at every vertex"),
            ("ON", "On", "The source's groups are skin weights: every target vertex's weights sum to one"),
            ("OFF", "Off", "Leave the rows as they come"),
        ],
        default="AUTO",
    )
    normalize: BoolProperty(name="Normalize", description="Make every target vertex's weights sum to one", default=False)
    limit_total: IntProperty(
        name="Limit Total", description="At most this many groups per vertex, the strongest (0: no limit; 4 for game engines)",
        default=0, min=0, soft_max=8,
    )
    clean: FloatProperty(name="Clean", description="Drop weights below this", default=0.0, min=0.0, max=0.99, precision=3)
    landmark_name: StringProperty(
        name="Landmark Name",
        description="Name for Mark Landmark: the selected vertex becomes the group prefix_name",
        default="head",
    )

    # Groups.
    group_selection: EnumProperty(
        name="Groups",
        items=[
            ("ALL", "All", "Every vertex group except landmarks and earlier results (names ending in the suffix, approximations)"),
            ("LIST", "Chosen", "The groups ticked in the list"),
            ("FILTER", "Filter", "Groups whose name matches a pattern (* and ? wildcards), except landmarks and earlier results"),
        ],
        default="ALL",
    )
    group_list: CollectionProperty(type=IB_PG_group_choice, name="Chosen Groups")
    group_list_index: IntProperty(name="Active Chosen Group", default=0)
    group_filter: StringProperty(
        name="Filter", description="Pattern matched against group names, e.g. *.L or upperarm*", default="*"
    )

    # Output.
    output_suffix: StringProperty(
        name="Suffix", description="Appended to each group's name to name the result", default="_ib"
    )
    replace_existing: BoolProperty(
        name="Replace Existing",
        description="Overwrite vertex groups and the color attribute that already exist with the output names",
        default=False,
    )
    output_rule: EnumProperty(
        name="Output Rule",
        description="How a transfer makes the target's weights from the transferred basis and the point map",
        items=[
            ("HYBRID", "Hybrid", "The point map's pull-back where the map is continuous, the indicator basis where it tears"),
            ("IB", "Indicator Basis", "The paper's rule alone: the source coefficients on the transferred basis (eq. 13)"),
            ("POINTMAP", "Point Map", "The source weights pulled back through the point map alone"),
        ],
        default="HYBRID",
    )
    weight_mode: EnumProperty(
        name="Weights",
        items=[
            ("SOFT", "Soft", "Weights in [0, 1]"),
            ("HARD", "Hard", "1 where the weight is at least 0.5, else 0"),
            ("PARTITION", "Partition", "Each vertex goes to its strongest group only"),
        ],
        default="SOFT",
    )
    use_color_attribute: BoolProperty(
        name="Color Attribute",
        description="Write a point color attribute showing the segments, each group its own color",
        default=True,
    )
    color_attribute_name: StringProperty(
        name="Attribute", description="Name of the color attribute", default="IB Segments"
    )
    mesh_source: EnumProperty(
        name="Geometry",
        items=[
            ("BASE", "Base Mesh", "The mesh as stored, without modifiers"),
            ("EVALUATED", "Evaluated", "The mesh after modifiers (vertex count must not change)"),
        ],
        default="BASE",
    )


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


def unregister():
    del bpy.types.WindowManager.ib_last_report
    del bpy.types.Scene.ib_settings
    _unregister_classes()
