"""``object.ib_compute_basis``: spectrum and indicator basis of the selected meshes, cached."""

from __future__ import annotations

import time
from dataclasses import dataclass

import bpy

from ..ib_addon import InputError
from ..ib_addon.transfer import check_k
from . import cache
from .bridge import MeshData, check_mesh_object, read_mesh
from .common import basis_words
from .jobs import JobOperator, Plan
from .options import read_options


@dataclass
class BasisPlan(Plan):
    meshes: list[MeshData]
    settings: object

    def compute(self, progress):
        rows = []
        for i, mesh in enumerate(self.meshes):
            start = time.perf_counter()
            shape = cache.shape_for(mesh)
            # Enough eigenpairs for the mesh as a source (k) and as a target (k_target).
            k = max(self.settings.k, self.settings.target_k)
            check_k(shape, k, f"mesh {mesh.object_name!r}")
            progress(f"{mesh.object_name}: spectrum", i / len(self.meshes))
            shape.spectrum(k)
            progress(f"{mesh.object_name}: basis", (i + 0.8) / len(self.meshes))
            basis, cached = cache.basis_for(mesh, self.settings)
            rows.append(
                {
                    "object": mesh.object_name,
                    "vertices": mesh.vertex_count,
                    "basis_size": basis.size,
                    "piece_atoms": basis.piece_atoms,
                    "seconds": round(time.perf_counter() - start, 3),
                    "cached": cached,
                }
            )
        return rows

    def apply(self, context, outcome):
        lines = [
            f"{row['object']}: {row['vertices']} vertices, {basis_words(row['basis_size'], row['piece_atoms'])}, "
            f"{row['seconds']:.2f} s" + (" (from cache)" if row["cached"] else "")
            for row in outcome
        ]
        return lines, {"meshes": outcome}


class OBJECT_OT_ib_compute_basis(JobOperator, bpy.types.Operator):
    """Compute and cache the spectrum and indicator basis of the selected meshes"""

    bl_idname = "object.ib_compute_basis"
    bl_label = "Compute Basis"
    # Changes no data (the cache lives outside the file), so no undo step.
    bl_options = {'REGISTER'}

    @classmethod
    def poll(cls, context):
        return cls.ready(bool(context.selected_objects), "Select one or more meshes")

    def prepare(self, context):
        objects = list(context.selected_objects)
        if not objects:
            raise InputError("select one or more meshes")
        options = read_options(context.scene.ib_settings)
        for obj in objects:
            check_mesh_object(obj, writable=False)
        depsgraph = context.evaluated_depsgraph_get()
        meshes = [read_mesh(obj, depsgraph, options.use_evaluated) for obj in objects]
        return BasisPlan(meshes, options.settings)


classes = (OBJECT_OT_ib_compute_basis,)
register, unregister = bpy.utils.register_classes_factory(classes)
