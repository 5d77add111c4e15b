"""The left/right check on true maps of posed bodies: the handedness of the whole bodies and of their torsos, and
the check without shared axes.

``python -m bench side_check [--random N] [--drawn N]``

Pairs of :func:`bench.body_pairs.posed` bodies in one connectivity, so that the true map is the identity and its
mirror image each vertex's twin (the vertex nearest its mirror point on the bundled body at rest): ``--random``
pairs of random bodies in random poses (seeds 8400, 8401; 8402, 8403; …) and ``--drawn`` pairs of subjects and
poses (rest included) drawn at random. Printed for each pair: the
:func:`~ib_addon.correspondence.symmetry.handedness` h of the right map and of its mirror image, over the whole
target and over its torso (:func:`~ib_addon.correspondence.scene_axes.shape_core_rows`); then, over all pairs, how
often each h falls on the wrong side of ``PLACEMENT_MARGIN``.

Then the random pairs again with the target turned a quarter about up, so that the meshes share no axes and
:func:`~ib_addon.correspondence.symmetry.shape_sides` takes its fallback: how many right maps it doubts, how many
mirror images it calls a whole mirror image, and how often the arms, the legs or the hands swapped alone are not
doubted at all.
"""

from __future__ import annotations

import argparse

import numpy as np
from scipy.spatial import cKDTree

from ib_addon.correspondence import symmetry
from ib_addon.correspondence.scene_axes import shape_core_rows
from ib_addon.shape import Shape

from . import makehuman, subjects
from .body_pairs import POSE_NAMES, posed

#: The first seed of the random pairs (the seeds of the random → random pairs in docs/measurements.md).
RANDOM_SEED = 8400
#: The seed that draws the subjects and poses of the other pairs.
DRAW_SEED = 5
#: Groups whose vertices are swapped with their twins' alone, by the first part of their names.
LIMBS = {"arms": ("upper_arm", "forearm", "hand"), "legs": ("thigh", "shin", "foot", "toes"), "hands": ("hand",)}


def pair_list(random_count: int, drawn_count: int) -> list[tuple[tuple[str, str | None], tuple[str, str | None]]]:
    """The (subject, pose) pairs of the module docstring."""
    pairs = [(("random", str(seed)), ("random", str(seed + 1)))
             for seed in range(RANDOM_SEED, RANDOM_SEED + 2 * random_count, 2)]
    rng = np.random.default_rng(DRAW_SEED)
    names = [s.name for s in subjects.SUBJECTS] + ["base"]
    poses = [*POSE_NAMES, None]
    for _ in range(drawn_count):
        a, b = rng.integers(len(names), size=2), rng.integers(len(poses), size=2)
        pairs.append(((names[a[0]], poses[b[0]]), (names[a[1]], poses[b[1]])))
    return pairs


def twins(body) -> np.ndarray:
    """Each vertex's twin on the bundled body at rest (MakeHuman's lateral axis is x)."""
    return cKDTree(body.vertices).query(np.asarray(body.vertices) * [-1.0, 1.0, 1.0])[1]


def handedness_figures(source: np.ndarray, target: Shape, mirror: np.ndarray) -> dict[str, float]:
    """h of the right map and of its mirror image, over the whole target and over its torso."""
    points, mass, torso = target.mesh.vertices, target.mass, shape_core_rows(target)
    return {
        "whole_right": symmetry.handedness(source, points, mass),
        "whole_mirror": symmetry.handedness(source[mirror], points, mass),
        "torso_right": symmetry.handedness(source[torso], points[torso], mass[torso]),
        "torso_mirror": symmetry.handedness(source[mirror[torso]], points[torso], mass[torso]),
    }


def fallback_figures(source: Shape, target: Shape, mirror: np.ndarray, limbs: dict[str, np.ndarray]) -> dict:
    """What :func:`~ib_addon.correspondence.symmetry.shape_sides` says of the right map, its mirror image and each
    limb group swapped alone."""
    identity = np.arange(target.vertex_count)
    right = symmetry.shape_sides(source, target, identity)
    figures = {"shared": right.shared_axes, "right_doubted": right.suspect,
               "mirror_whole": symmetry.shape_sides(source, target, mirror).whole_mirrored}
    for name, rows in limbs.items():
        figures[f"{name}_silent"] = not symmetry.shape_sides(source, target, np.where(rows, mirror, identity)).suspect
    return figures


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench side_check", description=__doc__.split("\n\n")[0])
    parser.add_argument("--random", type=int, default=50, metavar="N", help="pairs of random bodies (default 50)")
    parser.add_argument("--drawn", type=int, default=40, metavar="N",
                        help="pairs of subjects and poses drawn at random (default 40)")
    args = parser.parse_args(argv)
    body = makehuman.load_body()
    faces = np.asarray(body.faces)
    mirror = twins(body)
    names, labels, _ = makehuman.body_part_segments(body)
    limbs = {name: np.isin(labels, [j for j, part in enumerate(names) if part.split(".")[0] in parts])
             for name, parts in LIMBS.items()}
    margin = symmetry.PLACEMENT_MARGIN
    rows, turned = [], []
    quarter = makehuman.rotation_matrix((0, 1, 0), 90.0)
    for index, (a, b) in enumerate(pair_list(args.random, args.drawn)):
        source_points, target_points = posed(*a), posed(*b)
        f = handedness_figures(source_points, Shape(target_points, faces), mirror)
        rows.append(f)
        print(f"{a[0]}:{a[1] or 'rest'} -> {b[0]}:{b[1] or 'rest'}: whole right {f['whole_right']:+.4f} mirror "
              f"{f['whole_mirror']:+.4f}, torso right {f['torso_right']:+.4f} mirror {f['torso_mirror']:+.4f}", flush=True)
        if index < args.random:
            turned.append(fallback_figures(Shape(source_points, faces), Shape(target_points @ quarter.T, faces), mirror,
                                           limbs))
    for part in ("whole", "torso"):
        right = np.array([r[f"{part}_right"] for r in rows])
        mirrored = np.array([r[f"{part}_mirror"] for r in rows])
        print(f"{part}: right maps with h < {margin:g} {int(np.sum(right < margin))}, mirror images with h > 0 "
              f"{int(np.sum(mirrored > 0))}, of {len(rows)}; right h ≥ {right.min():+.4f}, mirror h ≤ {mirrored.max():+.4f}")
    if turned:
        count = len(turned)
        silent = ", ".join(f"{name} {sum(t[f'{name}_silent'] for t in turned)}" for name in LIMBS)
        print(f"turned a quarter about up ({sum(t['shared'] for t in turned)} of {count} with shared axes): right maps "
              f"doubted {sum(t['right_doubted'] for t in turned)}, mirror images called whole "
              f"{sum(t['mirror_whole'] for t in turned)}, swapped alone and not doubted: {silent}, of {count}")
    return 0
