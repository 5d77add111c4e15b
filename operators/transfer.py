"""``object.ib_transfer_groups``: the source's vertex groups moved to one target or many.

Who is who follows Blender's conventions: in Object Mode the active mesh is
the source and the other selected meshes (and the meshes of the Target
Collection) are the targets; in Weight Paint Mode, as for Transfer Weights,
the selected mesh is the source and the active one, being painted, the
target. The Source field, when set, names the source in either mode.

The operator's own properties mirror ``scene.ib_settings``
(:func:`panels.properties.transfer_properties`): a run takes the scene's
values for every property not given, then stores the values it used in the
scene, so the Adjust Last Operation panel (F9) changes the last run and the
scene remembers it. A target that fails is reported and skipped while the
others are done, unless Stop at First Failure is on.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field

import numpy as np

import bpy
from bpy.props import BoolProperty, StringProperty

from ..ib_addon import InputError, transfer_groups
from ..ib_addon.colors import segment_colors
from ..ib_addon.correspondence import MapOptions
from ..ib_addon.weights import finish_weights
from ..panels.properties import MIRRORED, transfer_properties
from . import cache
from .bridge import MeshData, check_mesh_object, read_groups, read_mesh, show_in_viewports, write_color_attribute, write_groups
from .finishing import masked, mix
from .jobs import JobCancelled, JobOperator, Plan, error_message
from .options import (
    Options, check_outputs, copy_settings, deform_groups, group_names, landmark_pairs, map_options, read_options, record_outputs,
    source_armature, target_names,
)
from .targets import existing_weights, find_source, find_targets, mask_weights
from .trust import TRUST_ATTRIBUTE, trust_colors

#: Modes a target may be in: Object Mode, and Weight Paint for the mesh being painted.
TARGET_MODES = frozenset({'OBJECT', 'WEIGHT_PAINT'})


@dataclass
class TargetInput:
    mesh: MeshData
    map_options: MapOptions
    landmarks: list[str]
    existing: np.ndarray | None = None  # (n, g) the target's weights of the output groups, for the mix and the mask
    mask: np.ndarray | None = None  # (n,) the target mask's weights


@dataclass
class TargetOutcome:
    """What happened to one target: its results, or why it was skipped."""

    name: str
    report: dict | None = None
    weights: np.ndarray | None = None
    colors: np.ndarray | None = None
    trust: np.ndarray | None = None
    failure: str | None = None


@dataclass
class TargetSummary:
    """One line of the panel's Last Transfer: the outcome and the figures of the map."""

    target: str
    status: str  # "done" or "skipped"
    reason: str = ""
    map_mode: str = ""
    why: str = ""
    coverage: float | None = None
    stretch: float | None = None
    trusted: float | None = None
    received: float | None = None
    warnings: list[str] = field(default_factory=list)


MAP_WORDS = {
    "identity": "same vertices", "spatial": "matched by position", "surface": "the surface below",
    "intrinsic": "matched by shape", "p2p": "given map",
}


def auto_reason(report: dict) -> str:
    """Why Automatic chose its map (the core's :class:`~ib_addon.map_choice.MapChoice`), in words; '' when the
    map was chosen by hand. A garment's distance is in centimetres when the scene works in metres."""
    choice = report.get("choice", {})
    if choice.get("by") != "auto":
        return ""
    figures = report["map"].get("auto", {})
    if choice["mode"] == "surface" and isinstance(figures, dict) and "around_share" in figures and scene_in_metres():
        return (f"the target lies within {100 * figures['around_distance']:.1f} cm of the source "
                f"on {100 * figures['around_share']:.0f} % of its area")
    return str(choice.get("reason", ""))


def scene_in_metres() -> bool:
    scene = bpy.context.scene
    return scene.unit_settings.system == 'METRIC' and abs(scene.unit_settings.scale_length - 1.0) < 1e-9


def patches_words(size: int, piece_atoms: int = 0) -> str:
    pieces = f", {piece_atoms} of them small pieces" if piece_atoms else ""
    return f"{size} patches{pieces}"


def finished_weights(weights: np.ndarray, target: TargetInput, options: Options) -> np.ndarray:
    """The core's weights (already finished as skin weights by ``options.skin``) in the chosen mode, mixed
    with the target's and masked."""
    out = finish_weights(weights, options.weight_mode)
    if target.existing is not None:
        out = masked(target.existing, mix(target.existing, out, options.mix_mode, options.mix_factor), target.mask)
    return out


@dataclass
class TransferPlan(Plan):
    source: MeshData
    targets: list[TargetInput]
    names: list[str]
    outputs: list[str]
    groups: dict
    options: Options
    skipped: list[TargetOutcome] = field(default_factory=list)  # targets refused before the computation
    screen: object = None
    armature_name: str | None = None  # Copy Armature: the source's armature, attached to each written target

    def compute(self, progress):
        source_shape = cache.shape_for(self.source)
        outcomes = []
        count = len(self.targets)
        for i, target in enumerate(self.targets):
            name = target.mesh.object_name

            def target_progress(stage, fraction, i=i, name=name):
                progress(f"{name}: {stage}", (i + fraction) / count)

            try:
                result = transfer_groups(
                    source_shape,
                    cache.shape_for(target.mesh),
                    self.groups,
                    self.options.settings,
                    progress=target_progress,
                    map_options=target.map_options,
                    skin=self.options.skin,
                )
            except JobCancelled:
                raise
            except Exception as error:
                if self.options.stop_on_failure or (count == 1 and not self.skipped):
                    raise InputError(f"{name!r}: {error_message(error)}" if count > 1 else error_message(error)) from None
                outcomes.append(TargetOutcome(name, failure=error_message(error)))
                continue
            weights = finished_weights(result.weights, target, self.options)
            colors = segment_colors(weights) if self.options.color_attribute is not None else None
            trust = trust_colors(result.trust) if self.options.trust_preview and result.trust is not None else None
            outcomes.append(TargetOutcome(name, result.report, weights, colors, trust))
        return outcomes

    def target_again(self, target: TargetInput):
        """The target read before the computation, unchanged and still writable."""
        name, pointer = target.mesh.object_name, target.mesh.pointer
        obj = bpy.data.objects.get(name)
        if obj is None or (pointer and obj.as_pointer() != pointer):
            raise InputError(f"{name!r} was removed or renamed during the computation; nothing was changed")
        check_mesh_object(obj, writable=True, modes=TARGET_MODES)
        if len(obj.data.vertices) != target.mesh.vertex_count:
            raise InputError(f"{name!r} changed during the computation; nothing was changed")
        check_outputs(obj, self.outputs, self.options)
        return obj

    def armature_again(self):
        """The armature Copy Armature attaches, still there (None without Copy Armature)."""
        if self.armature_name is None:
            return None
        armature = bpy.data.objects.get(self.armature_name)
        if armature is None or armature.type != 'ARMATURE':
            raise InputError(f"the armature {self.armature_name!r} was removed during the computation; nothing was changed")
        return armature

    def write(self, obj, outcome: TargetOutcome, armature=None) -> None:
        options = self.options
        write_groups(obj, {name: outcome.weights[:, j] for j, name in enumerate(self.outputs)})
        record_outputs(obj, dict(zip(self.outputs, self.names)))
        if outcome.colors is not None:
            write_color_attribute(obj, options.color_attribute, outcome.colors, show=options.show_colors)
        if outcome.trust is not None:
            write_color_attribute(obj, TRUST_ATTRIBUTE, outcome.trust, show=False)
        if armature is not None:
            attach_armature(obj, armature)

    def apply(self, context, outcome):
        by_name = {t.mesh.object_name: t for t in self.targets}
        armature = self.armature_again()
        ready, skipped = [], list(self.skipped)
        for result in outcome:
            if result.failure is not None:
                skipped.append(result)
                continue
            try:
                ready.append((self.target_again(by_name[result.name]), result))
            except InputError as error:
                if self.options.stop_on_failure or len(self.targets) + len(self.skipped) == 1:
                    raise
                skipped.append(TargetOutcome(result.name, failure=str(error)))
        if not ready:
            raise InputError(failure_summary(skipped))
        lines, reports, summaries = [], {}, []
        for obj, result in ready:
            self.write(obj, result, armature)
            target = by_name[result.name]
            lines.append(('INFO', self.done_line(obj, target, result.report)))
            why = auto_reason(result.report)
            if why:
                lines.append(('INFO', f"Map {result.report['choice']['mode']}: {why}"))
            lines += [('WARNING', f"Warning ({obj.name}): {warning}") for warning in result.report.get("warnings", [])]
            reports[obj.name] = {**result.report, "landmarks": target.landmarks}
            summaries.append(self.summary(obj, result))
        for result in skipped:
            lines.append(('WARNING', f"{result.name!r} skipped: {result.failure}"))
            summaries.append(TargetSummary(result.name, "skipped", reason=result.failure))
        if len(ready) + len(skipped) > 1:
            lines.append(('INFO', f"Transferred to {len(ready)} of {len(ready) + len(skipped)} targets"
                          + (f"; skipped {', '.join(repr(r.name) for r in skipped)}" if skipped else "")))
        if self.options.show_colors and self.options.color_attribute is not None:
            show_in_viewports(self.screen)
        context.window_manager.ib_last_transfer = json.dumps(
            {"source": self.source.object_name, "targets": [asdict(s) for s in summaries]}
        )
        details = {
            "source": self.source.object_name,
            "outputs": dict(zip(self.names, self.outputs)),
            "targets": reports,
            "outcomes": {s.target: s.status if s.status == "done" else f"skipped: {s.reason}" for s in summaries},
        }
        return lines, details

    def done_line(self, obj, target: TargetInput, report: dict) -> str:
        automatic = report["map"].get("automatic_landmarks", 0)
        how = MAP_WORDS.get(report["map"]["mode"], report["map"]["mode"])
        if target.landmarks:
            how += f", {len(target.landmarks)} landmark(s)"
        elif automatic:
            how += f", {automatic} automatic landmark(s)"
        if report["map"].get("direction", {}).get("chosen") == "reverse":
            how += ", matched the other way round"
        trusted = report.get("trusted_share")
        trust = f", trusted on {100 * trusted:.0f} %" if trusted is not None else ""
        seconds = sum(report["seconds"].values())
        patches = f"; {patches_words(report['basis_size'], report.get('piece_atoms', 0))}" if report["basis_size"] else ""
        return (
            f"{obj.name!r}: {len(self.names)} group(s) from {self.source.object_name!r} ({how}{trust}{patches}; "
            f"{seconds:.2f} s)"
        )

    def summary(self, obj, result: TargetOutcome) -> TargetSummary:
        quality = result.report["map"]
        received = float(np.mean(result.weights.sum(axis=1) > 0)) if result.weights.size else 0.0
        return TargetSummary(
            obj.name, "done", map_mode=quality["mode"], why=auto_reason(result.report),
            coverage=quality.get("coverage"), stretch=quality.get("stretch"),
            trusted=result.report.get("trusted_share"), received=round(received, 4),
            warnings=list(result.report.get("warnings", [])),
        )


def failure_summary(skipped: list[TargetOutcome]) -> str:
    """The error of a run in which no target could be done."""
    if len(skipped) == 1:
        return skipped[0].failure
    return "no target could be done: " + "; ".join(f"{r.name!r}: {r.failure}" for r in skipped)


def attach_armature(obj, armature) -> None:
    """An Armature modifier to ``armature`` on ``obj`` (unless it has one already) and ``armature`` as its parent,
    the object staying where it is."""
    if not any(m.type == 'ARMATURE' and m.object == armature for m in obj.modifiers):
        modifier = obj.modifiers.new(name="Armature", type='ARMATURE')
        modifier.object = armature
    if obj.parent != armature:
        world = obj.matrix_world.copy()
        obj.parent = armature
        obj.matrix_parent_inverse = armature.matrix_world.inverted()
        obj.matrix_world = world


class OBJECT_OT_ib_transfer_groups(JobOperator, bpy.types.Operator):
    """Transfer vertex groups (skin weights, masks, segments) from the source mesh to the target meshes"""

    bl_idname = "object.ib_transfer_groups"
    bl_label = "Transfer Groups"
    bl_options = {'REGISTER', 'UNDO'}

    __annotations__ = {
        **transfer_properties(True),
        "source": StringProperty(
            name="Source", options={'SKIP_SAVE'},
            description="Name of the source mesh (empty: the active object, or in Weight Paint the other selected mesh)",
        ),
        "collection": StringProperty(
            name="Target Collection", options={'SKIP_SAVE'},
            description="Name of a collection whose meshes are targets as well",
        ),
        "show_basis": BoolProperty(name="Basis", description="Show the basis parameters", default=False, options={'SKIP_SAVE'}),
    }

    @classmethod
    def poll(cls, context):
        has_source = context.active_object is not None or context.scene.ib_settings.source_object is not None
        return cls.ready(has_source, "Make the source mesh the active object, or set the Source field")

    def take_scene_settings(self, context) -> None:
        """Properties not given (by the call, or by a preset given with it) take the scene's values."""
        scene = context.scene.ib_settings
        copy_settings(scene, self, [name for name in MIRRORED if not self.properties.is_property_set(name)])
        if not self.properties.is_property_set("source") and scene.source_object is not None:
            self.source = scene.source_object.name
        if not self.properties.is_property_set("collection") and scene.collection is not None:
            self.collection = scene.collection.name

    def remember(self, context) -> None:
        """The scene keeps the values of a run that finished (a failed run changes nothing)."""
        scene = context.scene.ib_settings
        copy_settings(self, scene, MIRRORED)
        source = bpy.data.objects.get(self.source) if self.source else None
        scene.source_object = source if source is not None and source.type == 'MESH' else None
        scene.collection = bpy.data.collections.get(self.collection) if self.collection else None

    def invoke(self, context, event):
        self.take_scene_settings(context)
        return super().invoke(context, event)

    def execute(self, context):
        self.take_scene_settings(context)
        return super().execute(context)

    def finish(self, context, plan, outcome):
        result = super().finish(context, plan, outcome)
        if result == {'FINISHED'}:
            self.remember(context)
        return result

    def prepare(self, context):
        options = read_options(self)
        source = find_source(context, self)
        check_mesh_object(source, writable=False)
        targets = find_targets(context, source, self.collection.strip())
        if not targets:
            raise InputError("select the target mesh(es), then the source mesh last so that it is active")
        names = group_names(source, options)
        if options.deform_only:
            names = deform_groups(source, names)
        armature_name = None
        if options.copy_armature:
            armature = source_armature(source)
            if armature is None:
                raise InputError(f"{source.name!r} has no armature (an Armature modifier or an armature parent) to copy")
            armature_name = armature.name
        outputs = target_names(names, options)
        depsgraph = context.evaluated_depsgraph_get()
        source_mesh = read_mesh(source, depsgraph, options.use_evaluated)
        inputs, skipped = [], []
        for obj in targets:
            try:
                inputs.append(self.target_input(obj, source, outputs, options, depsgraph))
            except InputError as error:
                if options.stop_on_failure or len(targets) == 1:
                    raise
                skipped.append(TargetOutcome(obj.name, failure=str(error)))
        if not inputs:
            raise InputError(failure_summary(skipped))
        return TransferPlan(
            source_mesh, inputs, names, outputs, read_groups(source, names), options, skipped, context.screen, armature_name
        )

    def target_input(self, obj, source, outputs, options: Options, depsgraph) -> TargetInput:
        check_mesh_object(obj, writable=True, modes=TARGET_MODES)
        if obj.data == source.data:
            raise InputError(f"{obj.name!r} shares its mesh data with the source {source.name!r}")
        check_outputs(obj, outputs, options)
        pairs, landmark_names = landmark_pairs(source, obj, read_groups, options)
        chosen = map_options(pairs, options)
        existing = mask = None
        if options.mask_group:
            mask = mask_weights(obj, options.mask_group)
        if options.mix_mode != "replace" or mask is not None:
            existing = existing_weights(obj, outputs)
        mesh = read_mesh(obj, depsgraph, options.use_evaluated)
        return TargetInput(mesh, chosen, landmark_names if chosen.landmarks is not None else [], existing, mask)

    def draw(self, context):
        from ..panels.drawing import draw_redo

        draw_redo(self.layout, self, context)


classes = (OBJECT_OT_ib_transfer_groups,)
register, unregister = bpy.utils.register_classes_factory(classes)
