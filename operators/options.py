"""The settings (``scene.ib_settings`` or an operator's own properties) read into plain records the core takes."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..ib_addon import InputError, Settings
from ..ib_addon.correspondence import IntrinsicOptions, MapOptions
from ..ib_addon.settings import DEFAULT_TAUS
from ..ib_addon.skin_weights import SkinOptions
from ..ib_addon.surface_transfer import SurfaceOptions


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
    extrinsic_refinement: str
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
        extrinsic_refinement=props.extrinsic_refinement.lower(),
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


def map_options(pairs: list[tuple[int, int]], options: Options) -> MapOptions:
    """The core's map options for one target.

    Landmarks go with every mode but identity, the alignment with spatial
    and automatic maps, the choices of automatic landmarks, of both
    directions, of the proxies and of the refinement by position with
    intrinsic and automatic maps.
    """
    landmarks = np.asarray(pairs, dtype=np.int64) if pairs and options.map_mode != "identity" else None
    align = options.alignment if options.map_mode in ("spatial", "auto") else "none"
    intrinsic = IntrinsicOptions()
    if options.map_mode in ("intrinsic", "auto"):
        intrinsic = IntrinsicOptions(
            automatic_landmarks=options.automatic_landmarks, both_directions=options.both_directions,
            proxy=options.proxy, extrinsic_refinement=options.extrinsic_refinement,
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
