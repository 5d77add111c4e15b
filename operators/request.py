"""The scene read once into one typed request for a transfer: meshes, groups, landmarks, locks and options.

:func:`read_transfer_request` is the only place where the transfer reads
Blender before its computation. It validates as it reads (an ``InputError``
with a clear message for bad input), and what it returns holds arrays and
plain values only, so the computation never touches ``bpy``. A target that
cannot be read is refused with its reason (kept in the request) while the
others go on, unless Stop at First Failure is on or it is the only target.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np

from ..ib_addon import InputError
from ..ib_addon.correspondence import MapOptions
from ..ib_addon.correspondence.landmarks import landmarks_from_groups
from .bridge import MeshData, check_mesh_object, read_groups, read_mesh
from .groups import check_outputs, deform_groups, group_names, is_landmark, locked_outputs, source_armature, target_names
from .options import Options, map_options, read_options
from .targets import existing_weights, find_source, find_targets, mask_weights

#: Modes a target may be in: Object Mode, and Weight Paint for the mesh being painted.
TARGET_MODES = frozenset({'OBJECT', 'WEIGHT_PAINT'})


@dataclass(frozen=True, eq=False)
class LockedGroups:
    """A target's locked vertex groups that a transfer leaves exactly as they are.

    ``left`` are output names locked on the target: they are not written.
    ``counted`` are the locked skin-weight groups (``left`` first, then the
    target's other locked groups named as :func:`skin_group_names` says),
    with their weights (n × len(counted)):
    where the rows are normalized, the transferred weights fill what these
    leave, ``1 - Σ locked``.
    """

    left: tuple[str, ...] = ()
    counted: tuple[str, ...] = ()
    weights: np.ndarray | None = None


@dataclass(frozen=True, eq=False)
class TargetRequest:
    """One target as read: its mesh, its map options, and what the finishing reads from it."""

    mesh: MeshData
    map_options: MapOptions
    landmarks: tuple[str, ...]  # the landmark groups paired with the source's, used by the map
    existing: np.ndarray | None = None  # (n, g) the target's weights of the output groups, for the mix and the mask
    mask: np.ndarray | None = None  # (n,) the target mask's weights
    locked: LockedGroups = LockedGroups()

    @property
    def name(self) -> str:
        return self.mesh.object_name


@dataclass(frozen=True)
class Refusal:
    """A target left out before the computation, and why."""

    name: str
    reason: str


@dataclass(frozen=True, eq=False)
class TransferRequest:
    """Everything a transfer needs, read from the scene once."""

    source: MeshData
    names: tuple[str, ...]  # the source's groups transferred
    outputs: tuple[str, ...]  # their names on each target
    groups: Mapping[str, np.ndarray]  # the source's weights of ``names``
    targets: tuple[TargetRequest, ...]
    refused: tuple[Refusal, ...]
    options: Options
    armature_name: str | None = None  # Copy Armature: the source's armature, attached to each written target


def landmark_pairs(source, target, options: Options) -> tuple[list[tuple[int, int]], list[str]]:
    """``(source_vertex, target_vertex)`` per landmark group present on both meshes, and their names."""
    if not options.use_landmarks or not options.landmark_prefix:
        return [], []
    names_on_target = {group.name for group in target.vertex_groups}
    names = [g.name for g in source.vertex_groups if is_landmark(g.name, options) and g.name in names_on_target]
    if not names:
        return [], []
    pairs = landmarks_from_groups(read_groups(source, names), read_groups(target, names), options.landmark_prefix)
    return [(int(a), int(b)) for a, b in pairs], sorted(names)


def skin_group_names(source) -> frozenset[str]:
    """The names a target's locked group counts under as a skin weight: the deforming bones of the source's
    armature, or without one the source's vertex groups. Another locked group (a mask, a pin group) is
    neither changed nor counted."""
    armature = source_armature(source)
    if armature is not None:
        return frozenset(bone.name for bone in armature.data.bones if bone.use_deform)
    return frozenset(group.name for group in source.vertex_groups)


def read_locked(obj, outputs: tuple[str, ...], skin_names: frozenset[str]) -> LockedGroups:
    """The target's locked output groups, and every locked skin-weight group with its weights."""
    left = tuple(locked_outputs(obj, list(outputs)))
    others = tuple(g.name for g in obj.vertex_groups if g.lock_weight and g.name in skin_names and g.name not in outputs)
    counted = left + others
    if not counted:
        return LockedGroups()
    values = read_groups(obj, list(counted))
    return LockedGroups(left, counted, np.stack([values[name] for name in counted], axis=1))


def read_target(obj, source, outputs: tuple[str, ...], options: Options, depsgraph,
                skin_names: frozenset[str] = frozenset()) -> TargetRequest:
    """One target: checked, its landmarks paired, its groups the finishing needs read, its mesh read."""
    check_mesh_object(obj, writable=True, modes=TARGET_MODES)
    if obj.data == source.data:
        raise InputError(f"{obj.name!r} shares its mesh data with the source {source.name!r}")
    check_outputs(obj, list(outputs), options, leave_locked=True)
    pairs, landmark_names = landmark_pairs(source, obj, options)
    chosen = map_options(pairs, options)
    existing = mask = None
    if options.mask_group:
        mask = mask_weights(obj, options.mask_group)
    if options.mix_mode != "replace" or mask is not None:
        existing = existing_weights(obj, list(outputs))
    locked = read_locked(obj, outputs, skin_names)
    mesh = read_mesh(obj, depsgraph, options.use_evaluated)
    return TargetRequest(mesh, chosen, tuple(landmark_names) if chosen.landmarks is not None else (), existing, mask, locked)


def armature_to_copy(source, options: Options) -> str | None:
    """The name of the source's armature when Copy Armature is on (InputError when it has none)."""
    if not options.copy_armature:
        return None
    armature = source_armature(source)
    if armature is None:
        raise InputError(f"{source.name!r} has no armature (an Armature modifier or an armature parent) to copy")
    return armature.name


def read_transfer_request(context, props) -> TransferRequest:
    """The transfer's request from ``context`` and ``props`` (the operator's properties, or anything like them).

    Order: the settings; the source (Source field, Weight Paint convention,
    the active object); the targets (selection and Target Collection); the
    source's groups and their output names; the armature to copy; then the
    source's mesh and each target. A target that fails its checks is
    refused with its reason; the run fails when every target is.
    """
    options = read_options(props)
    source = find_source(context, props)
    check_mesh_object(source, writable=False)
    objects = find_targets(context, source, props.collection.strip())
    if not objects:
        raise InputError("select the target mesh(es), then the source mesh last so that it is active")
    names = group_names(source, options)
    if options.deform_only:
        names = deform_groups(source, names)
    armature_name = armature_to_copy(source, options)
    outputs = tuple(target_names(names, options))
    depsgraph = context.evaluated_depsgraph_get()
    source_mesh = read_mesh(source, depsgraph, options.use_evaluated)
    skin_names = skin_group_names(source)
    targets, refused = [], []
    for obj in objects:
        try:
            targets.append(read_target(obj, source, outputs, options, depsgraph, skin_names))
        except InputError as error:
            if options.stop_on_failure or len(objects) == 1:
                raise
            refused.append(Refusal(obj.name, str(error)))
    if not targets:
        raise InputError(failure_summary(refused))
    return TransferRequest(
        source_mesh, tuple(names), outputs, read_groups(source, names), tuple(targets), tuple(refused), options,
        armature_name,
    )


def failure_summary(refused) -> str:
    """The error of a run in which no target could be done (``refused``: records with ``name`` and ``reason``)."""
    if len(refused) == 1:
        return refused[0].reason
    return "no target could be done: " + "; ".join(f"{r.name!r}: {r.reason}" for r in refused)
