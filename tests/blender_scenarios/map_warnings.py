"""The warnings a finished transfer reports (WARNING level, one line per warning, naming the target): a spatial
map between surfaces apart, a collapsed map, a torn map, a map with left and right swapped, a loose garment
that auto took for another body, and a group that comes out empty.

The spatial map and the empty group come from the method as it is. The intrinsic estimator finds the right map
on the pairs a test can afford (a mirrored copy of the bundled human included: it keeps the sides, and nothing
is reported), so the collapsed, torn and mirrored maps are given to the transfer in its place: the core's
``intrinsic_map`` answers with a known point map (:func:`given_intrinsic_map`), and everything after it, the
map's figures, the warnings and the operator's reports, runs as in any transfer.
"""

from __future__ import annotations

from contextlib import contextmanager

import bpy
import numpy as np
from scipy.spatial import cKDTree

import scenes
from common import Checks, assert_finished, core, enable, reported_call, settings, sphere_settings, warning_naming, warnings_of


@contextmanager
def given_intrinsic_map(p2p: np.ndarray):
    """Within the block, the intrinsic map of any pair is the point map ``p2p`` (target input vertex → source
    input vertex), built as the core builds a known map (``map_from_p2p``), and reported as intrinsic."""
    correspondence = core("correspondence")
    estimated = correspondence.intrinsic_map

    def given(source, target, k_source, k_target, *args, **kwargs):
        return correspondence.map_from_p2p(source, target, p2p, k_source, k_target, "intrinsic")

    correspondence.intrinsic_map = given
    try:
        yield
    finally:
        correspondence.intrinsic_map = estimated


def cap_with_pendant() -> tuple[np.ndarray, np.ndarray]:
    """A cap above z = 0.2 about the unit sphere, 6 % out, and a pendant (a sphere of radius 0.18) hanging 0.8
    above it: a garment lying around part of the source with a part far beyond the distance threshold."""
    co, faces = scenes.icosphere(4)
    co = co * 1.06
    keep = np.all(co[faces, 2] > 0.2, axis=1)
    used = np.unique(faces[keep])
    remap = -np.ones(len(co), dtype=np.int64)
    remap[used] = np.arange(used.size)
    co, faces = co[used], remap[faces[keep]]
    bead, bead_faces = scenes.icosphere(2)
    return np.vstack([co, bead * 0.18 + [0.0, 0.0, 1.8]]), np.vstack([faces, bead_faces + len(co)])


def transfer() -> dict:
    """``object.ib_transfer_groups`` with its reports recorded."""
    return reported_call(bpy.ops.object.ib_transfer_groups)


def scenario_warnings(check: Checks) -> None:
    enable()
    source, target, _ = scenes.sphere_scene(subdivisions=3)
    bpy.data.objects.remove(bpy.data.objects["Target2"])
    sphere_settings()
    s = settings()
    s.use_color_attribute = False
    n = len(source.data.vertices)

    # A spatial map onto a sphere far from the source: closest points mean little there.
    far_co, far_faces = scenes.icosphere(3)
    far = scenes.mesh_object("Far", far_co, far_faces.tolist(), location=(0.0, 0.0, 6.0))
    s.map_mode, s.output_suffix = 'SPATIAL', "_far"
    scenes.select(source, far)
    apart = transfer()
    bpy.data.objects.remove(far)

    @check
    def a_spatial_map_between_surfaces_apart_is_reported_as_likely_wrong():
        assert_finished(apart)
        warning_naming(apart, "Far", "from the source surface: the spatial map is likely wrong")
        assert apart["report"]["details"]["targets"]["Far"]["warnings"]

    # A one-vertex group at a high price on its atoms comes out empty.
    speck = np.zeros(n)
    speck[0] = 1.0
    scenes.add_group(source, "speck", speck)
    s.map_mode, s.output_rule, s.rho, s.output_suffix = 'IDENTITY', 'IB', 1e9, "_costly"
    scenes.select(source, target)
    empty = transfer()
    source.vertex_groups.remove(source.vertex_groups["speck"])
    s.output_rule, s.rho = 'HYBRID', 0.75

    @check
    def a_group_that_comes_out_empty_is_named():
        assert_finished(empty)
        warning = warning_naming(empty, "Target", "came out empty on the target")
        assert "'speck'" in warning and "lower rho" in warning, warning

    # A collapsed map: every target vertex sent to one of the five source vertices nearest the north pole.
    s.map_mode = 'INTRINSIC'
    co = scenes.positions(source)
    pole = cKDTree(co).query(co[np.argmax(co[:, 2])], k=5)[1]
    rng = np.random.default_rng(0)
    with given_intrinsic_map(rng.choice(pole, n)):
        s.output_suffix = "_collapsed"
        collapsed = transfer()

    @check
    def a_collapsed_map_is_reported():
        assert_finished(collapsed)
        warning = warning_naming(collapsed, "Target", "the intrinsic map reaches only")
        assert "% of the source surface: the transferred groups are likely wrong" in warning, warning

    # A torn map: every target vertex sent to a source vertex at random.
    with given_intrinsic_map(rng.integers(n, size=n)):
        s.output_suffix = "_torn"
        torn = transfer()

    @check
    def a_torn_map_is_reported():
        assert_finished(torn)
        warning = warning_naming(torn, "Target", "the intrinsic map sends neighbouring vertices far apart on")
        assert "of the target's edges: it is torn" in warning, warning

    # A garment with a part far beyond the distance threshold: auto takes it for another body, and says so.
    cap_co, cap_faces = cap_with_pendant()
    garment = scenes.mesh_object("Cape", cap_co, cap_faces.tolist())
    s.map_mode, s.output_suffix = 'AUTO', "_cape"
    scenes.select(source, garment)
    cape = transfer()
    bpy.data.objects.remove(garment)
    s.map_mode = 'INTRINSIC'

    @check
    def a_loose_garment_taken_for_another_body_is_reported():
        assert_finished(cape)
        assert cape["report"]["details"]["targets"]["Cape"]["choice"]["mode"] == "intrinsic"
        warning = warning_naming(cape, "Cape", "the target was taken for another body")
        assert "as a loose garment would" in warning and "Map → Surface Transfer" in warning, warning

    # Left and right swapped: the bundled human onto its posed copy through the mirror map (each vertex sent to
    # its mirror image across the body's plane of symmetry, x = 0).
    human, posed, _, _, _ = scenes.human_scene()
    s.k_source = s.k_target = 30
    s.use_landmarks = False
    body = scenes.positions(human)
    mirror = cKDTree(body).query(body * [-1.0, 1.0, 1.0])[1]
    scenes.select(human, posed)
    with given_intrinsic_map(mirror):
        s.output_suffix = "_mirrored"
        mirrored = transfer()
        s.swap_sides, s.output_suffix = True, "_swapped"
        swapped = transfer()
        s.swap_sides = False

    @check
    def a_mirrored_map_is_reported_naming_swap_sides():
        assert_finished(mirrored)
        warning = warning_naming(mirrored, "Posed", "the whole map looks mirrored (left and right swapped)")
        assert "Map > Swap Sides" in warning and "hand." in warning, warning
        assert mirrored["report"]["details"]["targets"]["Posed"]["sides"]["mirrored"]

    @check
    def swap_sides_undoes_the_mirrored_map():
        assert_finished(swapped)
        assert warnings_of(swapped, "Posed") == [], swapped["report"]["messages"]
        assert swapped["report"]["details"]["targets"]["Posed"]["map"]["sides_swapped"] > 0.9
