"""Skin weights onto garments cut from the bundled MakeHuman body, scored by how the garments deform.

``python -m bench garments [--quick] [--no-blender] [--no-intrinsic] [--speed]``

Each garment is cut from the body by body part (the strongest part of its
faces), subdivided (other connectivity) and pushed out along the body's
normals by a tight offset (1 cm) and by a loose, varying one (2 to 5 cm).
The truth of a garment vertex is the body's skin weights (163 bones) at the
body point it came from. Methods: ours with ``auto`` and no options, Blender's
Data Transfer (nearest face interpolated) and the intrinsic route. Scores:
mean total-variation distance of weight rows (½ Σ|w - w*|), strongest-bone
accuracy, partition-of-unity error (max |Σ w - 1|), and the deformation
error: the mean distance between the garment skinned (linear blend skinning
with the body's rig) with the transferred and with the true weights, over
``DEFORM_POSES``, in mm and as a share of the body's height.

The skirt (:mod:`bench.skirt`) is one surface around both legs, not cut
from the body. Where it lies on the body its truth is the body's weights
there; over the bridge between the legs no body point lies under it, and
its reference is what a rigger might paint: along each ring, the weights
blend linearly from where the skirt leaves one leg to where it meets the
other (:func:`bench.skirt.ring_blend`). It is scored as above on all its
vertices, and over the bridge alone by its edge stretch, its largest
weight jump, how it keeps its distance to the posed body, and its TV
distance and deformation against the blend (``stretch``, ``seam``,
``gap mm``, ``blend TV``, ``blend mm`` in the last column).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from dataclasses import dataclass

import numpy as np
import trimesh

from ib_addon import Shape, transfer_groups
from ib_addon.alignment import SurfaceIndex
from ib_addon.settings import Settings
from . import skirt as skirt_garment
from .makehuman import POSES, Body, bone_transforms, body_part_weights, load_body, pose_body

#: Poses of the deformation error.
DEFORM_POSES = ("arms_up", "left_leg_raised", "sitting", "torso_twist", "walking", "bend_forward", "head_turned")

#: Garment -> body parts it covers.
GARMENTS = {
    "shirt": ("chest", "abdomen", "upper_arm.L", "upper_arm.R"),
    "long_shirt": ("chest", "abdomen", "upper_arm.L", "upper_arm.R", "forearm.L", "forearm.R"),
    "trousers": ("pelvis", "thigh.L", "thigh.R", "shin.L", "shin.R"),
    "dress": ("chest", "abdomen", "pelvis", "thigh.L", "thigh.R"),
    "hood": ("head", "neck"),
}
#: Garments that cover nearly the whole body, measured by auto's choice only (:mod:`bench.map_choice`).
SUITS = {
    "jumpsuit": ("chest", "abdomen", "pelvis", "upper_arm.L", "upper_arm.R", "forearm.L", "forearm.R",
                 "thigh.L", "thigh.R", "shin.L", "shin.R"),
    "bodysuit": ("neck", "chest", "abdomen", "pelvis", "upper_arm.L", "upper_arm.R", "forearm.L", "forearm.R",
                 "thigh.L", "thigh.R", "shin.L", "shin.R", "foot.L", "foot.R"),
}
#: Garments built around the body rather than cut from it.
BUILT = ("skirt",)
#: Offsets: tight, loose, and looser still (for auto's choice, :mod:`bench.map_choice`).
OFFSETS = ("tight", "loose", "looser")

#: (garment, offset) cases run by default and by --quick.
CASES = [(g, o) for g in (*GARMENTS, *BUILT) for o in ("tight", "loose")]
QUICK_CASES = [("shirt", "tight"), ("trousers", "loose")]


def cut(body: Body, parts: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
    """The body faces whose three vertices' strongest part is among ``parts`` (a hood: the back half of the head)."""
    names, weights = body_part_weights(body)
    strongest = np.argmax(weights, axis=1)
    chosen = [names.index(p) for p in parts]
    keep = np.all(np.isin(strongest[body.faces], chosen), axis=1)
    if "head" in parts:
        head = body.vertices[strongest == names.index("head")]
        keep &= np.all(body.vertices[body.faces][:, :, 2] < head[:, 2].mean() + 0.02, axis=1)
    faces = body.faces[keep]
    used = np.unique(faces)
    remap = -np.ones(body.vertices.shape[0], dtype=np.int64)
    remap[used] = np.arange(used.size)
    return body.vertices[used], remap[faces]


def offset_of(kind: str, points: np.ndarray) -> np.ndarray:
    """1 cm (tight), 2 to 5 cm (loose) or 4 to 9 cm (looser) varying smoothly over the garment."""
    if kind == "tight":
        return np.full(points.shape[0], 0.01)
    if kind not in ("loose", "looser"):
        raise ValueError(f"unknown offset {kind!r}; choose one of {', '.join(OFFSETS)}")
    wave = 0.5 + 0.5 * np.sin(9.0 * points[:, 1] + 5.0 * points[:, 0]) * np.cos(7.0 * points[:, 2])
    return 0.02 + 0.03 * wave if kind == "loose" else 0.04 + 0.05 * wave


@dataclass(frozen=True)
class Garment:
    """A garment at rest: positions, faces, true (or reference) weights (n × 163), and the vertices that lie on
    the body (``on_body``: all but a built garment's bridge, whose rows are a reference)."""

    vertices: np.ndarray
    faces: np.ndarray
    truth: np.ndarray
    on_body: np.ndarray

    @property
    def bridges(self) -> bool:
        return not bool(np.all(self.on_body))


def garment_case(body: Body, name: str, kind: str, subdivisions: int = 1) -> Garment:
    """The :class:`Garment` of a case: cut from the body (:func:`garment`) or built around it (the skirt)."""
    if name == "skirt":
        names, weights = body_part_weights(body)
        vertices, faces, truth, on_body = skirt_garment.skirt(body, names, np.argmax(weights, axis=1), offset_of, kind)
        return Garment(vertices, faces, skirt_garment.ring_blend(vertices, truth, on_body), on_body)
    vertices, faces, truth = garment(body, name, kind, subdivisions)
    return Garment(vertices, faces, truth, np.ones(vertices.shape[0], dtype=bool))


def garment(body: Body, name: str, kind: str, subdivisions: int = 1):
    """Rest positions, faces and true weights (n × 163) of a garment cut from the body; see the module docstring."""
    vertices, faces = cut(body, {**GARMENTS, **SUITS}[name])
    for _ in range(subdivisions):
        vertices, faces = trimesh.remesh.subdivide(vertices, faces)
    hit = SurfaceIndex(body.vertices, body.faces).closest(vertices)
    face, bary = hit.face, hit.weights
    truth = np.einsum("ij,ijk->ik", bary, body.bone_weights[body.faces[face]])
    normals = trimesh.Trimesh(body.vertices, body.faces, process=False).vertex_normals
    normal = np.einsum("ij,ijk->ik", bary, normals[body.faces[face]])
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    return vertices + offset_of(kind, vertices)[:, None] * normal, faces, truth


def skinned(body: Body, vertices: np.ndarray, weights: np.ndarray, pose: str) -> np.ndarray:
    """Linear blend skinning: ``x' = Σ_b w_b (A_b x + t_b)`` with the body's rig posed."""
    linear, offset = bone_transforms(body, POSES[pose])
    blended = (weights @ linear.reshape(-1, 9)).reshape(-1, 3, 3)
    return np.einsum("nij,nj->ni", blended, vertices) + weights @ offset


def scores(body: Body, vertices, weights, truth, height: float) -> dict:
    """TV distance, strongest-bone accuracy, deformation error (mm, share of height), partition-of-unity error."""
    kept, weights_kept, truth_kept = vertices, weights, truth
    deform = np.mean([np.linalg.norm(skinned(body, kept, weights_kept, p) - skinned(body, kept, truth_kept, p), axis=1).mean()
                      for p in DEFORM_POSES])
    return {
        "tv": float(0.5 * np.abs(weights_kept - truth_kept).sum(axis=1).mean()),
        "accuracy": float(np.mean(np.argmax(weights_kept, axis=1) == np.argmax(truth_kept, axis=1))),
        "partition": float(np.max(np.abs(weights.sum(axis=1) - 1.0))),
        "deform_mm": float(1000 * deform),
        "deform_height": float(deform / height),
    }


def bridge_words(body: Body, case: Garment, weights: np.ndarray) -> tuple[str, dict]:
    """The skirt's bridge scores (:func:`skirt.bridge_scores`) in words and figures; nothing for other garments."""
    if not case.bridges:
        return "", {}
    figures = skirt_garment.bridge_scores(body, case.vertices, case.faces, weights, case.on_body, DEFORM_POSES, skinned,
                                          lambda pose: pose_body(body, POSES[pose]), case.truth)
    return (f"stretch {figures['stretch']:.4f} seam {figures['seam']:.3f} gap mm {figures['bridge_gap_mm']:.2f} "
            f"blend TV {figures['blend_tv']:.4f} blend mm {figures['blend_mm']:.2f}", figures)


def blender_available() -> bool:
    try:
        import bpy  # noqa: F401
    except ImportError:
        return False
    return True


def row(case: str, method: str, figures: dict, seconds: float, extra: str = "") -> dict:
    print(f"{case:<22} {method:<16} {figures['tv']:7.4f} {figures['accuracy']:7.3f} {figures['partition']:9.2e} "
          f"{figures['deform_mm']:9.2f} {100 * figures['deform_height']:8.3f} {seconds:7.2f}  {extra}", flush=True)
    return {"case": case, "method": method, **figures, "seconds": seconds}


def run_case(body, source, groups, case, vertices, faces, truth, height, use_blender, use_intrinsic, combine=False,
             garment: Garment | None = None) -> list[dict]:
    """Ours (auto), Data Transfer and the intrinsic route on one target, each a printed and returned row.
    ``garment``: the :class:`Garment`, for a skirt's bridge scores."""
    rows = []

    def scored_row(method, weights, seconds, extra=""):
        words, bridge = bridge_words(body, garment, weights) if garment is not None else ("", {})
        figures = {**scores(body, vertices, weights, truth, height), **bridge}
        return row(case, method, figures, seconds, " ".join(w for w in (extra, words) if w))

    target = Shape(vertices, faces)
    start = time.perf_counter()
    result = transfer_groups(source, target, groups, Settings(), map_mode="auto")
    rows.append(scored_row("ours (auto)", result.weights, time.perf_counter() - start, result.report["choice"]["mode"]))
    if use_blender:
        from .blender_baseline import data_transfer

        start = time.perf_counter()
        dt = data_transfer(body.vertices, body.faces, groups, vertices, faces)
        rows.append(scored_row("data transfer", dt, time.perf_counter() - start))
    if use_intrinsic:
        start = time.perf_counter()
        intrinsic_target = Shape(vertices, faces)
        intrinsic = transfer_groups(source, intrinsic_target, groups, Settings(), map_mode="intrinsic").weights
        rows.append(scored_row("intrinsic", intrinsic, time.perf_counter() - start))
        if combine:
            start = time.perf_counter()
            both = combined(source, intrinsic_target, groups, intrinsic)
            rows.append(scored_row("surface+intr.", both, time.perf_counter() - start))
    return rows


def combined(source, target, groups, intrinsic: np.ndarray) -> np.ndarray:
    """The surface transfer's accepted rows (closest points), the intrinsic route's rows elsewhere
    (instead of inpainting), rows normalised to one: whether the two together help on whole bodies."""
    from ib_addon.skin_weights import normalize_rows
    from ib_addon.surface_transfer import match_surfaces

    match = match_surfaces(source, target)
    values = np.stack([source.from_input(groups[name]) for name in groups], axis=1)
    pulled = match.pull_back(source.vertex_count) @ values
    active = np.where(match.accepted[:, None], pulled, target.from_input(intrinsic))
    return target.to_input(normalize_rows(np.maximum(active, 0.0), np.ones(active.shape[0])))


def other_characters(body, source, groups, height, use_blender, seeds=(1, 2)) -> list[dict]:
    """The bench's other subjects (:mod:`bench.variants`) at rest, subdivided (other connectivity), scored alike."""
    from .variants import subject_variant

    rows = []
    for seed in seeds:
        shaped = subject_variant(body, seed=seed, pose=None)
        vertices, faces = trimesh.remesh.subdivide(shaped, body.faces)
        # subdivided vertices are edge midpoints: their true weights are the mean of the two ends
        edges = trimesh.Trimesh(shaped, body.faces, process=False).edges_unique
        truth = np.vstack([body.bone_weights, 0.5 * (body.bone_weights[edges[:, 0]] + body.bone_weights[edges[:, 1]])])
        if truth.shape[0] != vertices.shape[0]:
            continue
        rows += run_case(body, source, groups, f"subject {seed}", vertices, faces, truth, height, use_blender, True, True)
    return rows


def speed(body, source, groups) -> None:
    """Seconds (wall and CPU) for a 20K-vertex garment once the source's data is cached (its closest-point
    index, built by a first garment): loose trousers, subdivided twice."""
    warm_vertices, warm_faces, _ = garment(body, "shirt", "loose")
    transfer_groups(source, Shape(warm_vertices, warm_faces), groups, map_mode="auto")  # builds the source's index
    vertices, faces, _ = garment(body, "trousers", "loose", subdivisions=2)
    target = Shape(vertices, faces)
    start, cpu = time.perf_counter(), time.process_time()
    result = transfer_groups(source, target, groups, map_mode="auto")
    seconds, cpu = time.perf_counter() - start, time.process_time() - cpu
    load = ""
    if hasattr(os, "getloadavg"):
        load = f", load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores"
    print(f"speed: {vertices.shape[0]} garment vertices, {len(groups)} groups, map {result.report['map']['mode']}: "
          f"{seconds:.2f} s wall, {cpu:.2f} s CPU (source cached{load}; stages {result.report['seconds']})")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench garments", description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help=f"only {', '.join('/'.join(c) for c in QUICK_CASES)}, no other characters")
    parser.add_argument("--no-blender", action="store_true", help="skip Blender's Data Transfer")
    parser.add_argument("--no-intrinsic", action="store_true", help="skip the intrinsic route on the garments")
    parser.add_argument("--speed", action="store_true", help="only time a 20K-vertex garment with the source cached")
    parser.add_argument("--cases", nargs="+", metavar="GARMENT:OFFSET", help="only these cases, e.g. shirt:loose trousers:tight")
    parser.add_argument("--no-characters", action="store_true", help="skip the other characters")
    args = parser.parse_args(argv)
    body = load_body()
    source = Shape(body.vertices, body.faces)
    groups = {name: body.bone_weights[:, j] for j, name in enumerate(body.bone_names)}
    if args.speed:
        speed(body, source, groups)
        return 0
    height = float(np.ptp(body.vertices[:, 1]))
    use_blender = not args.no_blender and blender_available()
    print(f"{'case':<22} {'method':<16} {'TV':>7} {'acc':>7} {'PoU err':>9} {'def mm':>9} {'def %h':>8} {'s':>7}  map")
    rows = []
    cases = QUICK_CASES if args.quick else CASES
    if args.cases:
        cases = [tuple(c.split(":", 1)) for c in args.cases]
        unknown = [c for c in cases if c not in CASES]
        if unknown:
            parser.error(f"unknown cases {unknown}; choose from {', '.join(':'.join(c) for c in CASES)}")
    for name, kind in cases:
        case = garment_case(body, name, kind)
        rows += run_case(body, source, groups, f"{name} {kind}", case.vertices, case.faces, case.truth, height, use_blender,
                         not args.no_intrinsic and not args.quick, garment=case)
    if not args.quick and not args.no_characters:
        rows += other_characters(body, source, groups, height, use_blender)
    print(f"body height {height:.3f} m; deformation over {', '.join(DEFORM_POSES)}", file=sys.stderr)
    return 0
