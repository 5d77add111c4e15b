"""Which groups a run reads and writes: the source's groups, their names on a target, the checks before writing.

Nothing here changes the scene except :func:`record_outputs`, called when
the results are written.
"""

from __future__ import annotations

import fnmatch
import json

from ..ib_addon import InputError
from .bridge import recorded_colors
from .options import Options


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


def locked_outputs(obj, names: list[str]) -> list[str]:
    """The output names that are locked vertex groups of ``obj`` (Blender's lock: the group is never changed)."""
    return [name for name in names if (group := obj.vertex_groups.get(name)) is not None and group.lock_weight]


def check_outputs(obj, names: list[str], options: Options, *, leave_locked: bool = False) -> None:
    """Refuse to overwrite groups or attributes unless replacement was asked for.

    A locked output group is refused, unless ``leave_locked`` (the transfer:
    it leaves the group as it is and writes the others; refused only when
    every output group is locked).
    """
    if len(set(names)) != len(names):
        raise InputError("two output groups would get the same name")
    too_long = [name for name in names if len(name.encode()) > MAX_NAME_BYTES]
    if too_long:
        raise InputError(f"the group name {too_long[0]!r} is longer than Blender allows; shorten the suffix")
    locked = locked_outputs(obj, names)
    left = set(locked) if leave_locked else set()  # not written, so not replaced
    if not options.writes_into_existing:
        taken = [name for name in names if obj.vertex_groups.get(name) is not None and name not in left]
        if taken:
            how = ("enable Replace Existing, or turn off Keep Names to write them with the suffix" if options.keep_names
                   else "change the suffix or enable Replace Existing")
            raise InputError(f"{obj.name!r} already has the vertex group(s) {', '.join(map(repr, taken))}; {how}")
    if locked and (not leave_locked or len(locked) == len(names)):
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
