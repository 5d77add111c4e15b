"""The scene's settings read into plain values the core takes, and checks on names."""

from __future__ import annotations

import fnmatch
import json
from dataclasses import dataclass

import numpy as np

from ..ib_addon import InputError, Settings
from ..ib_addon.correspondence import IntrinsicOptions, MapOptions
from ..ib_addon.correspondence.landmarks import landmarks_from_groups
from ..ib_addon.settings import DEFAULT_TAUS
from ..ib_addon.skin_weights import SkinOptions
from ..ib_addon.surface_transfer import SurfaceOptions
from .bridge import recorded_colors


@dataclass(frozen=True)
class Options:
    """What an operator needs from ``scene.ib_settings``, detached from Blender."""

    settings: Settings
    map_mode: str
    alignment: str
    use_landmarks: bool
    landmark_prefix: str
    automatic_landmarks: str
    both_directions: str
    proxy: str
    group_selection: str
    chosen_groups: tuple[str, ...]
    group_filter: str
    suffix: str
    replace: bool
    weight_mode: str
    color_attribute: str | None
    use_evaluated: bool
    surface: SurfaceOptions = SurfaceOptions()
    skin: SkinOptions = SkinOptions()
    keep_names: bool = False
    deform_only: bool = False
    copy_armature: bool = False
    swap_sides: bool = False
    show_colors: bool = True
    mix_mode: str = "replace"
    mix_factor: float = 1.0
    mask_group: str = ""
    trust_preview: bool = False
    stop_on_failure: bool = False

    @property
    def writes_into_existing(self) -> bool:
        """Existing output groups are inputs of the mix (or kept outside the mask), so they may be there."""
        return self.replace or self.mix_mode != "replace" or bool(self.mask_group)


def typed(value: float) -> float:
    """A float property's value as typed: Blender stores float32, so 0.005 reads
    back as 0.004999999888; seven significant digits give 0.005 again, and the
    same parameters as on the command line."""
    return float(f"{value:.7g}")


def taus_of(props) -> tuple[float, ...]:
    """The τ list; an empty list means the paper's values."""
    return tuple(typed(item.value) for item in props.taus) or DEFAULT_TAUS


def read_options(props) -> Options:
    """Validate the settings (``Settings`` raises InputError for values out of range)."""
    settings = Settings(
        k=props.k_source,
        k_target=props.k_target,
        taus=taus_of(props),
        gamma=typed(props.gamma),
        sample_ratio=typed(props.sample_ratio),
        max_samples=props.max_samples,
        coefficients=props.coefficients.lower(),
        rho=typed(props.rho),
        seed=props.seed,
        output_rule=props.output_rule.lower(),
    )
    if props.use_color_attribute and not props.color_attribute_name.strip():
        raise InputError("the color attribute needs a name")
    return Options(
        settings=settings,
        map_mode=props.map_mode.lower(),
        alignment=props.alignment.lower(),
        use_landmarks=props.use_landmarks,
        landmark_prefix=props.landmark_prefix,
        automatic_landmarks=props.automatic_landmarks.lower(),
        both_directions=props.both_directions.lower(),
        proxy=props.proxy.lower(),
        group_selection=props.group_selection,
        chosen_groups=tuple(item.name for item in props.group_list if item.use),
        group_filter=props.group_filter,
        suffix=props.output_suffix,
        replace=props.replace_existing,
        weight_mode=props.weight_mode.lower(),
        color_attribute=props.color_attribute_name if props.use_color_attribute else None,
        use_evaluated=props.mesh_source == 'EVALUATED',
        surface=SurfaceOptions(distance=typed(props.surface_distance), angle=typed(props.surface_angle),
                               flipped_normals=props.flipped_normals, smoothing=props.smoothing),
        skin=SkinOptions(partition=props.partition.lower(), normalize=props.normalize, limit_total=props.limit_total,
                         clean=typed(props.clean)),
        keep_names=props.keep_names,
        deform_only=props.deform_only,
        copy_armature=props.copy_armature,
        swap_sides=bool(getattr(props, "swap_sides", False)),
        show_colors=props.show_colors,
        mix_mode=props.mix_mode.lower(),
        mix_factor=typed(props.mix_factor),
        mask_group=props.mask_group.strip(),
        trust_preview=props.trust_preview,
        stop_on_failure=props.stop_on_failure,
    )


def is_landmark(name: str, options: Options) -> bool:
    return bool(options.landmark_prefix) and name.startswith(options.landmark_prefix)


#: Longest vertex group name Blender keeps, in bytes.
MAX_NAME_BYTES = 63

#: Object custom property: JSON ``{output group: input group}`` of the groups this add-on wrote.
OUTPUTS_PROPERTY = "ib_outputs"


def recorded_outputs(obj) -> dict[str, str]:
    try:
        data = json.loads(obj.get(OUTPUTS_PROPERTY, "{}"))
    except (TypeError, ValueError):
        return {}
    if not isinstance(data, dict):
        return {}
    return {k: v for k, v in data.items() if isinstance(k, str) and isinstance(v, str)}


def record_outputs(obj, sources: dict[str, str]) -> None:
    """Remember which group each written group came from."""
    obj[OUTPUTS_PROPERTY] = json.dumps({**recorded_outputs(obj), **sources})


def earlier_results(obj) -> set[str]:
    """Groups this add-on wrote from another group that the object still has (e.g. approximations)."""
    names = {group.name for group in obj.vertex_groups}
    return {out for out, source in recorded_outputs(obj).items() if out != source and source in names}


def group_names(obj, options: Options) -> list[str]:
    """The source groups to process, in the object's order.

    ``ALL`` and ``FILTER`` leave out landmarks and earlier results (names
    ending in the suffix, and groups this add-on derived from another group
    of the same object); ``FILTER`` then keeps the names matching the
    pattern. ``LIST`` takes the ticked names, each of
    which must exist.
    """
    names = [group.name for group in obj.vertex_groups]
    if not names:
        raise InputError(f"{obj.name!r} has no vertex groups")
    if options.group_selection == 'LIST':
        if not options.chosen_groups:
            raise InputError("no groups are ticked in the chosen list")
        missing = [name for name in options.chosen_groups if name not in names]
        if missing:
            raise InputError(f"{obj.name!r} has no vertex group named {', '.join(map(repr, missing))}")
        landmarks = [name for name in options.chosen_groups if is_landmark(name, options)]
        if landmarks:
            raise InputError(
                f"{landmarks[0]!r} is a landmark group (its name starts with {options.landmark_prefix!r}): "
                "landmarks pair points between the meshes and are not transferred; untick it"
            )
        chosen = set(options.chosen_groups)
        return [name for name in names if name in chosen]
    earlier = earlier_results(obj)
    candidates = [
        name
        for name in names
        if not is_landmark(name, options)
        and name not in earlier
        and not (options.suffix and name.endswith(options.suffix))
    ]
    if options.group_selection == 'FILTER':
        candidates = [name for name in candidates if fnmatch.fnmatchcase(name, options.group_filter)]
        if not candidates:
            raise InputError(f"no vertex group of {obj.name!r} matches {options.group_filter!r}")
    if not candidates:
        raise InputError(f"{obj.name!r} has no vertex groups to process (only landmarks or earlier results)")
    return candidates


def output_names(names: list[str], options: Options) -> list[str]:
    """The source's names with the suffix, or as they are with Keep Names."""
    return list(names) if options.keep_names else [name + options.suffix for name in names]


def source_armature(obj):
    """The armature object of the source's first Armature modifier, else of its armature parent, else None."""
    for modifier in obj.modifiers:
        if modifier.type == 'ARMATURE' and modifier.object is not None:
            return modifier.object
    parent = obj.parent
    return parent if parent is not None and parent.type == 'ARMATURE' else None


def deform_groups(obj, names: list[str]) -> list[str]:
    """The groups named after the deforming bones of the source's armature (InputError without one)."""
    armature = source_armature(obj)
    if armature is None:
        raise InputError(f"{obj.name!r} has no armature (an Armature modifier or an armature parent): Deform Bones Only needs one")
    deform = {bone.name for bone in armature.data.bones if bone.use_deform}
    kept = [name for name in names if name in deform]
    if not kept:
        raise InputError(f"no vertex group of {obj.name!r} is named after a deforming bone of {armature.name!r}")
    return kept


def target_names(names: list[str], options: Options) -> list[str]:
    """Each transferred group's name on a target: the source's name with Keep Names, else with the suffix."""
    if options.keep_names:
        return list(names)
    if not options.suffix:
        raise InputError("the suffix is empty: set one, or turn on Keep Names")
    return output_names(names, options)


def check_outputs(obj, names: list[str], options: Options) -> None:
    """Refuse to overwrite groups or attributes unless replacement was asked for."""
    if len(set(names)) != len(names):
        raise InputError("two output groups would get the same name")
    too_long = [name for name in names if len(name.encode()) > MAX_NAME_BYTES]
    if too_long:
        raise InputError(f"the group name {too_long[0]!r} is longer than Blender allows; shorten the suffix")
    existing = [obj.vertex_groups.get(name) for name in names]
    if not options.writes_into_existing:
        taken = [group.name for group in existing if group is not None]
        if taken:
            raise InputError(
                f"{obj.name!r} already has the vertex group(s) {', '.join(map(repr, taken))}; "
                "change the suffix or enable Replace Existing"
            )
    locked = [group.name for group in existing if group is not None and group.lock_weight]
    if locked:
        raise InputError(
            f"the vertex group(s) {', '.join(map(repr, locked))} of {obj.name!r} are locked; "
            "unlock them or change the suffix"
        )
    name = options.color_attribute
    if name is not None:
        if len(name.encode()) > MAX_NAME_BYTES:
            raise InputError(f"the color attribute name {name!r} is longer than Blender allows; shorten it")
        if name in names or obj.vertex_groups.get(name) is not None:
            raise InputError(
                f"the color attribute name {name!r} is also the name of a vertex group of {obj.name!r}; "
                "Blender keeps one namespace for both: rename the color attribute"
            )
        existing = obj.data.attributes.get(name)
        if existing is not None:
            if not options.replace and name not in recorded_colors(obj):
                raise InputError(
                    f"{obj.name!r} already has an attribute {name!r}; rename it or enable Replace Existing"
                )
            if obj.data.color_attributes.get(name) is None:
                raise InputError(f"{obj.name!r} has an attribute {name!r} that is not a color attribute")


def landmark_pairs(source, target, read_groups, options: Options) -> tuple[list[tuple[int, int]], list[str]]:
    """``(source_vertex, target_vertex)`` per landmark group present on both meshes, and their names."""
    if not options.use_landmarks or not options.landmark_prefix:
        return [], []
    target_names = {group.name for group in target.vertex_groups}
    names = [g.name for g in source.vertex_groups if is_landmark(g.name, options) and g.name in target_names]
    if not names:
        return [], []
    pairs = landmarks_from_groups(read_groups(source, names), read_groups(target, names), options.landmark_prefix)
    return [(int(a), int(b)) for a, b in pairs], sorted(names)


def map_options(pairs: list[tuple[int, int]], options: Options) -> MapOptions:
    """The core's map options for one target.

    Landmarks go with every mode but identity, the alignment with spatial
    and automatic maps, the choices of automatic landmarks and of both
    directions and of the proxies with intrinsic and automatic maps.
    """
    landmarks = np.asarray(pairs, dtype=np.int64) if pairs and options.map_mode != "identity" else None
    align = options.alignment if options.map_mode in ("spatial", "auto") else "none"
    intrinsic = IntrinsicOptions()
    if options.map_mode in ("intrinsic", "auto"):
        intrinsic = IntrinsicOptions(
            automatic_landmarks=options.automatic_landmarks, both_directions=options.both_directions,
            proxy=options.proxy,
        )
    surface = options.surface if options.map_mode in ("surface", "auto") else None
    swap_sides = options.swap_sides and options.map_mode in ("intrinsic", "auto")
    return MapOptions(
        options.map_mode, landmarks=landmarks, align=align, intrinsic=intrinsic, surface=surface, swap_sides=swap_sides
    )


def copy_settings(source, target, names) -> None:
    """Copy the settings ``names`` from ``source`` to ``target`` (the scene's settings or an operator's properties).

    The preset is copied first and without applying it, so the values that
    follow are the ones copied; collections are copied item by item.
    """
    from ..panels.presets import applying

    with applying():
        for name in names:
            value = getattr(source, name)
            if isinstance(value, bpy_collection_type()):
                items = getattr(target, name)
                items.clear()
                for item in value:
                    copy = items.add()
                    for key in item.bl_rna.properties.keys():
                        if key != "rna_type" and not item.bl_rna.properties[key].is_readonly:
                            setattr(copy, key, getattr(item, key))
            else:
                setattr(target, name, value)


def bpy_collection_type():
    import bpy

    return bpy.types.bpy_prop_collection
