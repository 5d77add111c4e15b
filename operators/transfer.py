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
from ..ib_addon.weights import finish_weights
from ..panels.presets import PRESET_SETTINGS, applying, apply_preset, preset_source, rigged_source
from ..panels.properties import MIRRORED, transfer_properties
from . import cache
from .bridge import check_mesh_object, show_in_viewports, write_color_attribute, write_groups
from .finishing import masked, mix, normalized_around_locked
from .groups import check_outputs, locked_outputs, record_outputs
from .jobs import JobCancelled, JobOperator, Plan, error_message
from .options import copy_settings
from .request import TARGET_MODES, TargetRequest, TransferRequest, failure_summary, read_target, read_transfer_request
from .trust import TRUST_ATTRIBUTE, trust_colors


@dataclass
class TargetOutcome:
    """What happened to one target: its results, or why it was skipped."""

    name: str
    report: dict | None = None
    weights: np.ndarray | None = None
    colors: np.ndarray | None = None
    trust: np.ndarray | None = None
    failure: str | None = None

    @property
    def reason(self) -> str | None:
        return self.failure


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
    locked: list[str] = field(default_factory=list)  # locked output groups left as they were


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
        covers = f" and covers {100 * figures['covered_share']:.0f} % of the source" if "covered_share" in figures else ""
        return (f"the target lies within {100 * figures['around_distance']:.1f} cm of the source "
                f"on {100 * figures['around_share']:.0f} % of its area{covers}")
    return str(choice.get("reason", ""))


def scene_in_metres() -> bool:
    scene = bpy.context.scene
    return scene.unit_settings.system == 'METRIC' and abs(scene.unit_settings.scale_length - 1.0) < 1e-9


def patches_words(size: int, piece_atoms: int = 0) -> str:
    pieces = f", {piece_atoms} of them small pieces" if piece_atoms else ""
    return f"{size} patches{pieces}"


def finished_weights(weights: np.ndarray, target: TargetRequest, request: TransferRequest, normalized: bool) -> np.ndarray:
    """The core's weights (already finished as skin weights by ``options.skin``) renormalized around the target's
    locked groups where the rows are normalized, in the chosen mode, mixed with the target's and masked."""
    options = request.options
    out = weights
    if normalized and target.locked.counted:
        out = normalized_around_locked(out, request.outputs, target.locked, options.skin)
    out = finish_weights(out, options.weight_mode)
    if target.existing is not None:
        out = masked(target.existing, mix(target.existing, out, options.mix_mode, options.mix_factor), target.mask)
    return out


@dataclass
class TransferRun:
    """What a transfer did, gathered once: the panel's Last Transfer and the report's details are read from it."""

    source: str
    outputs: dict[str, str]  # source group -> output name
    summaries: list[TargetSummary] = field(default_factory=list)
    reports: dict[str, dict] = field(default_factory=dict)  # per written target: the core's report and the landmarks

    def panel_summary(self) -> dict:
        """``window_manager.ib_last_transfer``: one row per target."""
        return {"source": self.source, "targets": [asdict(s) for s in self.summaries]}

    def details(self) -> dict:
        """The operator report's details (``window_manager.ib_last_report``)."""
        return {
            "source": self.source,
            "outputs": self.outputs,
            "targets": self.reports,
            "outcomes": {s.target: s.status if s.status == "done" else f"skipped: {s.reason}" for s in self.summaries},
        }


@dataclass
class TransferPlan(Plan):
    request: TransferRequest
    screen: object = None

    @property
    def options(self):
        return self.request.options

    def compute(self, progress):
        request = self.request
        source_shape = cache.shape_for(request.source)
        outcomes = []
        count = len(request.targets)
        for i, target in enumerate(request.targets):
            name = target.name

            def target_progress(stage, fraction, i=i, name=name):
                progress(f"{name}: {stage}", (i + fraction) / count)

            try:
                result = transfer_groups(
                    source_shape,
                    cache.shape_for(target.mesh),
                    dict(request.groups),
                    self.options.settings,
                    progress=target_progress,
                    map_options=target.map_options,
                    skin=self.options.skin,
                )
            except JobCancelled:
                raise
            except Exception as error:
                if self.options.stop_on_failure or (count == 1 and not request.refused):
                    raise InputError(f"{name!r}: {error_message(error)}" if count > 1 else error_message(error)) from None
                outcomes.append(TargetOutcome(name, failure=error_message(error)))
                continue
            normalized = bool(result.report.get("skin", {}).get("normalized"))
            weights = finished_weights(result.weights, target, request, normalized)
            colors = segment_colors(weights) if self.options.color_attribute is not None else None
            trust = trust_colors(result.trust) if self.options.trust_preview and result.trust is not None else None
            outcomes.append(TargetOutcome(name, result.report, weights, colors, trust))
        return outcomes

    def target_again(self, target: TargetRequest):
        """The target read before the computation, unchanged and still writable."""
        name, pointer = target.name, target.mesh.pointer
        obj = bpy.data.objects.get(name)
        if obj is None or (pointer and obj.as_pointer() != pointer):
            raise InputError(f"{name!r} was removed or renamed during the computation; nothing was changed")
        check_mesh_object(obj, writable=True, modes=TARGET_MODES)
        if len(obj.data.vertices) != target.mesh.vertex_count:
            raise InputError(f"{name!r} changed during the computation; nothing was changed")
        check_outputs(obj, list(self.request.outputs), self.options, leave_locked=True)
        if tuple(locked_outputs(obj, list(self.request.outputs))) != target.locked.left:
            raise InputError(f"{name!r}: its groups were locked or unlocked during the computation; nothing was changed")
        return obj

    def armature_again(self):
        """The armature Copy Armature attaches, still there (None without Copy Armature)."""
        name = self.request.armature_name
        if name is None:
            return None
        armature = bpy.data.objects.get(name)
        if armature is None or armature.type != 'ARMATURE':
            raise InputError(f"the armature {name!r} was removed during the computation; nothing was changed")
        return armature

    def write(self, obj, target: TargetRequest, outcome: TargetOutcome, armature=None) -> None:
        """The output groups (all but the locked ones), the color attributes and the armature."""
        options, request = self.options, self.request
        written = [(j, name) for j, name in enumerate(request.outputs) if name not in target.locked.left]
        write_groups(obj, {name: outcome.weights[:, j] for j, name in written})
        record_outputs(obj, {name: request.names[j] for j, name in written})
        if outcome.colors is not None:
            write_color_attribute(obj, options.color_attribute, outcome.colors, show=options.show_colors)
        if outcome.trust is not None:
            write_color_attribute(obj, TRUST_ATTRIBUTE, outcome.trust, show=False)
        if armature is not None:
            attach_armature(obj, armature)

    def apply(self, context, outcome):
        request = self.request
        by_name = {t.name: t for t in request.targets}
        armature = self.armature_again()
        ready, skipped = [], [TargetOutcome(r.name, failure=r.reason) for r in request.refused]
        for result in outcome:
            if result.failure is not None:
                skipped.append(result)
                continue
            try:
                ready.append((self.target_again(by_name[result.name]), result))
            except InputError as error:
                if self.options.stop_on_failure or len(request.targets) + len(request.refused) == 1:
                    raise
                skipped.append(TargetOutcome(result.name, failure=str(error)))
        if not ready:
            raise InputError(failure_summary(skipped))
        run = TransferRun(request.source.object_name, dict(zip(request.names, request.outputs)))
        lines = []
        for obj, result in ready:
            target = by_name[result.name]
            self.write(obj, target, result, armature)
            lines.append(('INFO', self.done_line(obj, target, result.report)))
            why = auto_reason(result.report)
            if why:
                lines.append(('INFO', f"Map {result.report['choice']['mode']}: {why}"))
            lines += locked_lines(obj.name, target, bool(result.report.get("skin", {}).get("normalized")))
            lines += [('WARNING', f"Warning ({obj.name}): {warning}") for warning in result.report.get("warnings", [])]
            run.reports[obj.name] = {**result.report, "landmarks": list(target.landmarks),
                                     "locked": {"left": list(target.locked.left), "counted": list(target.locked.counted)}}
            run.summaries.append(self.summary(obj, target, result))
        for result in skipped:
            lines.append(('WARNING', f"{result.name!r} skipped: {result.failure}"))
            run.summaries.append(TargetSummary(result.name, "skipped", reason=result.failure))
        if len(ready) + len(skipped) > 1:
            lines.append(('INFO', f"Transferred to {len(ready)} of {len(ready) + len(skipped)} targets"
                          + (f"; skipped {', '.join(repr(r.name) for r in skipped)}" if skipped else "")))
        if self.options.show_colors and self.options.color_attribute is not None:
            show_in_viewports(self.screen)
        context.window_manager.ib_last_transfer = json.dumps(run.panel_summary())
        return lines, run.details()

    def done_line(self, obj, target: TargetRequest, report: dict) -> str:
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
        written = len(self.request.names) - len(target.locked.left)
        return (
            f"{obj.name!r}: {written} group(s) from {self.request.source.object_name!r} ({how}{trust}{patches}; "
            f"{seconds:.2f} s)"
        )

    def summary(self, obj, target: TargetRequest, result: TargetOutcome) -> TargetSummary:
        quality = result.report["map"]
        received = float(np.mean(result.weights.sum(axis=1) > 0)) if result.weights.size else 0.0
        return TargetSummary(
            obj.name, "done", map_mode=quality["mode"], why=auto_reason(result.report),
            coverage=quality.get("coverage"), stretch=quality.get("stretch"),
            trusted=result.report.get("trusted_share"), received=round(received, 4),
            warnings=list(result.report.get("warnings", [])), locked=list(target.locked.left),
        )


def names_words(names) -> str:
    return ", ".join(map(repr, names))


def locked_lines(name: str, target: TargetRequest, normalized: bool) -> list[tuple[str, str]]:
    """What the target's locks did: locked output groups left as they were (a warning: they got nothing), and
    the locked groups the normalized rows were fitted around."""
    lines = []
    if target.locked.left:
        lines.append(('WARNING', f"Warning ({name}): the locked group(s) {names_words(target.locked.left)} were left "
                      "as they were; unlock them to transfer into them"))
    if normalized and target.locked.counted:
        lines.append(('INFO', f"{name!r}: weights normalized around the locked group(s) "
                      f"{names_words(target.locked.counted)}"))
    return lines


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


PRESET_NAMES = frozenset(PRESET_SETTINGS)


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
        """Properties not given (by the call, or by a preset given with it) take the scene's values; From
        Selection then sets, of the properties not given, those it decides from the source."""
        scene = context.scene.ib_settings
        given = {name for name in MIRRORED if self.properties.is_property_set(name)}
        copy_settings(scene, self, [name for name in MIRRORED if name not in given])
        if not self.properties.is_property_set("source") and scene.source_object is not None:
            self.source = scene.source_object.name
        if not self.properties.is_property_set("collection") and scene.collection is not None:
            self.collection = scene.collection.name
        if self.preset != 'FROM_SELECTION':
            return
        if "preset" not in given and given & PRESET_NAMES:
            with applying():  # a setting given with the call is an edit by hand: the preset is Custom
                self.preset = 'CUSTOM'
        else:
            apply_preset(self, 'FROM_SELECTION', rigged_source(preset_source(self, context)), keep=given)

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
        return TransferPlan(read_transfer_request(context, self), context.screen)

    def target_input(self, obj, source, outputs, options, depsgraph) -> TargetRequest:
        """One target read as :func:`request.read_target` reads it (for callers that read targets one by one)."""
        return read_target(obj, source, tuple(outputs), options, depsgraph)

    def draw(self, context):
        from ..panels.drawing import draw_redo

        draw_redo(self.layout, self, context)


classes = (OBJECT_OT_ib_transfer_groups,)
register, unregister = bpy.utils.register_classes_factory(classes)
