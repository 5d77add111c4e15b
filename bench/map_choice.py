"""The figures behind ``auto``'s choice on every kind of target, in one table.

``python -m bench map_choice [--no-blender] [--quick]``

Source: the bundled MakeHuman body at rest. Targets, each with the map a
rigger wants for it (``want``):

- garments of ``bench garments`` (cut from the body, and the skirt around
  both legs) and suits covering all but the head, hands (and feet), tight,
  loose and looser still: ``surface``;
- a body part (the left leg, the head) and partial scans (the front half,
  the upper body, with scan noise), as placed: ``surface``;
- whole bodies posed (the poses of :mod:`bench.makehuman`, and subjects of
  :mod:`bench.subjects` posed; the children and the short man in every
  pose, standing inside the source's place): ``intrinsic``;
- other characters at rest (:mod:`bench.variants` seeds, and subjects of
  :mod:`bench.subjects`): ``intrinsic``;
- remeshed copies (subdivided, scan noise; Blender's decimate and voxel
  remesh): ``spatial``.

Every target with other connectivity than the source (subdivided or
remeshed), so the identity never applies. Columns: the share of the
target's area farther than the surface transfer's threshold from the
source (``outside``), the share of the source's area farther than it from
the target (``uncovered``), their ratio (:attr:`map_choice.AroundFigures.lies_around`),
the share of the target near the source and facing as it does there
(``facing``), the mean and largest gap between the surfaces relative to √area (``mean
gap``, ``max gap``, :func:`correspondence.spatial.surfaces_overlap`), and
the map ``auto`` takes.
"""

from __future__ import annotations

import argparse

import numpy as np
import trimesh

from ib_addon import Shape
from ib_addon.correspondence.spatial import common_placement, surfaces_overlap
from ib_addon.correspondence.surface import around_choice
from ib_addon.map_choice import around_figures

from . import body_pairs, garments, makehuman, subjects, variants
from .makehuman import POSES, load_body


def subdivided(vertices, faces):
    """One midpoint subdivision: other connectivity, the same surface."""
    return trimesh.remesh.subdivide(vertices, faces)


def kept_faces(vertices, faces, keep_vertex: np.ndarray):
    """The faces with all corners in ``keep_vertex``, re-indexed over their vertices."""
    return body_pairs.kept_submesh(vertices, faces, keep_vertex)[:2]


def cases(body, use_blender: bool, quick: bool):
    """``(family, name, want, vertices, faces)`` of every target (module docstring)."""
    names, weights = makehuman.body_part_weights(body)
    strongest = np.argmax(weights, axis=1)
    garment_names = ("shirt", "skirt") if quick else (*garments.GARMENTS, *garments.BUILT, *garments.SUITS)
    for name in garment_names:
        for kind in garments.OFFSETS:
            case = garments.garment_case(body, name, kind)
            yield "garment", f"{name} {kind}", "surface", case.vertices, case.faces
    leg = np.isin(strongest, [names.index(p) for p in ("thigh.L", "shin.L", "foot.L", "toes.L")])
    head = np.isin(strongest, [names.index(p) for p in ("head", "neck")])
    yield "part", "left leg", "surface", *subdivided(*kept_faces(body.vertices, body.faces, leg))
    yield "part", "head and neck", "surface", *subdivided(*kept_faces(body.vertices, body.faces, head))
    front = body.vertices[:, 2] > np.median(body.vertices[:, 2])
    upper = body.vertices[:, 1] > 0.0
    for label, keep in (("front half", front), ("upper body", upper)):
        vertices, faces = subdivided(*kept_faces(body.vertices, body.faces, keep))
        yield "scan", f"{label}, noise", "surface", body_pairs.scan_noise(vertices, faces, 0), faces
    poses = ("arms_down", "head_turned") if quick else tuple(POSES)
    for pose in poses:
        yield "posed", f"body {pose}", "intrinsic", *subdivided(makehuman.pose_body(body, POSES[pose]), body.faces)
    subject_names = () if quick else tuple(s.name for s in subjects.SUBJECTS)
    for i, name in enumerate(subject_names):
        pose = body_pairs.POSE_NAMES[i % len(body_pairs.POSE_NAMES)]
        yield "posed", f"{name} {pose}", "intrinsic", *subdivided(body_pairs.posed(name, pose), body.faces)
    small = () if quick else ("girl_thin", "boy_heavy", "girl_strong", "man_thin_short")
    for name in small:  # smaller bodies standing inside the source's place, in every pose
        for pose in body_pairs.POSE_NAMES:
            yield "small", f"{name} {pose}", "intrinsic", *subdivided(body_pairs.posed(name, pose), body.faces)
    for seed in ((1,) if quick else (1, 2, 3, 4)):
        yield "character", f"variant {seed}", "intrinsic", *subdivided(variants.subject_variant(body, seed=seed), body.faces)
    for name in subject_names:
        yield "character", f"{name} rest", "intrinsic", *subdivided(body_pairs.posed(name, None), body.faces)
    vertices, faces = subdivided(body.vertices, body.faces)
    yield "remeshed", "subdivided", "spatial", vertices, faces
    yield "remeshed", "subdivided, noise", "spatial", body_pairs.scan_noise(vertices, faces, 1), faces
    if use_blender:
        from .remesh import largest_component, remesh

        yield "remeshed", "decimated", "spatial", *largest_component(*remesh(body.vertices, body.faces, "decimate", ratio=0.5))
        yield "remeshed", "voxel", "spatial", *largest_component(*remesh(body.vertices, body.faces, "voxel", voxel_size=0.012))


def figures_of(source: Shape, target: Shape) -> dict:
    """The figures of the module docstring, and ``auto``'s choice by the tests it makes before any spectrum
    (:func:`ib_addon.correspondence.chosen_estimate`): overlap, around part of the source, common placement."""
    around = around_figures(source, target)
    overlap, gaps = surfaces_overlap(source, target)
    if overlap:
        auto = "spatial"
    elif around_choice(source, target)[0] is not None:  # auto's own test (a sample may tell first)
        auto = "surface"
    else:
        auto = "spatial" if common_placement(source, target)[0] is not None else "intrinsic"
    ratio = around.uncovered / around.outside if around.outside > 0 else float("inf") if around.uncovered > 0 else float("nan")
    return {"outside": around.outside, "uncovered": around.uncovered, "ratio": ratio, "facing": around.facing,
            "mean_gap": gaps.mean_gap,
            "max_gap": gaps.max_gap, "auto": auto}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench map_choice", description=__doc__.split("\n\n")[0])
    parser.add_argument("--no-blender", action="store_true", help="skip Blender's remeshed copies")
    parser.add_argument("--quick", action="store_true", help="the shirt and the skirt, two poses, one character, no suits")
    args = parser.parse_args(argv)
    body = load_body()
    source = Shape(body.vertices, body.faces)
    use_blender = not args.no_blender and garments.blender_available()
    print(f"{'family':<10} {'target':<24} {'want':<10} {'outside':>7} {'uncovered':>9} {'ratio':>7} {'facing':>7} {'mean gap':>9} "
          f"{'max gap':>8}  auto")
    wrong = 0
    for family, name, want, vertices, faces in cases(body, use_blender, args.quick):
        f = figures_of(source, Shape(vertices, faces))
        wrong += f["auto"] != want
        print(f"{family:<10} {name:<24} {want:<10} {f['outside']:7.3f} {f['uncovered']:9.3f} {f['ratio']:7.1f} {f['facing']:7.3f} {f['mean_gap']:9.5f} "
              f"{f['max_gap']:8.4f}  {f['auto']}{'' if f['auto'] == want else '  <- not ' + want}", flush=True)
    print(f"{wrong} targets where auto takes another map than wanted")
    return 0
