"""``object.ib_approximate_groups``: each group of the active mesh rebuilt from its own basis."""

from __future__ import annotations

from dataclasses import dataclass

import bpy

from ..ib_addon import approximate_groups
from . import cache
from .bridge import MeshData, check_mesh_object, read_groups, read_mesh
from .common import basis_words, object_again, shaped_output, write_result
from .jobs import JobOperator, Plan
from .groups import check_outputs, group_names, output_names
from .options import Options, read_options


@dataclass
class ApproximatePlan(Plan):
    mesh: MeshData
    names: list[str]
    outputs: list[str]
    groups: dict
    options: Options

    def compute(self, progress):
        shape = cache.shape_for(self.mesh)
        result = approximate_groups(shape, self.groups, self.options.settings, progress)
        weights, colors = shaped_output(result.weights, self.options)
        return result.report, weights, colors

    def apply(self, context, outcome):
        report, weights, colors = outcome
        obj = object_again(self.mesh.object_name, self.mesh.vertex_count, self.mesh.pointer)
        check_outputs(obj, self.outputs, self.options)
        write_result(obj, self.names, self.outputs, weights, colors, self.options)
        lines = [
            f"Approximated {len(self.names)} group(s) on {obj.name!r} with a "
            f"{basis_words(report['basis_size'], report.get('piece_atoms', 0))} in {sum(report['seconds'].values()):.2f} s"
        ]
        for name, output in zip(self.names, self.outputs):
            row = report["groups"][name]
            lines.append(f"{output}: error {row['approximation_error']:.4f} ({row['atoms']} functions)")
        lines += [f"Warning: {warning}" for warning in report.get("warnings", [])]
        details = {"object": obj.name, "outputs": dict(zip(self.names, self.outputs)), "report": report}
        return lines, details


class OBJECT_OT_ib_approximate_groups(JobOperator, bpy.types.Operator):
    """Approximate the active mesh's vertex groups in its indicator basis and write them with the suffix"""

    bl_idname = "object.ib_approximate_groups"
    bl_label = "Approximate Groups"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        return cls.ready(context.active_object is not None, "Make a mesh the active object")

    def prepare(self, context):
        obj = context.active_object
        check_mesh_object(obj, writable=True)
        options = read_options(context.scene.ib_settings)
        names = group_names(obj, options)
        outputs = output_names(names, options)
        check_outputs(obj, outputs, options)
        mesh = read_mesh(obj, context.evaluated_depsgraph_get(), options.use_evaluated)
        return ApproximatePlan(mesh, names, outputs, read_groups(obj, names), options)


classes = (OBJECT_OT_ib_approximate_groups,)
register, unregister = bpy.utils.register_classes_factory(classes)
