"""``object.ib_transfer_groups``: the active mesh's groups moved to the other selected meshes."""

from __future__ import annotations

from dataclasses import dataclass

import bpy

from ..ib_addon import InputError, transfer_groups
from ..ib_addon.correspondence import MapOptions
from . import cache
from .bridge import MeshData, check_mesh_object, read_groups, read_mesh
from .common import basis_words, object_again, shaped_output, write_result
from .jobs import JobOperator, Plan
from .options import (
    Options, check_outputs, deform_groups, group_names, landmark_pairs, map_options, output_names, read_options, source_armature,
)


@dataclass
class TargetInput:
    mesh: MeshData
    map_options: MapOptions
    landmarks: list[str]


@dataclass
class TransferPlan(Plan):
    source: MeshData
    targets: list[TargetInput]
    names: list[str]
    outputs: list[str]
    groups: dict
    options: Options
    armature_name: str | None = None

    def compute(self, progress):
        source_shape = cache.shape_for(self.source)
        results = []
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
            except InputError as error:  # say which target, when there are several
                raise InputError(f"{name!r}: {error}" if count > 1 else str(error)) from None
            weights, colors = shaped_output(result.weights, self.options)
            results.append((result.report, result.map_quality, weights, colors))
        return results

    def apply(self, context, outcome):
        objects = [object_again(t.mesh.object_name, t.mesh.vertex_count, t.mesh.pointer) for t in self.targets]
        for obj in objects:
            check_outputs(obj, self.outputs, self.options)
        armature = None
        if self.armature_name is not None:
            armature = bpy.data.objects.get(self.armature_name)
            if armature is None or armature.type != 'ARMATURE':
                raise InputError(f"the armature {self.armature_name!r} was removed during the computation; nothing was changed")
        lines, reports = [], {}
        for obj, target, (report, quality, weights, colors) in zip(objects, self.targets, outcome):
            write_result(obj, self.names, self.outputs, weights, colors, self.options)
            if armature is not None:
                attach_armature(obj, armature)
            seconds = sum(report["seconds"].values())
            automatic = quality.found_landmarks
            how = f", {len(target.landmarks)} landmark(s)" if target.landmarks else (
                f", {automatic} automatic landmark(s)" if automatic else ""
            )
            if quality.reversed:
                how += ", the inverse of the reverse map"
            method = (f"surface transfer, {100 * report['surface']['accepted_share']:.0f} % accepted"
                      if report['map']['mode'] == "surface" else
                      f"{report['map']['mode']} map{how}, {report.get('output_rule', 'ib')} output, "
                      f"{basis_words(report['basis_size'], report.get('piece_atoms', 0))}")
            lines.append(
                f"Transferred {len(self.names)} group(s) from {self.source.object_name!r} to {obj.name!r} "
                f"({method}, {seconds:.2f} s)"
            )
            choice = choice_words(report)
            if choice:
                lines.append(f"Map {choice}")
            lines += [f"Warning ({obj.name}): {warning}" for warning in report.get("warnings", [])]
            reports[obj.name] = {**report, "landmarks": target.landmarks}
        details = {"source": self.source.object_name, "outputs": dict(zip(self.names, self.outputs)), "targets": reports}
        return lines, details


def choice_words(report: dict) -> str | None:
    """Auto's choice and its reason, distances in centimetres when the scene works in metres."""
    choice = report.get("choice", {})
    if choice.get("by") != "auto":
        return None
    figures = report["map"].get("auto", {})
    scene = bpy.context.scene
    metres = scene.unit_settings.system == 'METRIC' and abs(scene.unit_settings.scale_length - 1.0) < 1e-9
    if choice["mode"] == "surface" and isinstance(figures, dict) and "around_share" in figures and metres:
        return (f"surface: the target lies within {100 * figures['around_distance']:.1f} cm of the source "
                f"on {100 * figures['around_share']:.0f} % of its area")
    return f"{choice['mode']}: {choice['reason']}"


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
    """Transfer the active mesh's vertex groups to the other selected meshes through the indicator basis"""

    bl_idname = "object.ib_transfer_groups"
    bl_label = "Transfer Groups"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        return cls.ready(context.active_object is not None, "Make the source mesh the active object")

    def prepare(self, context):
        source = context.active_object
        check_mesh_object(source, writable=False)
        targets = [obj for obj in context.selected_objects if obj != source]
        if not targets:
            raise InputError("select the target mesh(es), then the source mesh last so that it is active")
        for obj in targets:
            check_mesh_object(obj, writable=True)
            if obj.data == source.data:
                raise InputError(f"{obj.name!r} shares its mesh data with the source {source.name!r}")
        options = read_options(context.scene.ib_settings)
        names = group_names(source, options)
        if options.deform_only:
            names = deform_groups(source, names)
        armature_name = None
        if options.copy_armature:
            armature = source_armature(source)
            if armature is None:
                raise InputError(f"{source.name!r} has no armature (an Armature modifier or an armature parent) to copy")
            armature_name = armature.name
        outputs = output_names(names, options)
        for obj in targets:
            check_outputs(obj, outputs, options)
        depsgraph = context.evaluated_depsgraph_get()
        source_mesh = read_mesh(source, depsgraph, options.use_evaluated)
        target_inputs = []
        for obj in targets:
            pairs, landmark_names = landmark_pairs(source, obj, read_groups, options)
            chosen = map_options(pairs, options)
            target_inputs.append(TargetInput(
                read_mesh(obj, depsgraph, options.use_evaluated), chosen, landmark_names if chosen.landmarks is not None else [],
            ))
        return TransferPlan(
            source_mesh, target_inputs, names, outputs, read_groups(source, names), options, armature_name
        )


classes = (OBJECT_OT_ib_transfer_groups,)
register, unregister = bpy.utils.register_classes_factory(classes)
