"""The demo: body-part groups from the bundled human to a posed and a posed-and-remeshed copy.

``python -m bench.demo --out out/demo`` (what ``make demo`` runs)

1. loads the CC0 MakeHuman body and its 19 body-part segments (each vertex
   to its dominant skinning bone's part);
2. makes a posed copy (same connectivity, arms and legs moved) and two
   posed copies with other connectivity, one decimated and one voxel-remeshed
   (the hard case: remeshing fuses the fingers and changes the surface), all
   with known ground truth;
3. transfers the segments to both with the indicator basis through an
   intrinsic functional map, helped by five landmark pairs (head top, hand
   tips, toe tips), and, for comparison, with Blender's Data Transfer
   (nearest face interpolated);
4. writes ``demo.blend`` (source and targets with vertex groups and a
   segment color attribute), ``demo.png`` (renders), ``report.md`` and
   ``report.json`` (label accuracy against the ground truth, seconds).
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from ib_addon import Settings, Shape, label_accuracy, transfer_groups
from ib_addon.correspondence import estimate_map
from . import makehuman
from .blender_baseline import data_transfer, write_vertex_groups
from .remesh import remeshed_copy
from ib_addon.colors import group_palette, segment_colors
from .render import mesh_object, render_row, y_up_to_z_up

POSE = "walking"
REMESHED_POSE = "sitting"
LANDMARKS = ("head_top", "hand_tip.L", "hand_tip.R", "foot_tip.L", "foot_tip.R")


@dataclass
class Target:
    """A target mesh with its ground-truth labels and landmark pairs (source, target)."""

    name: str
    vertices: np.ndarray
    faces: np.ndarray
    labels: np.ndarray
    landmarks: list[tuple[int, int]]
    results: dict = field(default_factory=dict)


def make_targets(body, labels, landmark_vertices: list[int]) -> list[Target]:
    """The posed copy (identity ground truth) and two posed, remeshed copies
    (decimated and voxel-remeshed; closest-point ground truth)."""
    poses = dict(makehuman.posed_collection(body))
    posed = poses[POSE]
    targets = [Target(f"posed ({POSE})", posed, body.faces, labels, [(i, i) for i in landmark_vertices])]
    sitting = poses[REMESHED_POSE]
    for label, options in (("decimated", {"mode": "decimate", "ratio": 0.5}), ("voxel-remeshed", {"mode": "voxel", "voxel_size": 0.015})):
        vertices, faces, p2p = remeshed_copy(sitting, body.faces, **options)
        _, nearest = cKDTree(vertices).query(sitting[landmark_vertices])
        pairs = [(int(s), int(t)) for s, t in zip(landmark_vertices, nearest)]
        targets.append(Target(f"posed ({REMESHED_POSE}), {label}", vertices, faces, labels[p2p], pairs))
    return targets


def transfer_with_ib(source: Shape, target: Target, groups, settings: Settings, map_mode: str, use_landmarks: bool):
    """Our transfer with the settings' output rule, and with the paper's rule (``ib``) through the same map.

    Returns (weights, report, seconds of our transfer, weights by the paper's rule).
    """
    start = time.perf_counter()
    options = {"landmarks": target.landmarks} if use_landmarks else {}
    shape = Shape(target.vertices, target.faces)
    estimate = estimate_map(source, shape, settings.k, settings.target_k, map_mode, **options)
    result = transfer_groups(source, shape, groups, settings, map_estimate=estimate)
    seconds = time.perf_counter() - start
    paper = transfer_groups(source, shape, groups, replace(settings, output_rule="ib"), map_estimate=estimate)
    return result.weights, result.report, seconds, paper.weights


def write_blend(path: Path, body, indicator, targets: list[Target], names: list[str]) -> None:
    """Source and every result side by side, with vertex groups and a segment color attribute."""
    import bpy

    bpy.ops.wm.read_factory_settings(use_empty=True)
    palette_colors = group_palette(len(names))
    objects = [("source", body.vertices, body.faces, indicator)]
    for target in targets:
        for method, weights in target.results.items():
            objects.append((f"{target.name} - {method}", target.vertices, target.faces, weights))
    offset = 0.0
    for name, vertices, faces, weights in objects:
        v = y_up_to_z_up(vertices)
        v = v - [v[:, 0].min() - offset, 0.0, v[:, 2].min()]
        obj = mesh_object(name, v, faces, segment_colors(weights, palette_colors))
        write_vertex_groups(obj, {n: weights[:, j] for j, n in enumerate(names)})
        offset = v[:, 0].max() + 0.3
    bpy.context.scene.display.shading.color_type = "VERTEX"
    bpy.ops.wm.save_as_mainfile(filepath=str(path.resolve()))


def report_markdown(rows: list[dict], settings: Settings, map_mode: str, use_landmarks: bool) -> str:
    lines = [
        "# Demo: body-part segments transferred from the rest body",
        "",
        f"Indicator basis with the paper's defaults (k = {settings.k}, τ = {list(settings.taus)}, "
        f"γ = {settings.gamma}, {settings.sample_ratio:.0%} samples, {settings.coefficients} coefficients), "
        f"map `{map_mode}`{' with 5 landmark pairs' if use_landmarks else ''}, output rule `{settings.output_rule}` "
        "(the paper's rule `ib` through the same map beside it). "
        "Label accuracy: area share of target vertices whose strongest group is the right body part.",
        "",
        f"| target | vertices | ours ({settings.output_rule}): label accuracy | ours (ib): label accuracy "
        "| Data Transfer: label accuracy | map used | ours: seconds |",
        "|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        lines.append(
            f"| {row['target']} | {row['vertices']} | {row['ours']:.3f} | {row['ours_ib']:.3f} | {row['data_transfer']:.3f} "
            f"| {row['map']} | {row['seconds']:.1f} |"
        )
    return "\n".join(lines) + "\n"


def run(out: Path, settings: Settings, map_mode: str, use_landmarks: bool, render: bool = True) -> list[dict]:
    out.mkdir(parents=True, exist_ok=True)
    body = makehuman.load_body()
    names, labels, indicator = makehuman.body_part_segments(body)
    groups = {name: indicator[:, j] for j, name in enumerate(names)}
    marks = makehuman.landmarks(body)
    targets = make_targets(body, labels, [marks[name] for name in LANDMARKS])
    source = Shape(body.vertices, body.faces)
    rows = []
    for target in targets:
        print(f"transferring to {target.name} ({len(target.vertices)} vertices) ...", flush=True)
        ours, report, seconds, paper = transfer_with_ib(source, target, groups, settings, map_mode, use_landmarks)
        baseline = data_transfer(body.vertices, body.faces, groups, target.vertices, target.faces)
        target.results = {"indicator basis": ours, "Data Transfer": baseline}
        target_mass = Shape(target.vertices, target.faces).input_mass
        rows.append(
            {
                "target": target.name,
                "vertices": int(len(target.vertices)),
                "ours": label_accuracy(ours, target.labels, target_mass),
                "ours_ib": label_accuracy(paper, target.labels, target_mass),
                "data_transfer": label_accuracy(baseline, target.labels, target_mass),
                "map": report["map"]["mode"],
                "map_quality": {k: v for k, v in report["map"].items() if k != "mode"},
                "seconds": seconds,
                "stage_seconds": report["seconds"],
            }
        )
        print(
            f"  label accuracy: ours {rows[-1]['ours']:.3f} ({settings.output_rule}), {rows[-1]['ours_ib']:.3f} (ib), "
            f"Data Transfer {rows[-1]['data_transfer']:.3f}",
            flush=True,
        )
    if render:
        palette = group_palette(len(names))
        pictures = [(y_up_to_z_up(body.vertices), body.faces, segment_colors(indicator, palette))]
        for target in targets:
            for weights in target.results.values():
                pictures.append((y_up_to_z_up(target.vertices), target.faces, segment_colors(weights, palette)))
        render_row(pictures, out / "demo.png", resolution=(2000, 560))
    write_blend(out / "demo.blend", body, indicator, targets, names)
    (out / "report.md").write_text(report_markdown(rows, settings, map_mode, use_landmarks))
    (out / "report.json").write_text(json.dumps({"settings": settings.as_dict(), "map": map_mode, "rows": rows}, indent=2))
    return rows


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(prog="python -m bench.demo", description=__doc__.split("\n")[0])
    parser.add_argument("--out", default="out/demo", help="output folder (default out/demo)")
    parser.add_argument("--map", default="intrinsic", help="map mode for our transfer (default intrinsic)")
    parser.add_argument("--no-landmarks", action="store_true", help="run without the five landmark pairs")
    parser.add_argument("--no-render", action="store_true", help="skip the PNG render")
    args = parser.parse_args(argv)
    run(Path(args.out), Settings(), args.map, not args.no_landmarks, render=not args.no_render)
    print(f"wrote {args.out}/demo.blend, demo.png, report.md, report.json")


if __name__ == "__main__":
    main()
